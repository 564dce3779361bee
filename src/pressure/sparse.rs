//! Compressed sparse row matrix.
//!
//! The pressure matrix is rebuilt every time step into the same
//! [`CsrMatrix`], whose vectors keep their capacity, so assembly does not
//! allocate in the steady state.

use rayon::prelude::*;

/// Rows handled by one rayon task in the parallel row loops.
pub(crate) const ROW_CHUNK: usize = 4096;

/// A square sparse matrix in CSR form. Rows are built in order with
/// [`CsrMatrix::push`] / [`CsrMatrix::end_row`] after [`CsrMatrix::clear`],
/// so the storage is reused from step to step.
///
/// Row `i` holds its entries at `row_start[i]..row_start[i + 1]` of `col` and
/// `val`. Contract for the solvers ([`super::pcg::Pcg`]):
/// - the entries of a row may come in any column order (the PPE assembly
///   pushes the diagonal first, then the neighbours in neighbour-list order;
///   a diagonal found first is located in O(1));
/// - every row holds its diagonal entry;
/// - a column appears at most once per row (checked by a `debug_assert` in the
///   incomplete Cholesky factorisation, and by [`CsrMatrix::validate`]).
#[derive(Clone, Debug, Default)]
pub struct CsrMatrix {
    pub row_start: Vec<usize>,
    pub col: Vec<u32>,
    pub val: Vec<f64>,
}

impl CsrMatrix {
    /// An empty matrix (0 rows); call [`CsrMatrix::clear`] before pushing rows.
    pub fn new() -> Self {
        let mut m = Self::default();
        m.clear();
        m
    }

    /// Empties the matrix, keeping its storage.
    pub fn clear(&mut self) {
        self.row_start.clear();
        self.row_start.push(0);
        self.col.clear();
        self.val.clear();
    }

    /// Adds an entry to the row being built.
    pub fn push(&mut self, col: u32, val: f64) {
        self.col.push(col);
        self.val.push(val);
    }

    /// Closes the row being built.
    pub fn end_row(&mut self) {
        self.row_start.push(self.col.len());
    }

    /// The second half of a two-pass build: with the row lengths in
    /// `row_start[1..]` (written by a parallel first pass), turns them into
    /// offsets and sizes `col` and `val` to match, for a second pass that
    /// fills the rows (see [`crate::parallel::fill_rows`]).
    pub fn lengths_to_offsets(&mut self) {
        self.row_start[0] = 0;
        for r in 1..self.row_start.len() {
            self.row_start[r] += self.row_start[r - 1];
        }
        let nnz = self.row_start[self.row_start.len() - 1];
        // The count drifts from step to step; growing with a quarter to
        // spare keeps a steady state from reallocating at every new high.
        if nnz > self.col.capacity() {
            self.col.reserve_exact(nnz + nnz / 4 - self.col.len());
        }
        if nnz > self.val.capacity() {
            self.val.reserve_exact(nnz + nnz / 4 - self.val.len());
        }
        self.col.resize(nnz, 0);
        self.val.resize(nnz, 0.0);
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.row_start.len().saturating_sub(1)
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.col.len()
    }

    /// Columns and values of row `i`, in stored order.
    #[inline]
    pub fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let (s, e) = (self.row_start[i], self.row_start[i + 1]);
        (&self.col[s..e], &self.val[s..e])
    }

    /// Entry `(i, j)`: the sum of the stored entries with column `j` in row
    /// `i`, 0 if none. O(row length).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (cols, vals) = self.row(i);
        cols.iter()
            .zip(vals)
            .filter(|&(&c, _)| c as usize == j)
            .map(|(_, &v)| v)
            .sum()
    }

    /// The diagonal entry of row `i` (0 if absent). O(1) if it is stored
    /// first in the row.
    #[inline]
    pub fn diagonal_entry(&self, i: usize) -> f64 {
        let (cols, vals) = self.row(i);
        if cols.first() == Some(&(i as u32)) {
            return vals[0];
        }
        cols.iter()
            .position(|&c| c as usize == i)
            .map_or(0.0, |k| vals[k])
    }

    /// Writes the diagonal into `out` (`rows()` entries), in parallel.
    pub fn diagonal_into(&self, out: &mut [f64]) {
        assert_eq!(out.len(), self.rows(), "diagonal_into: length mismatch");
        out.par_iter_mut()
            .enumerate()
            .with_min_len(ROW_CHUNK)
            .for_each(|(i, d)| *d = self.diagonal_entry(i));
    }

    /// The diagonal as a new vector.
    pub fn diagonal(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.rows()];
        self.diagonal_into(&mut d);
        d
    }

    /// `(A x)_i`. The entries are summed in a fixed order: four interleaved
    /// partial sums over the stored order (entries `k ≡ 0, 1, 2, 3 mod 4`),
    /// combined as `(s0 + s1) + (s2 + s3)`, then the remaining entries in
    /// order. Deterministic; the four chains keep the loop from being bound
    /// by the latency of a single floating-point add.
    #[inline]
    pub fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let (cols, vals) = self.row(i);
        sparse_dot(cols, vals, x)
    }

    /// `y = A x`, in parallel over rows; each row is summed in the fixed order
    /// of [`CsrMatrix::row_dot`], so the result does not depend on the number
    /// of threads.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let n = self.rows();
        assert_eq!(x.len(), n, "mul_vec: x has the wrong length");
        assert_eq!(y.len(), n, "mul_vec: y has the wrong length");
        y.par_chunks_mut(ROW_CHUNK).enumerate().for_each(|(c, yc)| {
            let r0 = c * ROW_CHUNK;
            for (k, yi) in yc.iter_mut().enumerate() {
                *yi = self.row_dot(r0 + k, x);
            }
        });
    }

    /// `true` if `|a_ij - a_ji| <= tol · max(|a_ij|, |a_ji|)` for every stored
    /// entry (an entry missing on the other side counts as 0). O(nnz · row
    /// length); meant for tests and debugging.
    pub fn is_symmetric(&self, tol: f64) -> bool {
        (0..self.rows()).into_par_iter().all(|i| {
            let (cols, _) = self.row(i);
            cols.iter().all(|&j| {
                let j = j as usize;
                let a = self.get(i, j);
                let b = self.get(j, i);
                (a - b).abs() <= tol * a.abs().max(b.abs())
            })
        })
    }

    /// Checks the structure: monotone row starts, columns in range, a
    /// diagonal in every row, no column twice in a row, finite values.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.rows();
        if self.row_start.first() != Some(&0) {
            return Err("row_start must begin with 0".into());
        }
        if self.row_start.windows(2).any(|w| w[0] > w[1]) {
            return Err("row_start is not monotone".into());
        }
        if self.row_start[n] != self.col.len() || self.col.len() != self.val.len() {
            return Err("row_start, col and val lengths disagree".into());
        }
        for i in 0..n {
            let (cols, vals) = self.row(i);
            if let Some(&c) = cols.iter().find(|&&c| c as usize >= n) {
                return Err(format!("row {i}: column {c} out of range (n = {n})"));
            }
            if !cols.contains(&(i as u32)) {
                return Err(format!("row {i}: no diagonal entry"));
            }
            if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
                return Err(format!("row {i}: non-finite value {v}"));
            }
            for (k, c) in cols.iter().enumerate() {
                if cols[k + 1..].contains(c) {
                    return Err(format!("row {i}: column {c} stored twice"));
                }
            }
        }
        Ok(())
    }
}

/// `Σ_k vals[k] · x[cols[k]]` in the fixed order documented on
/// [`CsrMatrix::row_dot`].
#[inline]
pub fn sparse_dot(cols: &[u32], vals: &[f64], x: &[f64]) -> f64 {
    let c4 = cols.chunks_exact(4);
    let v4 = vals.chunks_exact(4);
    let (cr, vr) = (c4.remainder(), v4.remainder());
    let mut acc = [0.0; 4];
    for (c, v) in c4.zip(v4) {
        acc[0] += v[0] * x[c[0] as usize];
        acc[1] += v[1] * x[c[1] as usize];
        acc[2] += v[2] * x[c[2] as usize];
        acc[3] += v[3] * x[c[3] as usize];
    }
    let mut sum = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (&c, &v) in cr.iter().zip(vr) {
        sum += v * x[c as usize];
    }
    sum
}
