//! IC(0), the incomplete Cholesky preconditioner of [`super::pcg::Pcg`],
//! plain or reordered into blocks and a separator for two threads (see the
//! preconditioners in [`super::pcg`]).

use rayon::prelude::*;

use super::pcg::REDUCTION_CHUNK;
use super::sparse::{CsrMatrix, sparse_dot};

/// An IC(0) pivot `d_i` not above this fraction of `a_ii` is replaced by
/// `a_ii` (see [`super::pcg::Pcg::solve`]).
const PIVOT_FLOOR: f64 = 1e-12;

/// Parts of the parallel IC(0) preconditioner for `n` unknowns. A function
/// of `n` alone, so the preconditioner (and every result) is the same
/// whatever the thread count. Two parts feed two threads with one
/// separator; four parts, measured on a 2 mm dam break, cost about three
/// times the separator rows and 3 % more iterations.
pub fn ic_parts(n: usize) -> usize {
    if n >= 2 * MIN_PART_ROWS { 2 } else { 1 }
}

/// Below this many rows per part the separator would dominate the work.
const MIN_PART_ROWS: usize = 2048;

/// The IC(0) factor `L D Lᵀ`: strict lower part of `L` by rows (columns
/// ascending), the same entries by columns (`Lᵀ` by rows, columns
/// descending, for a gathering backward solve), and `1 / D`.
#[derive(Clone, Debug, Default)]
pub(super) struct Ic0 {
    start: Vec<usize>,
    col: Vec<u32>,
    val: Vec<f64>,
    t_start: Vec<usize>,
    t_col: Vec<u32>,
    t_val: Vec<f64>,
    inv_d: Vec<f64>,
    /// Dense scatter row of the factorisation, all zero between rows.
    work: Vec<f64>,
    /// Row order of the factor: `perm[new] = old`, `iperm[old] = new`; both
    /// empty for the identity (plain IC(0)).
    perm: Vec<u32>,
    iperm: Vec<u32>,
    /// Rows of `A` coupled to a later part (the separator).
    in_separator: Vec<bool>,
    /// Starts of the blocks in the new order, then `sep_start`.
    bounds: Vec<usize>,
    /// First separator row (`n` without reordering).
    sep_start: usize,
    /// `Lᵀ` of the separator rows' entries, by rows of any column, with
    /// columns relative to `sep_start`.
    sep_t_start: Vec<usize>,
    sep_t_col: Vec<u32>,
    sep_t_val: Vec<f64>,
    /// Pivots replaced by the diagonal, per block, and in all.
    block_fallbacks: Vec<usize>,
    pub(super) fallbacks: usize,
}

impl Ic0 {
    /// Computes the IC(0) factor of `a`. With `parts > 1` the rows are first
    /// reordered (see [`Preconditioner::ParallelIncompleteCholesky`]): `a`'s
    /// rows are cut into `parts` runs of consecutive rows; a row coupled to a
    /// later run goes to the separator, ordered last; the other rows of each
    /// run form a block that couples only to itself and the separator, so
    /// the blocks are factored and solved in parallel. Columns of block rows
    /// are stored relative to the start of their block, those of separator
    /// rows as they are.
    pub(super) fn factor(&mut self, a: &CsrMatrix, parts: usize) {
        let n = a.rows();
        let parts = parts.clamp(1, n.max(1));
        let part_rows = n.div_ceil(parts).max(1);
        self.order(a, part_rows);
        let (perm, iperm, bounds) = (&self.perm, &self.iperm, &self.bounds);
        let sep = self.sep_start;
        let block_of = |i: usize| bounds.partition_point(|&b| b <= i) - 1;
        // Offset subtracted from the columns of new row `i`.
        let offset = |i: usize| if i < sep { bounds[block_of(i)] } else { 0 };

        // Strict lower part of each (new) row: count, prefix sum, copy, sort.
        self.start.clear();
        self.start.resize(n + 1, 0);
        let keep = |i: usize, c: usize| c < i && (i >= sep || c >= offset(i));
        self.start[1..]
            .par_iter_mut()
            .enumerate()
            .with_min_len(REDUCTION_CHUNK)
            .for_each(|(i, count)| {
                let cols = a.row(old_row(perm, i)).0;
                *count = cols
                    .iter()
                    .filter(|&&c| keep(i, new_row(iperm, c as usize)))
                    .count();
            });
        for i in 0..n {
            self.start[i + 1] += self.start[i];
        }
        let nnz = self.start[n];
        self.col.clear();
        self.col.resize(nnz, 0);
        self.val.clear();
        self.val.resize(nnz, 0.0);
        crate::parallel::fill_rows(
            0..n,
            &self.start,
            &mut self.col,
            &mut self.val,
            &|i, cols, vals| {
                let (ac, av) = a.row(old_row(perm, i));
                let base = offset(i) as u32;
                let mut k = 0;
                for (&c, &v) in ac.iter().zip(av) {
                    let c = new_row(iperm, c as usize);
                    if !keep(i, c) {
                        continue;
                    }
                    let c = c as u32 - base;
                    // Insertion sort by column.
                    let mut m = k;
                    while m > 0 && cols[m - 1] > c {
                        cols[m] = cols[m - 1];
                        vals[m] = vals[m - 1];
                        m -= 1;
                    }
                    cols[m] = c;
                    vals[m] = v;
                    k += 1;
                }
                debug_assert!(
                    cols.windows(2).all(|w| w[0] < w[1]),
                    "row {i}: a column is stored twice"
                );
            },
        );

        self.inv_d.clear();
        self.inv_d.resize(n, 0.0);
        self.inv_d
            .par_iter_mut()
            .enumerate()
            .with_min_len(REDUCTION_CHUNK)
            .for_each(|(i, d)| *d = a.diagonal_entry(old_row(perm, i)));
        self.work.clear();
        self.work.resize(n, 0.0);
        self.t_start.clear();
        self.t_start.resize(n + 1, 0);
        self.t_col.clear();
        self.t_col.resize(nnz, 0);
        self.t_val.clear();
        self.t_val.resize(nnz, 0.0);
        let blocks = bounds.len() - 1;
        self.block_fallbacks.clear();
        self.block_fallbacks.resize(blocks, 0);

        let Ic0 {
            start,
            col,
            val,
            t_start,
            t_col,
            t_val,
            inv_d,
            work,
            block_fallbacks,
            ..
        } = self;
        let nnz_blocks = start[sep];
        split_blocks(
            bounds,
            start,
            0,
            blocks,
            BlockSlices {
                col: &mut col[..nnz_blocks],
                val: &mut val[..nnz_blocks],
                t_start: &mut t_start[1..=sep],
                t_col: &mut t_col[..nnz_blocks],
                t_val: &mut t_val[..nnz_blocks],
                inv_d: &mut inv_d[..sep],
                work: &mut work[..sep],
                fallbacks: block_fallbacks,
            },
            &|lo, s| factor_block(start, lo, s),
        );
        let in_blocks: usize = block_fallbacks.iter().sum();
        self.fallbacks = in_blocks + self.factor_separator();
    }

    /// Sets `perm` (new row → old row; empty for the identity), `iperm`,
    /// `bounds` (block starts, then the separator start) and `sep_start`.
    fn order(&mut self, a: &CsrMatrix, part_rows: usize) {
        let n = a.rows();
        self.bounds.clear();
        self.perm.clear();
        self.iperm.clear();
        if part_rows >= n {
            self.bounds.extend([0, n]);
            self.sep_start = n;
            return;
        }
        let part = |i: usize| i / part_rows;
        self.in_separator.clear();
        self.in_separator.resize(n, false);
        self.in_separator
            .par_iter_mut()
            .enumerate()
            .with_min_len(REDUCTION_CHUNK)
            .for_each(|(i, s)| {
                *s = a.row(i).0.iter().any(|&c| part(c as usize) > part(i));
            });
        self.bounds.push(0);
        for p in 0..n.div_ceil(part_rows) {
            let rows = p * part_rows..((p + 1) * part_rows).min(n);
            self.perm
                .extend(rows.filter(|&i| !self.in_separator[i]).map(|i| i as u32));
            self.bounds.push(self.perm.len());
        }
        self.sep_start = self.perm.len();
        self.perm
            .extend((0..n as u32).filter(|&i| self.in_separator[i as usize]));
        self.iperm.resize(n, 0);
        for (new, &old) in self.perm.iter().enumerate() {
            self.iperm[old as usize] = new as u32;
        }
    }

    /// Factors the separator rows (sequentially, after the blocks) and
    /// builds `Lᵀ` of their entries, `sep_t_*`, with columns relative to the
    /// separator start; returns the number of pivot fallbacks.
    fn factor_separator(&mut self) -> usize {
        let n = self.inv_d.len();
        let sep = self.sep_start;
        let Ic0 {
            start,
            col,
            val,
            inv_d,
            work,
            bounds,
            ..
        } = self;
        let mut failed = 0;
        for i in sep..n {
            let a_ii = inv_d[i];
            // A block row's columns are relative to its block's start.
            let d = factor_row(col, val, (start[i], start[i + 1]), a_ii, inv_d, work, |j| {
                let base = if j < sep {
                    bounds[bounds.partition_point(|&b| b <= j) - 1]
                } else {
                    0
                };
                (start[j], start[j + 1], base)
            });
            inv_d[i] = checked_inverse_pivot(d, a_ii, &mut failed);
        }
        // Lᵀ of the separator rows' entries, by rows of every column they
        // reach: row j lists the separator rows i > j, descending.
        self.sep_t_start.clear();
        self.sep_t_start.resize(n + 1, 0);
        let (s0, s1) = (self.start[sep], self.start[n]);
        for &c in &self.col[s0..s1] {
            self.sep_t_start[c as usize + 1] += 1;
        }
        for j in 0..n {
            self.sep_t_start[j + 1] += self.sep_t_start[j];
        }
        self.sep_t_col.clear();
        self.sep_t_col.resize(s1 - s0, 0);
        self.sep_t_val.clear();
        self.sep_t_val.resize(s1 - s0, 0.0);
        for i in (sep..n).rev() {
            let (s, e) = (self.start[i], self.start[i + 1]);
            for (&c, &l) in self.col[s..e].iter().zip(&self.val[s..e]) {
                let slot = &mut self.sep_t_start[c as usize];
                self.sep_t_col[*slot] = (i - sep) as u32;
                self.sep_t_val[*slot] = l;
                *slot += 1;
            }
        }
        // Each start now holds the end of its row, i.e. the next start.
        for j in (1..=n).rev() {
            self.sep_t_start[j] = self.sep_t_start[j - 1];
        }
        self.sep_t_start[0] = 0;
        failed
    }

    /// `z = (L D Lᵀ)⁻¹ r`; `y` is a work vector (used when the rows are
    /// reordered).
    pub(super) fn apply(&self, r: &[f64], z: &mut [f64], y: &mut [f64]) {
        if self.perm.is_empty() {
            z.copy_from_slice(r);
            self.solve_in_place(z);
            return;
        }
        let (perm, iperm) = (&self.perm, &self.iperm);
        y.par_iter_mut()
            .enumerate()
            .with_min_len(REDUCTION_CHUNK)
            .for_each(|(i, y)| *y = r[perm[i] as usize]);
        self.solve_in_place(y);
        z.par_iter_mut()
            .enumerate()
            .with_min_len(REDUCTION_CHUNK)
            .for_each(|(old, z)| *z = y[iperm[old] as usize]);
    }

    /// `y = (L D Lᵀ)⁻¹ y` in the factor's row order: the blocks in parallel,
    /// the separator after them (forward) or before them (backward), each
    /// sequentially.
    fn solve_in_place(&self, y: &mut [f64]) {
        let n = y.len();
        let sep = self.sep_start;
        let (start, col, val) = (&self.start, &self.col, &self.val);
        let (t_start, t_col, t_val) = (&self.t_start, &self.t_col, &self.t_val);
        let (s_start, s_col, s_val) = (&self.sep_t_start, &self.sep_t_col, &self.sep_t_val);
        let inv_d = &self.inv_d;
        let blocks = &self.bounds[..];
        // Forward: y = L⁻¹ y.
        for_each_block(blocks, &mut y[..sep], &|lo, y| {
            for k in 0..y.len() {
                let (s, e) = (start[lo + k], start[lo + k + 1]);
                y[k] -= sparse_dot(&col[s..e], &val[s..e], y);
            }
        });
        for i in sep..n {
            let (s, e) = (start[i], start[i + 1]);
            y[i] -= sparse_dot(&col[s..e], &val[s..e], y);
        }
        // Backward: y = L⁻ᵀ D⁻¹ y.
        let (y_b, y_s) = y.split_at_mut(sep);
        for k in (0..n - sep).rev() {
            let i = sep + k;
            let (s, e) = (s_start[i], s_start[i + 1]);
            y_s[k] = y_s[k] * inv_d[i] - sparse_dot(&s_col[s..e], &s_val[s..e], y_s);
        }
        let y_s = &*y_s;
        for_each_block(blocks, y_b, &|lo, y| {
            for k in (0..y.len()).rev() {
                let i = lo + k;
                let (s, e) = (s_start[i], s_start[i + 1]);
                let from_separator = sparse_dot(&s_col[s..e], &s_val[s..e], y_s);
                let (s, e) = (t_start[i], t_start[i + 1]);
                y[k] = y[k] * inv_d[i] - from_separator - sparse_dot(&t_col[s..e], &t_val[s..e], y);
            }
        });
    }
}

/// Old row of new row `i` (`perm` empty: the identity).
#[inline]
fn old_row(perm: &[u32], i: usize) -> usize {
    if perm.is_empty() { i } else { perm[i] as usize }
}

/// New row of old row `i` (`iperm` empty: the identity).
#[inline]
fn new_row(iperm: &[u32], i: usize) -> usize {
    if iperm.is_empty() {
        i
    } else {
        iperm[i] as usize
    }
}

/// `1 / d` for the pivot `d` of a row with diagonal `a_ii`, with the guard
/// of [`super::pcg::Pcg::solve`] (counted in `failed`).
#[inline]
fn checked_inverse_pivot(d: f64, a_ii: f64, failed: &mut usize) -> f64 {
    if d > PIVOT_FLOOR * a_ii && d.is_finite() {
        return 1.0 / d;
    }
    *failed += 1;
    if a_ii > 0.0 && a_ii.is_finite() {
        1.0 / a_ii
    } else {
        1.0
    }
}

/// Calls `f(lo, y[lo..hi])` for each block `lo..hi` of `bounds` below the
/// separator (`y` covers the blocks), the blocks split recursively for rayon.
fn for_each_block(bounds: &[usize], y: &mut [f64], f: &(impl Fn(usize, &mut [f64]) + Sync)) {
    let blocks = bounds.len() - 1;
    if blocks == 1 {
        f(bounds[0], y);
        return;
    }
    let mid = blocks / 2;
    let (l, r) = y.split_at_mut(bounds[mid] - bounds[0]);
    rayon::join(
        || for_each_block(&bounds[..=mid], l, f),
        || for_each_block(&bounds[mid..], r, f),
    );
}

/// The parts of the factor that belong to a run of whole blocks: entries
/// from `start[lo]`, rows from `lo` (`t_start` is shifted by one row, its
/// entry `k` being the end of transposed row `lo + k`, an index into the
/// whole `t_col`; a block's entries of `Lᵀ` occupy the same range as its
/// entries of `L`).
struct BlockSlices<'a> {
    col: &'a mut [u32],
    val: &'a mut [f64],
    t_start: &'a mut [usize],
    t_col: &'a mut [u32],
    t_val: &'a mut [f64],
    inv_d: &'a mut [f64],
    work: &'a mut [f64],
    fallbacks: &'a mut [usize],
}

/// Calls `f(lo, slices)` once per block `b0..b1` of `bounds` (block `b` is
/// rows `bounds[b]..bounds[b + 1]`), splitting the run of blocks recursively
/// into disjoint halves for rayon.
fn split_blocks(
    bounds: &[usize],
    start: &[usize],
    b0: usize,
    b1: usize,
    s: BlockSlices<'_>,
    f: &(impl Fn(usize, BlockSlices<'_>) + Sync),
) {
    if b1 - b0 == 1 {
        f(bounds[b0], s);
        return;
    }
    let mid = b0 + (b1 - b0) / 2;
    let (lo, m) = (bounds[b0], bounds[mid]);
    let (rows, entries) = (m - lo, start[m] - start[lo]);
    let (col_l, col_r) = s.col.split_at_mut(entries);
    let (val_l, val_r) = s.val.split_at_mut(entries);
    let (ts_l, ts_r) = s.t_start.split_at_mut(rows);
    let (tc_l, tc_r) = s.t_col.split_at_mut(entries);
    let (tv_l, tv_r) = s.t_val.split_at_mut(entries);
    let (d_l, d_r) = s.inv_d.split_at_mut(rows);
    let (w_l, w_r) = s.work.split_at_mut(rows);
    let (f_l, f_r) = s.fallbacks.split_at_mut(mid - b0);
    let left = BlockSlices {
        col: col_l,
        val: val_l,
        t_start: ts_l,
        t_col: tc_l,
        t_val: tv_l,
        inv_d: d_l,
        work: w_l,
        fallbacks: f_l,
    };
    let right = BlockSlices {
        col: col_r,
        val: val_r,
        t_start: ts_r,
        t_col: tc_r,
        t_val: tv_r,
        inv_d: d_r,
        work: w_r,
        fallbacks: f_r,
    };
    rayon::join(
        || split_blocks(bounds, start, b0, mid, left, f),
        || split_blocks(bounds, start, mid, b1, right, f),
    );
}

/// Factors one row of the lower part in place, up-looking: with `work`
/// holding the row (entries `s..e` of `col`/`val`), for each j in it,
/// ascending,
///   u_ij = a_ij - Σ_{k<j} l_jk u_ik,   l_ij = u_ij / d_j,
/// restricted to the pattern (`work` is zero off it, and again after);
/// returns d_i = a_ii - Σ_j u_ij l_ij. `row(j)` gives row j's entries and
/// the offset in `work` its columns count from.
fn factor_row(
    col: &[u32],
    val: &mut [f64],
    (s, e): (usize, usize),
    a_ii: f64,
    inv_d: &[f64],
    work: &mut [f64],
    row: impl Fn(usize) -> (usize, usize, usize),
) -> f64 {
    for (&c, &v) in col[s..e].iter().zip(&val[s..e]) {
        work[c as usize] = v;
    }
    let mut d = a_ii;
    for k in s..e {
        let j = col[k] as usize;
        let (sj, ej, base) = row(j);
        let u = work[j] - sparse_dot(&col[sj..ej], &val[sj..ej], &work[base..]);
        work[j] = u;
        let l = u * inv_d[j];
        d -= u * l;
        val[k] = l;
    }
    for &c in &col[s..e] {
        work[c as usize] = 0.0;
    }
    d
}

/// Factors one block (rows `lo..lo + s.inv_d.len()`, whose `inv_d` holds the
/// diagonal of `A` on entry), then fills its transpose.
fn factor_block(start: &[usize], lo: usize, s: BlockSlices<'_>) {
    let BlockSlices {
        col,
        val,
        t_start,
        t_col,
        t_val,
        inv_d,
        work,
        fallbacks,
    } = s;
    let base = start[lo];
    let rows = inv_d.len();
    let range = |k: usize| (start[lo + k] - base, start[lo + k + 1] - base);
    let mut failed = 0;
    for i in 0..rows {
        let a_ii = inv_d[i];
        let d = factor_row(col, val, range(i), a_ii, inv_d, work, |j| {
            let (sj, ej) = range(j);
            (sj, ej, 0)
        });
        inv_d[i] = checked_inverse_pivot(d, a_ii, &mut failed);
    }
    fallbacks[0] = failed;

    // Lᵀ by rows (a counting-sort transpose). Row j of Lᵀ lists the i > j in
    // descending order, so that in the backward solve the most recently
    // computed unknown comes last. `t_start[k]` is the end of row k: counts
    // first, then running starts, which the fill advances to the ends.
    t_start.fill(0);
    for &c in col.iter() {
        t_start[c as usize] += 1;
    }
    let mut sum = 0;
    for t in t_start.iter_mut() {
        let count = *t;
        *t = sum;
        sum += count;
    }
    for i in (0..rows).rev() {
        let (s, e) = range(i);
        for (&c, &l) in col[s..e].iter().zip(&val[s..e]) {
            let slot = &mut t_start[c as usize];
            t_col[*slot] = i as u32;
            t_val[*slot] = l;
            *slot += 1;
        }
    }
    for t in t_start.iter_mut() {
        *t += base;
    }
}
