//! Smoothed-aggregation algebraic multigrid (Vaněk, Mandel & Brezina 1996),
//! one V-cycle per application, as the preconditioner
//! [`Preconditioner::Multigrid`](crate::solver::settings::Preconditioner) of
//! [`super::pcg::Pcg`].
//!
//! Why: with IC(0) the CG iteration count grows as the resolution (41 → 134
//! from 10^4 to 10^5 unknowns in the step bench), so the cost per particle
//! grows with it. A multigrid cycle removes the smooth error that IC(0)
//! leaves to the iterations, and the count stays nearly flat.
//!
//! # Setup (at every solve: the matrix changes every time step)
//! Level by level, from the caller's matrix `A`:
//! 1. *Strong couplings*: `j` is strongly coupled to `i` when
//!    `|a_ij| ≥ θ √(a_ii a_jj)`, with `θ = ` `STRENGTH`. For the MPS
//!    Laplacian (`re = 4 l0`) these are the eight nearest lattice neighbours.
//! 2. *Aggregation*, greedy in row order (sequential, so it depends on the
//!    matrix alone): a row whose strong neighbours are all free founds an
//!    aggregate with them; a row left over joins the aggregate of its
//!    strongest aggregated neighbour; what is still left founds aggregates of
//!    its free strong neighbours. Rows with no strong coupling (held by their
//!    diagonal, next to a free surface) belong to no aggregate: smoothing
//!    alone handles them.
//! 3. *Prolongator* `P = (I − ω D_F⁻¹ A_F) P0`: `P0` is the aggregate
//!    indicator, `A_F` the strong part of `A` with the weak entries added to
//!    the diagonal (row sums kept), `ω` the smoother's damping (below).
//! 4. *Coarse matrix* `A_c = Pᵀ A P` (two sparse products, in parallel by
//!    blocks of rows).
//!
//! It stops at `COARSEST_ROWS` rows, or when a level no longer shrinks;
//! the coarsest level is solved by dense Cholesky (or, if coarsening stalled
//! above `DENSE_ROWS`, by two smoothing sweeps).
//!
//! # Cycle
//! Damped Jacobi from zero (`x = ω D⁻¹ b`), restriction `Pᵀ` of the
//! residual, the coarse cycle, prolongation `P`, one more damped Jacobi
//! sweep. The same polynomial smoother before and after makes the cycle a
//! symmetric positive definite operator, so CG stays CG. The damping is
//! `ω = 4 / (3 λ̂)`, with `λ̂` an upper estimate of `λ_max(D⁻¹ A)` from a few
//! power iterations (1.2 for the MPS Laplacian, whose Gershgorin bound of 2
//! would halve the damping); the prolongator smoothing uses the same `ω`.
//! Jacobi rather than Gauss–Seidel: a Gauss–Seidel row waits for the row
//! before it, so a sweep cost 2.4 products where a Jacobi sweep costs one,
//! and it bought one or two iterations in ten.
//!
//! # Determinism
//! Every block, aggregate and summation order is a function of the matrix
//! alone, never of the thread count, so the result is bit-identical with any
//! number of rayon threads.
//!
//! # Memory
//! All storage lives in [`Multigrid`] and keeps its capacity from solve to
//! solve: a steady-state solve does not allocate.

use rayon::prelude::*;

use super::sparse::{CsrMatrix, sparse_dot};
use crate::parallel::{for_rows, split_rows};

/// Strength threshold `θ` of the couplings that aggregation follows.
const STRENGTH: f64 = 0.04;
/// A level this small is solved directly. Small, because the dense
/// factorisation and its two triangular solves are sequential and hold the
/// other thread idle: with 200 rows the single-phase 10^4-particle step ran
/// 1.65–1.67× faster on two threads than on one, with 64 rows 1.78–1.80×
/// (docs/two-threads.md, "The coarsest level"); the extra level costs about
/// one iteration in ten.
const COARSEST_ROWS: usize = 64;
/// Largest level solved by dense Cholesky when coarsening stalls.
const DENSE_ROWS: usize = 400;
/// A coarse level with more than this fraction of the rows of the level
/// above means coarsening has stalled.
const STALL_RATIO: f64 = 0.8;
/// Levels at most (the caller's matrix included).
const MAX_LEVELS: usize = 16;
/// Rows per chunk of the reductions (fixed: it sets their rounding).
const REDUCTION_ROWS: usize = 2048;
/// Rows per parallel task of the setup's loops without a reduction: small,
/// so that a level of a few thousand rows is still shared by the threads.
/// The cycle's loops (products, smoothing, transfers) and the power
/// iterations' products are split by [`split_rows`] and [`for_rows`]
/// instead, one run of rows per thread holding about as many matrix
/// entries as another.
const ROW_GRAIN: usize = 256;
/// Power iterations of the estimate of `λ_max(D⁻¹ A)`.
const POWER_STEPS: usize = 4;
/// Rows per block of the sparse products are `rows / PRODUCT_BLOCKS` (at
/// least [`MIN_PRODUCT_ROWS`]).
const PRODUCT_BLOCKS: usize = 32;
const MIN_PRODUCT_ROWS: usize = 64;
/// No aggregate.
const NONE: u32 = u32::MAX;

/// The multigrid hierarchy and its work vectors.
#[derive(Clone, Debug, Default)]
pub struct Multigrid {
    /// `matrices[k]` is level `k`'s matrix for `k ≥ 1` (level 0 is the
    /// caller's; `matrices[0]` stays empty).
    matrices: Vec<CsrMatrix>,
    /// `transfers[k]` links level `k` to level `k + 1`.
    transfers: Vec<Transfer>,
    /// Vectors of each level.
    work: Vec<LevelWork>,
    /// Levels in the current hierarchy, the caller's included.
    depth: usize,
    coarsest: CoarsestSolve,
    /// Block buffers of the two sparse products.
    first_product: Vec<ProductBlock>,
    second_product: Vec<ProductBlock>,
}

/// Aggregation and transfer operators between a level and the next.
#[derive(Clone, Debug, Default)]
struct Transfer {
    diagonal: Vec<f64>,
    /// Row sums of `A`.
    row_sum: Vec<f64>,
    /// The strong off-diagonal entries of each row.
    strong: CsrMatrix,
    /// Diagonal of `A_F` (weak couplings lumped).
    filtered_diagonal: Vec<f64>,
    aggregate: Vec<u32>,
    /// The aggregates after the first pass (scratch of the second).
    first_pass: Vec<u32>,
    /// `P`: rows of this level, columns of the next.
    prolongator: CsrMatrix,
    /// `Pᵀ`.
    restrictor: CsrMatrix,
    /// Scratch of the transpose.
    next_slot: Vec<usize>,
}

/// Vectors of one level's part of the cycle.
#[derive(Clone, Debug, Default)]
struct LevelWork {
    /// `1 / a_ii`.
    inv_diagonal: Vec<f64>,
    /// Right-hand side and solution (unused at level 0: the caller's).
    b: Vec<f64>,
    x: Vec<f64>,
    residual: Vec<f64>,
    /// Scratch of the smoother.
    start: Vec<f64>,
    /// Damping of the smoother, `4 / (3 λ_max(D⁻¹ A))`.
    omega: f64,
    /// Partial sums of the eigenvalue estimate.
    partials: Vec<f64>,
}

/// The solve of the coarsest level.
#[derive(Clone, Debug, Default)]
struct CoarsestSolve {
    /// Rows of the dense factor (0: no dense factor, smooth instead).
    n: usize,
    /// Lower Cholesky factor, row-major `n × n`.
    factor: Vec<f64>,
}

/// Rows of one block of a sparse product, with a dense accumulator over the
/// columns.
#[derive(Clone, Debug, Default)]
struct ProductBlock {
    /// Zero between rows.
    accumulator: Vec<f64>,
    col: Vec<u32>,
    val: Vec<f64>,
    /// End of each row of the block in `col` / `val`.
    row_end: Vec<usize>,
}

impl Multigrid {
    /// Builds the hierarchy for `a` (symmetric positive definite, the
    /// contract of [`CsrMatrix`]).
    pub fn setup(&mut self, a: &CsrMatrix) {
        let mut rows = a.rows();
        let mut depth = 1;
        loop {
            let k = depth - 1;
            self.grow(depth + 1);
            let (fine, coarse) = self.matrices.split_at_mut(depth);
            let level = if k == 0 { a } else { &fine[k] };
            let work = &mut self.work[k];
            work.inv_diagonal.resize(rows, 0.0);
            let gershgorin = inverse_diagonal(level, &mut work.inv_diagonal);
            for v in [&mut work.residual, &mut work.start] {
                v.resize(rows, 0.0);
            }
            let coarsest = rows <= COARSEST_ROWS || depth == MAX_LEVELS;
            let transfer = &mut self.transfers[k];
            // The aggregation is sequential and the power iterations are
            // many small loops; neither needs the other, so they overlap.
            let (lambda, coarse_rows) = rayon::join(
                || {
                    largest_eigenvalue(
                        level,
                        &work.inv_diagonal,
                        gershgorin,
                        &mut work.residual,
                        &mut work.start,
                        &mut work.partials,
                    )
                },
                || {
                    if coarsest {
                        return 0;
                    }
                    strong_couplings(level, transfer);
                    aggregate(transfer)
                },
            );
            work.omega = 4.0 / (3.0 * lambda);
            if coarsest {
                break;
            }
            if coarse_rows == 0 || coarse_rows as f64 > STALL_RATIO * rows as f64 {
                break;
            }
            smoothed_prolongator(transfer, work.omega);
            galerkin(
                level,
                transfer,
                coarse_rows,
                &mut coarse[0],
                &mut self.first_product,
                &mut self.second_product,
            );
            let next = &mut self.work[depth];
            for v in [&mut next.b, &mut next.x] {
                v.resize(coarse_rows, 0.0);
            }
            rows = coarse_rows;
            depth += 1;
        }
        self.depth = depth;
        let last = if depth == 1 {
            a
        } else {
            &self.matrices[depth - 1]
        };
        self.coarsest.factor_from(last);
    }

    /// Levels of the current hierarchy (1: the caller's matrix alone).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// `z = M⁻¹ r`: one V-cycle for the matrix `a` given to
    /// [`Multigrid::setup`].
    pub fn apply(&mut self, a: &CsrMatrix, r: &[f64], z: &mut [f64]) {
        let last = self.depth - 1;
        // Down: smooth, restrict the residual.
        for k in 0..last {
            let (upper, lower) = self.work.split_at_mut(k + 1);
            let here = &mut upper[k];
            let (level, b, x) =
                operands(k, a, &self.matrices, (r, &mut *z), (&here.b, &mut here.x));
            smooth(
                level,
                &here.inv_diagonal,
                here.omega,
                b,
                x,
                &mut here.start,
                true,
            );
            residual(level, b, x, &mut here.residual);
            multiply(
                &self.transfers[k].restrictor,
                &here.residual,
                &mut lower[0].b,
            );
        }
        // Coarsest.
        {
            let here = &mut self.work[last];
            let (level, b, x) = operands(
                last,
                a,
                &self.matrices,
                (r, &mut *z),
                (&here.b, &mut here.x),
            );
            let smoother = (&here.inv_diagonal[..], here.omega, &mut here.start[..]);
            self.coarsest.solve(level, smoother, b, x);
        }
        // Up: correct, smooth backwards.
        for k in (0..last).rev() {
            let (upper, lower) = self.work.split_at_mut(k + 1);
            let here = &mut upper[k];
            let (level, b, x) =
                operands(k, a, &self.matrices, (r, &mut *z), (&here.b, &mut here.x));
            correct_and_smooth(
                level,
                (&here.inv_diagonal, here.omega),
                b,
                (&self.transfers[k].prolongator, &lower[0].x),
                x,
                &mut here.start,
            );
        }
    }

    /// Makes room for `levels` levels (keeps what exists).
    fn grow(&mut self, levels: usize) {
        if self.matrices.len() < levels {
            self.matrices.resize_with(levels, CsrMatrix::new);
            self.transfers.resize_with(levels, Transfer::default);
            self.work.resize_with(levels, LevelWork::default);
        }
    }
}

/// Level `k`'s matrix, right-hand side and solution: at level 0 the
/// caller's (`a`, `r`, `z`), below it the hierarchy's own.
fn operands<'a>(
    k: usize,
    a: &'a CsrMatrix,
    matrices: &'a [CsrMatrix],
    caller: (&'a [f64], &'a mut [f64]),
    own: (&'a [f64], &'a mut [f64]),
) -> (&'a CsrMatrix, &'a [f64], &'a mut [f64]) {
    if k == 0 {
        (a, caller.0, caller.1)
    } else {
        (&matrices[k], own.0, own.1)
    }
}

/// `out_i = 1 / a_ii` (1 for a non-positive diagonal, which an SPD matrix
/// does not have); returns the Gershgorin bound `max_i Σ_j |a_ij| / a_ii`
/// of `λ_max(D⁻¹ A)`.
fn inverse_diagonal(a: &CsrMatrix, out: &mut [f64]) -> f64 {
    out.par_iter_mut()
        .enumerate()
        .with_min_len(ROW_GRAIN)
        .map(|(i, d)| {
            let v = a.diagonal_entry(i);
            *d = if v > 0.0 { 1.0 / v } else { 1.0 };
            a.row(i).1.iter().map(|v| v.abs()).sum::<f64>() * *d
        })
        .reduce(|| 0.0, f64::max)
}

/// `|a_ij| ≥ θ √(a_ii a_jj)`, without the square root.
#[inline]
fn is_strong(a_ij: f64, a_ii: f64, a_jj: f64) -> bool {
    a_ij * a_ij >= STRENGTH * STRENGTH * a_ii * a_jj
}

/// The strong couplings of each row into `t.strong` (diagonal excluded) and
/// the row sums into `t.row_sum`.
fn strong_couplings(a: &CsrMatrix, t: &mut Transfer) {
    let n = a.rows();
    t.diagonal.resize(n, 0.0);
    a.diagonal_into(&mut t.diagonal);
    t.row_sum.resize(n, 0.0);
    let d = &t.diagonal;
    let strong = &mut t.strong;
    strong.row_start.resize(n + 1, 0);
    t.row_sum
        .par_iter_mut()
        .zip(strong.row_start[1..].par_iter_mut())
        .enumerate()
        .with_min_len(ROW_GRAIN)
        .for_each(|(i, (sum, len))| {
            let (cols, vals) = a.row(i);
            let mut count = 0;
            let mut total = 0.0;
            for (&j, &v) in cols.iter().zip(vals) {
                total += v;
                let j = j as usize;
                count += usize::from(j != i && is_strong(v, d[i], d[j]));
            }
            *sum = total;
            *len = count;
        });
    strong.lengths_to_offsets();
    let CsrMatrix {
        row_start,
        col,
        val,
    } = strong;
    crate::parallel::fill_rows(0..n, row_start, col, val, &|i, sc, sv| {
        let (cols, vals) = a.row(i);
        let mut k = 0;
        for (&j, &v) in cols.iter().zip(vals) {
            if j as usize != i && is_strong(v, d[i], d[j as usize]) {
                sc[k] = j;
                sv[k] = v;
                k += 1;
            }
        }
    });
}

/// Greedy aggregation (see the module notes) over `t.strong`; returns the
/// number of aggregates and leaves each row's in `t.aggregate` ([`NONE`]
/// for rows with no strong coupling).
fn aggregate(t: &mut Transfer) -> usize {
    let strong = &t.strong;
    let n = strong.rows();
    let agg = &mut t.aggregate;
    agg.clear();
    agg.resize(n, NONE);
    let mut count = 0u32;
    // Pass 1: rows whose strong neighbourhood is wholly free.
    for i in 0..n {
        let (cols, _) = strong.row(i);
        if agg[i] != NONE || cols.is_empty() || cols.iter().any(|&j| agg[j as usize] != NONE) {
            continue;
        }
        agg[i] = count;
        for &j in cols {
            agg[j as usize] = count;
        }
        count += 1;
    }
    // Pass 2: join the strongest neighbour's first-pass aggregate.
    t.first_pass.clear();
    t.first_pass.extend_from_slice(agg);
    for (i, a) in agg.iter_mut().enumerate() {
        if *a != NONE {
            continue;
        }
        let (cols, vals) = strong.row(i);
        let mut best = (0.0, NONE);
        for (&j, &v) in cols.iter().zip(vals) {
            let first = t.first_pass[j as usize];
            if first != NONE && v.abs() > best.0 {
                best = (v.abs(), first);
            }
        }
        *a = best.1;
    }
    // Pass 3: what is left, with its free strong neighbours.
    for i in 0..n {
        let (cols, _) = strong.row(i);
        if agg[i] != NONE || cols.is_empty() {
            continue;
        }
        agg[i] = count;
        for &j in cols {
            if agg[j as usize] == NONE {
                agg[j as usize] = count;
            }
        }
        count += 1;
    }
    count as usize
}

/// `P = (I − ω D_F⁻¹ A_F) P0` into `t.prolongator` (columns in order of
/// first appearance in the row).
fn smoothed_prolongator(t: &mut Transfer, omega: f64) {
    let Transfer {
        strong,
        row_sum,
        diagonal,
        filtered_diagonal,
        aggregate: agg,
        prolongator: p,
        ..
    } = t;
    let n = strong.rows();
    filtered_diagonal.resize(n, 0.0);
    p.row_start.resize(n + 1, 0);
    // Pass 1: filtered diagonals (the row sum less the strong entries) and
    // row lengths.
    filtered_diagonal
        .par_iter_mut()
        .zip(p.row_start[1..].par_iter_mut())
        .enumerate()
        .with_min_len(ROW_GRAIN)
        .for_each(|(i, (df, len))| {
            let (cols, vals) = strong.row(i);
            let mut strong_sum = 0.0;
            let mut distinct = usize::from(agg[i] != NONE);
            for (k, (&j, &v)) in cols.iter().zip(vals).enumerate() {
                strong_sum += v;
                let c = agg[j as usize];
                let new = c != agg[i] && !cols[..k].iter().any(|&e| agg[e as usize] == c);
                distinct += usize::from(new);
            }
            let lumped = row_sum[i] - strong_sum;
            *df = if lumped > 0.0 { lumped } else { diagonal[i] };
            *len = distinct;
        });
    p.lengths_to_offsets();
    // Pass 2: the entries.
    let (agg, df) = (&*agg, &*filtered_diagonal);
    let CsrMatrix {
        row_start,
        col,
        val,
    } = p;
    crate::parallel::fill_rows(0..n, row_start, col, val, &|i, pc, pv| {
        let mut used = 0;
        let mut add = |c: u32, v: f64| {
            match pc[..used].iter().position(|&x| x == c) {
                Some(k) => pv[k] += v,
                None => {
                    pc[used] = c;
                    pv[used] = v;
                    used += 1;
                }
            };
        };
        if agg[i] != NONE {
            add(agg[i], 1.0 - omega);
        }
        let (cols, vals) = strong.row(i);
        for (&j, &v) in cols.iter().zip(vals) {
            add(agg[j as usize], -omega * v / df[i]);
        }
        debug_assert_eq!(used, pc.len());
    });
}

/// `out = pᵀ` for `p` with `columns` columns (rows of `out` ascending).
fn transpose(p: &CsrMatrix, columns: usize, out: &mut CsrMatrix, next: &mut Vec<usize>) {
    out.row_start.clear();
    out.row_start.resize(columns + 1, 0);
    for &c in &p.col {
        out.row_start[c as usize + 1] += 1;
    }
    for c in 0..columns {
        out.row_start[c + 1] += out.row_start[c];
    }
    out.col.resize(p.nnz(), 0);
    out.val.resize(p.nnz(), 0.0);
    next.clear();
    next.extend_from_slice(&out.row_start[..columns]);
    for i in 0..p.rows() {
        let (cols, vals) = p.row(i);
        for (&c, &v) in cols.iter().zip(vals) {
            let slot = &mut next[c as usize];
            out.col[*slot] = i as u32;
            out.val[*slot] = v;
            *slot += 1;
        }
    }
}

/// `coarse = Pᵀ A P`, with the restrictor `Pᵀ` into `t.restrictor`: `T =
/// A P` by blocks of rows of `A` (beside the sequential transpose), then
/// `Pᵀ T` by blocks of coarse rows, then the blocks joined into one matrix.
fn galerkin(
    a: &CsrMatrix,
    t: &mut Transfer,
    coarse_rows: usize,
    coarse: &mut CsrMatrix,
    first: &mut Vec<ProductBlock>,
    second: &mut Vec<ProductBlock>,
) {
    let Transfer {
        prolongator: p,
        restrictor,
        next_slot,
        ..
    } = t;
    let p = &*p;
    let ((), fine_len) = rayon::join(
        || transpose(p, coarse_rows, restrictor, next_slot),
        || {
            product(a.rows(), coarse_rows, first, &|i, acc, out| {
                let (cols, vals) = a.row(i);
                for (&j, &v) in cols.iter().zip(vals) {
                    let (pc, pv) = p.row(j as usize);
                    for (&c, &w) in pc.iter().zip(pv) {
                        accumulate(acc, out, c, v * w);
                    }
                }
            })
        },
    );
    let first: &[ProductBlock] = first;
    let t_row = |i: usize| {
        let b = &first[i / fine_len];
        let local = i % fine_len;
        let lo = if local == 0 { 0 } else { b.row_end[local - 1] };
        (&b.col[lo..b.row_end[local]], &b.val[lo..b.row_end[local]])
    };
    let r = &*restrictor;
    let coarse_len = product(coarse_rows, coarse_rows, second, &|c, acc, out| {
        let (rc, rv) = r.row(c);
        for (&i, &w) in rc.iter().zip(rv) {
            let (tc, tv) = t_row(i as usize);
            for (&k, &v) in tc.iter().zip(tv) {
                accumulate(acc, out, k, w * v);
            }
        }
    });
    coarse.clear();
    for (b, block) in second.iter().enumerate() {
        let rows_here = coarse_len.min(coarse_rows.saturating_sub(b * coarse_len));
        let base = coarse.col.len();
        coarse.col.extend_from_slice(&block.col);
        coarse.val.extend_from_slice(&block.val);
        for &end in &block.row_end[..rows_here] {
            coarse.row_start.push(base + end);
        }
    }
}

/// Adds `v` to column `c` of the row being built. A column is listed when
/// its sum is zero on arrival (so it may be listed twice if the sum came
/// back to zero exactly; [`product`] keeps the first, non-zero, sum).
#[inline]
fn accumulate(acc: &mut [f64], out: &mut Vec<u32>, c: u32, v: f64) {
    let sum = &mut acc[c as usize];
    if *sum == 0.0 {
        out.push(c);
    }
    *sum += v;
}

/// Builds `rows` rows of a sparse product into `blocks` (one per block of
/// consecutive rows, in parallel); `row(i, acc, cols)` adds row `i`'s
/// entries. Entries that sum to exactly zero are dropped. Returns the rows
/// per block.
fn product(
    rows: usize,
    columns: usize,
    blocks: &mut Vec<ProductBlock>,
    row: &(impl Fn(usize, &mut [f64], &mut Vec<u32>) + Sync),
) -> usize {
    let len = rows.div_ceil(PRODUCT_BLOCKS).max(MIN_PRODUCT_ROWS);
    let count = rows.div_ceil(len);
    if blocks.len() < count {
        blocks.resize_with(count, ProductBlock::default);
    }
    blocks[..count]
        .par_iter_mut()
        .enumerate()
        .for_each(|(b, block)| {
            if block.accumulator.len() < columns {
                block.accumulator.resize(columns, 0.0);
            }
            block.col.clear();
            block.val.clear();
            block.row_end.clear();
            for i in b * len..((b + 1) * len).min(rows) {
                let start = block.col.len();
                row(i, &mut block.accumulator, &mut block.col);
                // Compact the listed columns to those with a non-zero sum.
                let mut end = start;
                for k in start..block.col.len() {
                    let c = block.col[k];
                    let sum = std::mem::take(&mut block.accumulator[c as usize]);
                    if sum != 0.0 {
                        block.col[end] = c;
                        block.val.push(sum);
                        end += 1;
                    }
                }
                block.col.truncate(end);
                block.row_end.push(end);
            }
        });
    // Which rows a block holds changes from solve to solve (the flow moves,
    // a renumbering reorders the particles). A block with less room than
    // the largest block gets room for half as much again, so that a block
    // outgrowing its own last size does not allocate in a steady-state step.
    let largest = blocks[..count]
        .iter()
        .map(|b| b.col.len())
        .max()
        .unwrap_or(0);
    for block in &mut blocks[..count] {
        if block.col.capacity() < largest {
            block.col.reserve(largest * 3 / 2 - block.col.len());
        }
        if block.val.capacity() < largest {
            block.val.reserve(largest * 3 / 2 - block.val.len());
        }
    }
    for block in &mut blocks[count..] {
        block.col.clear();
        block.val.clear();
        block.row_end.clear();
    }
    len
}

/// Damped Jacobi, `x ← x + ω D⁻¹ (b − A x)`; from `x = 0` when
/// `from_zero` (then no product is needed). `next` is scratch.
fn smooth(
    a: &CsrMatrix,
    work_inv_diagonal: &[f64],
    omega: f64,
    b: &[f64],
    x: &mut [f64],
    next: &mut [f64],
    from_zero: bool,
) {
    let d = work_inv_diagonal;
    if from_zero {
        for_rows(x, None, &|i, x| *x = omega * d[i] * b[i]);
        return;
    }
    sweep(a, (d, omega), b, x, next);
    let next: &[f64] = next;
    split_rows(x, None, &|first, x| {
        x.copy_from_slice(&next[first..first + x.len()]);
    });
}

/// One damped Jacobi sweep from `from` into `into`:
/// `into = from + ω D⁻¹ (b − A from)`.
fn sweep(
    a: &CsrMatrix,
    (inv_diagonal, omega): (&[f64], f64),
    b: &[f64],
    from: &[f64],
    into: &mut [f64],
) {
    let d = inv_diagonal;
    for_rows(into, Some(&a.row_start), &|i, y| {
        *y = from[i] + omega * d[i] * (b[i] - a.row_dot(i, from));
    });
}

/// An upper estimate of the largest eigenvalue of `D⁻¹ A`: 1.1 times the
/// Rayleigh-type estimate after [`POWER_STEPS`] power iterations from a
/// fixed vector, capped by the Gershgorin bound `gershgorin`. `v`, `w` and
/// `partials` are scratch.
fn largest_eigenvalue(
    a: &CsrMatrix,
    inv_diagonal: &[f64],
    gershgorin: f64,
    v: &mut [f64],
    w: &mut [f64],
    partials: &mut Vec<f64>,
) -> f64 {
    let n = a.rows();
    if n == 0 {
        return 1.0;
    }
    v.par_iter_mut()
        .enumerate()
        .with_min_len(ROW_GRAIN)
        .for_each(|(i, v)| *v = ((i * 7919 + 13) % 101) as f64 / 101.0 - 0.5);
    let mut estimate = 0.0;
    for _ in 0..POWER_STEPS {
        let vr: &[f64] = v;
        for_rows(w, Some(&a.row_start), &|i, w| {
            *w = inv_diagonal[i] * a.row_dot(i, vr);
        });
        let (vv, ww) = (norm_squared(v, partials), norm_squared(w, partials));
        if !(vv > 0.0 && ww > 0.0) {
            break;
        }
        estimate = (ww / vv).sqrt();
        let scale = 1.0 / ww.sqrt();
        v.par_iter_mut()
            .zip(w.par_iter())
            .with_min_len(ROW_GRAIN)
            .for_each(|(v, w)| *v = w * scale);
    }
    (1.1 * estimate).min(gershgorin).max(f64::MIN_POSITIVE)
}

/// `|v|²`, summed by fixed chunks in order (independent of the threads).
fn norm_squared(v: &[f64], partials: &mut Vec<f64>) -> f64 {
    partials.resize(v.len().div_ceil(REDUCTION_ROWS), 0.0);
    partials
        .par_iter_mut()
        .zip(v.par_chunks(REDUCTION_ROWS))
        .for_each(|(p, c)| *p = c.iter().map(|x| x * x).sum());
    partials.iter().sum()
}

/// `r = b − A x`.
fn residual(a: &CsrMatrix, b: &[f64], x: &[f64], r: &mut [f64]) {
    for_rows(r, Some(&a.row_start), &|i, r| *r = b[i] - a.row_dot(i, x));
}

/// `y = M x` for a rectangular `m`.
fn multiply(m: &CsrMatrix, x: &[f64], y: &mut [f64]) {
    for_rows(y, Some(&m.row_start), &|i, y| *y = m.row_dot(i, x));
}

/// The way up from level `k`: `x ← x + P x_c` (the coarse correction),
/// then one [`sweep`] from there. The corrected `x` goes to `scratch` and
/// the sweep writes back into `x`, which spares [`smooth`]'s copy (a pass
/// over `x`, and a hand-over between threads) and gives the same bits.
fn correct_and_smooth(
    a: &CsrMatrix,
    smoother: (&[f64], f64),
    b: &[f64],
    (prolongator, coarse_x): (&CsrMatrix, &[f64]),
    x: &mut [f64],
    scratch: &mut [f64],
) {
    let current: &[f64] = x;
    let scratch = &mut scratch[..current.len()];
    for_rows(scratch, Some(&prolongator.row_start), &|i, s| {
        let (cols, vals) = prolongator.row(i);
        *s = current[i] + sparse_dot(cols, vals, coarse_x);
    });
    sweep(a, smoother, b, scratch, x);
}

impl CoarsestSolve {
    /// Factors `a` densely if it is small enough; otherwise marks the level
    /// for smoothing.
    fn factor_from(&mut self, a: &CsrMatrix) {
        let n = a.rows();
        if n > DENSE_ROWS {
            self.n = 0;
            return;
        }
        self.n = n;
        let f = &mut self.factor;
        f.clear();
        f.resize(n * n, 0.0);
        for i in 0..n {
            let (cols, vals) = a.row(i);
            for (&j, &v) in cols.iter().zip(vals) {
                f[i * n + j as usize] += v;
            }
        }
        // Cholesky, lower triangle in place, row by row.
        for i in 0..n {
            for j in 0..=i {
                let mut s = f[i * n + j];
                for k in 0..j {
                    s -= f[i * n + k] * f[j * n + k];
                }
                if i == j {
                    // A pivot lost to rounding: keep the factor SPD.
                    let floor = 1e-12 * a.diagonal_entry(i).abs().max(f64::MIN_POSITIVE);
                    f[i * n + i] = if s > floor { s.sqrt() } else { floor.sqrt() };
                } else {
                    f[i * n + j] = s / f[j * n + j];
                }
            }
        }
    }

    /// `x ≈ A⁻¹ b`: the dense solve, or two smoothing sweeps when the
    /// level was too large to factor.
    fn solve(
        &self,
        a: &CsrMatrix,
        (inv_diagonal, omega, scratch): (&[f64], f64, &mut [f64]),
        b: &[f64],
        x: &mut [f64],
    ) {
        let n = self.n;
        if n == 0 && !b.is_empty() {
            smooth(a, inv_diagonal, omega, b, x, scratch, true);
            smooth(a, inv_diagonal, omega, b, x, scratch, false);
            return;
        }
        let f = &self.factor;
        for i in 0..n {
            let mut s = b[i];
            for k in 0..i {
                s -= f[i * n + k] * x[k];
            }
            x[i] = s / f[i * n + i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..n {
                s -= f[k * n + i] * x[k];
            }
            x[i] = s / f[i * n + i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 5-point Laplacian on an `nx × ny` grid with Dirichlet walls.
    fn poisson(nx: usize, ny: usize) -> CsrMatrix {
        let mut a = CsrMatrix::new();
        for y in 0..ny {
            for x in 0..nx {
                let i = y * nx + x;
                a.push(i as u32, 4.0);
                if x > 0 {
                    a.push((i - 1) as u32, -1.0);
                }
                if x + 1 < nx {
                    a.push((i + 1) as u32, -1.0);
                }
                if y > 0 {
                    a.push((i - nx) as u32, -1.0);
                }
                if y + 1 < ny {
                    a.push((i + nx) as u32, -1.0);
                }
                a.end_row();
            }
        }
        a
    }

    #[test]
    fn the_cycle_is_symmetric() {
        let a = poisson(70, 60);
        let mut mg = Multigrid::default();
        mg.setup(&a);
        assert!(mg.depth() >= 3, "depth {}", mg.depth());
        let n = a.rows();
        let u: Vec<f64> = (0..n).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
        let v: Vec<f64> = (0..n).map(|i| ((i * 104_729) % 97) as f64 - 48.0).collect();
        let (mut mu, mut mv) = (vec![0.0; n], vec![0.0; n]);
        mg.apply(&a, &u, &mut mu);
        mg.apply(&a, &v, &mut mv);
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let (uv, vu) = (dot(&v, &mu), dot(&u, &mv));
        assert!((uv - vu).abs() <= 1e-10 * uv.abs(), "{uv} vs {vu}");
        assert!(dot(&u, &mu) > 0.0);
    }

    #[test]
    fn the_galerkin_matrix_is_pt_a_p() {
        let a = poisson(40, 30);
        let mut mg = Multigrid::default();
        mg.setup(&a);
        let (p, coarse) = (&mg.transfers[0].prolongator, &mg.matrices[1]);
        let nc = coarse.rows();
        // Check P^T A P e_J column by column on a few columns.
        for col in [0, nc / 3, nc - 1] {
            let mut e = vec![0.0; nc];
            e[col] = 1.0;
            let mut pe = vec![0.0; a.rows()];
            multiply(p, &e, &mut pe);
            let mut ape = vec![0.0; a.rows()];
            a.mul_vec(&pe, &mut ape);
            let mut ptape = vec![0.0; nc];
            multiply(&mg.transfers[0].restrictor, &ape, &mut ptape);
            for (row, v) in ptape.iter().enumerate() {
                assert!((v - coarse.get(row, col)).abs() < 1e-12, "({row}, {col})");
            }
        }
    }

    #[test]
    fn a_tiny_system_is_solved_directly() {
        let a = poisson(5, 4);
        let mut mg = Multigrid::default();
        mg.setup(&a);
        assert_eq!(mg.depth(), 1);
        let b: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let mut x = vec![0.0; 20];
        mg.apply(&a, &b, &mut x);
        let mut ax = vec![0.0; 20];
        a.mul_vec(&x, &mut ax);
        for (l, r) in ax.iter().zip(&b) {
            assert!((l - r).abs() < 1e-10);
        }
    }
}
