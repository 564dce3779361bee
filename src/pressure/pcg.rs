//! Preconditioned conjugate gradients for the pressure Poisson equation.
//!
//! [`Pcg::solve`] runs textbook PCG on a symmetric positive definite
//! [`CsrMatrix`], warm-started from the `x` passed in, with one of four
//! preconditioners:
//! - [`Preconditioner::Jacobi`]: `M = diag(A)`, applied in parallel and fused
//!   into the vector update;
//! - [`Preconditioner::IncompleteCholesky`]: IC(0), `M = L D Lᵀ` with `L` unit
//!   lower triangular on the sparsity pattern of the lower part of `A`,
//!   refactored at every solve (the matrix changes every time step). Copying
//!   the lower part out of `A` (with each row sorted by column) is parallel;
//!   the factorisation (up-looking, O(Σ_i Σ_{j ∈ row i} |row j|)), the
//!   transpose of `L` and the two triangular solves are sequential;
//! - [`Preconditioner::ParallelIncompleteCholesky`]: the same IC(0) of a
//!   symmetric reordering `P A Pᵀ`. The rows are cut into [`ic_parts`] runs of
//!   consecutive rows; a row coupled to a later run joins the separator,
//!   ordered last. Every other row of a run couples only to its own run and
//!   to the separator, so the runs (blocks) are factored and solved in
//!   parallel, and only the separator rows go one after another (after the
//!   blocks in the factorisation and the forward solve, before them in the
//!   backward solve). Nothing is dropped beyond IC(0)'s own fill, so the
//!   iteration count is that of IC(0) in a slightly different order. The
//!   separator is small when consecutive rows are nearby particles (the
//!   lattice order of a scene, which the flow keeps roughly): 7 % of the
//!   rows of a 2 mm dam break;
//! - [`Preconditioner::Multigrid`]: one V-cycle of smoothed-aggregation
//!   algebraic multigrid ([`super::amg`]), set up anew at every solve.
//!
//! # Determinism
//! For a given input the result is bit-identical whatever the number of rayon
//! threads: every reduction (dot products, norms) sums fixed-size chunks of
//! [`REDUCTION_CHUNK`] elements in parallel, stores the partial sums by chunk
//! index, and adds them sequentially in chunk order; matrix-vector products
//! sum each row in the fixed order of [`CsrMatrix::row_dot`]; vector updates
//! are element-wise; each IC(0) row is factored and solved by one thread in
//! a fixed order, and the partition into blocks depends on the matrix alone.
//!
//! # Cost per iteration
//! One sparse matrix-vector product followed by a dot product, one fused
//! update pass (`x`, `r`, `|r|²`, and for Jacobi also `z` and `r·z`), one `p`
//! update, and for IC(0) the two triangular solves plus one dot product
//! (plus, reordered, a gather and a scatter). All work vectors live in
//! [`Pcg`] and are reused: a solve of the same size as the previous one does
//! not allocate.

use rayon::prelude::*;

use super::amg::Multigrid;
use super::ic0::{Ic0, ic_parts};
use super::sparse::CsrMatrix;
use crate::parallel::{for_rows, split_rows};
use crate::solver::settings::Preconditioner;

/// Length of the fixed chunks over which reductions are split (and rows of
/// the fused matrix-vector products are grouped). Changing it changes the
/// rounding of the results, not their independence of the thread count.
pub const REDUCTION_CHUNK: usize = 4096;

/// Rows per parallel task of the Jacobi preconditioner's loop. Much smaller
/// than [`REDUCTION_CHUNK`]: a system of 5,000–15,000 unknowns (a typical
/// liquid stage) is two to four reduction chunks, which two threads cannot
/// share evenly. The matrix-vector products and the `p` update are split
/// by [`split_rows`] instead, one run of rows per thread; neither carries a
/// reduction, so how they are split does not change a result.
const ROW_GRAIN: usize = 256;

/// Result of one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CgOutcome {
    pub iterations: usize,
    /// Final relative residual `|b - A x| / |b|` (0 when `b = 0`).
    pub residual: f64,
    pub converged: bool,
}

/// Workspace of the solver, reused between solves.
#[derive(Clone, Debug, Default)]
pub struct Pcg {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    inv_diag: Vec<f64>,
    partials: Vec<[f64; 2]>,
    /// Work vector of the reordered IC(0) solves.
    y: Vec<f64>,
    ic: Ic0,
    multigrid: Multigrid,
}

impl Pcg {
    /// An empty workspace; it grows to the size of the first system solved.
    pub fn new() -> Self {
        Self::default()
    }

    /// Solves `A x = b` for symmetric positive definite `A`, starting from the
    /// `x` passed in (warm start). Deterministic for a given input whatever
    /// the thread count.
    ///
    /// Stops when `|r| / |b| <= tolerance`. The recursively updated residual
    /// decides first; the true residual `b - A x` is then recomputed and, if
    /// it has drifted above the tolerance, CG restarts from it (so
    /// `converged` always refers to the true residual). `b = 0` gives `x = 0`,
    /// converged in 0 iterations. A starting `x` that already satisfies the
    /// tolerance returns after 0 iterations without building the
    /// preconditioner. Reaching `max_iterations`, a breakdown (`pᵀA p <= 0`
    /// or a non-finite value: `A` not SPD, or NaN in the input) ends the solve
    /// with `converged = false`; `residual` is then the true relative residual
    /// of the `x` returned. A `b` whose norm is not finite (NaN, or `|b|²`
    /// overflowing) returns at once with `residual = NaN`, `x` untouched.
    ///
    /// `A` must satisfy the contract of [`CsrMatrix`] (diagonal present, no
    /// duplicate columns; any column order). A non-positive diagonal entry is
    /// treated as 1 by Jacobi. IC(0) guard: if a pivot `d_i` comes out not
    /// above `1e-12 · a_ii` (impossible in exact arithmetic for an M-matrix,
    /// possible for other SPD matrices), it is replaced by `a_ii` itself
    /// (by 1 if `a_ii <= 0`); `L D Lᵀ` stays SPD, only less accurate; see
    /// [`Pcg::ic_fallbacks`].
    ///
    /// # Panics
    /// If `b` or `x` does not have `a.rows()` entries, or a column index is
    /// out of range.
    pub fn solve(
        &mut self,
        a: &CsrMatrix,
        b: &[f64],
        x: &mut [f64],
        preconditioner: Preconditioner,
        tolerance: f64,
        max_iterations: usize,
    ) -> CgOutcome {
        let n = a.rows();
        assert_eq!(
            b.len(),
            n,
            "Pcg::solve: b has {} entries, A has {n} rows",
            b.len()
        );
        assert_eq!(
            x.len(),
            n,
            "Pcg::solve: x has {} entries, A has {n} rows",
            x.len()
        );
        self.resize(n);

        let b_norm = dot(b, b, &mut self.partials).sqrt();
        if b_norm == 0.0 {
            x.fill(0.0);
            return CgOutcome {
                iterations: 0,
                residual: 0.0,
                converged: true,
            };
        }
        if !b_norm.is_finite() {
            return CgOutcome {
                iterations: 0,
                residual: f64::NAN,
                converged: false,
            };
        }

        let mut rel = residual(a, b, x, &mut self.r, &mut self.partials).sqrt() / b_norm;
        if rel <= tolerance {
            return CgOutcome {
                iterations: 0,
                residual: rel,
                converged: true,
            };
        }

        match preconditioner {
            Preconditioner::Jacobi => {
                self.inv_diag
                    .par_iter_mut()
                    .enumerate()
                    .with_min_len(REDUCTION_CHUNK)
                    .for_each(|(i, d)| {
                        let v = a.diagonal_entry(i);
                        *d = if v > 0.0 { 1.0 / v } else { 1.0 };
                    });
            }
            Preconditioner::IncompleteCholesky => self.ic.factor(a, 1),
            Preconditioner::ParallelIncompleteCholesky => self.ic.factor(a, ic_parts(n)),
            Preconditioner::Multigrid => self.multigrid.setup(a),
        }

        let mut rz = self.precondition(a, preconditioner);
        self.p.copy_from_slice(&self.z);
        let mut iterations = 0;
        // `true` while `rel` is the true residual of the current `x`.
        let mut rel_is_true = true;
        let mut converged = false;
        while iterations < max_iterations {
            let pq = mul_dot(a, &self.p, &mut self.q, &mut self.partials);
            if !(pq > 0.0 && pq.is_finite() && rz.is_finite()) {
                break;
            }
            let alpha = rz / pq;
            iterations += 1;
            let (rr, rz_jacobi) = match preconditioner {
                Preconditioner::Jacobi => update_jacobi(
                    x,
                    &mut self.r,
                    &mut self.z,
                    &self.p,
                    &self.q,
                    &self.inv_diag,
                    alpha,
                    &mut self.partials,
                ),
                _ => (
                    update(x, &mut self.r, &self.p, &self.q, alpha, &mut self.partials),
                    0.0,
                ),
            };
            rel = rr.sqrt() / b_norm;
            rel_is_true = false;
            if rel <= tolerance {
                rel = residual(a, b, x, &mut self.r, &mut self.partials).sqrt() / b_norm;
                rel_is_true = true;
                if rel <= tolerance {
                    converged = true;
                    break;
                }
                // The recursive residual drifted: restart from the true one.
                rz = self.precondition(a, preconditioner);
                self.p.copy_from_slice(&self.z);
                continue;
            }
            if !rel.is_finite() {
                break;
            }
            let rz_new = match preconditioner {
                Preconditioner::Jacobi => rz_jacobi,
                _ => self.precondition(a, preconditioner),
            };
            let beta = rz_new / rz;
            rz = rz_new;
            update_direction(&mut self.p, &self.z, beta);
        }
        if !rel_is_true {
            rel = residual(a, b, x, &mut self.r, &mut self.partials).sqrt() / b_norm;
        }
        CgOutcome {
            iterations,
            residual: rel,
            converged,
        }
    }

    /// Pivots of the last IC(0) factorisation that were replaced by the
    /// diagonal (0 for a healthy factorisation).
    pub fn ic_fallbacks(&self) -> usize {
        self.ic.fallbacks
    }

    /// Sizes the work vectors for `n` unknowns (keeps the capacity).
    fn resize(&mut self, n: usize) {
        for v in [
            &mut self.r,
            &mut self.z,
            &mut self.p,
            &mut self.q,
            &mut self.inv_diag,
            &mut self.y,
        ] {
            v.clear();
            v.resize(n, 0.0);
        }
        self.partials.clear();
        self.partials.resize(n.div_ceil(REDUCTION_CHUNK), [0.0; 2]);
    }

    /// `z = M⁻¹ r`; returns `r · z`.
    fn precondition(&mut self, a: &CsrMatrix, preconditioner: Preconditioner) -> f64 {
        match preconditioner {
            Preconditioner::Jacobi => {
                self.z
                    .par_chunks_mut(ROW_GRAIN)
                    .zip(self.r.par_chunks(ROW_GRAIN))
                    .zip(self.inv_diag.par_chunks(ROW_GRAIN))
                    .for_each(|((z, r), d)| {
                        for ((z, r), d) in z.iter_mut().zip(r).zip(d) {
                            *z = r * d;
                        }
                    });
            }
            Preconditioner::IncompleteCholesky | Preconditioner::ParallelIncompleteCholesky => {
                self.ic.apply(&self.r, &mut self.z, &mut self.y)
            }
            Preconditioner::Multigrid => self.multigrid.apply(a, &self.r, &mut self.z),
        }
        dot(&self.r, &self.z, &mut self.partials)
    }
}

/// Sums the first partials in chunk order.
fn sum0(partials: &[[f64; 2]]) -> f64 {
    partials.iter().fold(0.0, |s, p| s + p[0])
}

/// Dot product of one chunk, four lanes.
#[inline]
fn chunk_dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (a4.remainder(), b4.remainder());
    for (x, y) in a4.zip(b4) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// `a · b`, deterministic (fixed chunks, partial sums added in order).
fn dot(a: &[f64], b: &[f64], partials: &mut [[f64; 2]]) -> f64 {
    partials
        .par_iter_mut()
        .zip(a.par_chunks(REDUCTION_CHUNK))
        .zip(b.par_chunks(REDUCTION_CHUNK))
        .for_each(|((p, a), b)| p[0] = chunk_dot(a, b));
    sum0(partials)
}

/// `r = b - A x`; returns `|r|²`.
fn residual(a: &CsrMatrix, b: &[f64], x: &[f64], r: &mut [f64], partials: &mut [[f64; 2]]) -> f64 {
    for_rows(r, Some(&a.row_start), &|i, r| *r = b[i] - a.row_dot(i, x));
    in_order_dot(r, r, partials)
}

/// `q = A p`; returns `p · q`.
fn mul_dot(a: &CsrMatrix, p: &[f64], q: &mut [f64], partials: &mut [[f64; 2]]) -> f64 {
    for_rows(q, Some(&a.row_start), &|i, q| *q = a.row_dot(i, p));
    in_order_dot(p, q, partials)
}

/// `a · b` with one accumulator per chunk, added element by element in
/// order (the rounding of the fused product-and-sum loops these passes
/// once were, kept so that a solve gives the same bits as before).
fn in_order_dot(a: &[f64], b: &[f64], partials: &mut [[f64; 2]]) -> f64 {
    partials
        .par_iter_mut()
        .zip(a.par_chunks(REDUCTION_CHUNK))
        .zip(b.par_chunks(REDUCTION_CHUNK))
        .for_each(|((p, a), b)| p[0] = a.iter().zip(b).fold(0.0, |acc, (x, y)| acc + x * y));
    sum0(partials)
}

/// `x += α p`, `r -= α q`; returns `|r|²`.
fn update(
    x: &mut [f64],
    r: &mut [f64],
    p: &[f64],
    q: &[f64],
    alpha: f64,
    partials: &mut [[f64; 2]],
) -> f64 {
    x.par_chunks_mut(REDUCTION_CHUNK)
        .zip(r.par_chunks_mut(REDUCTION_CHUNK))
        .zip(p.par_chunks(REDUCTION_CHUNK))
        .zip(q.par_chunks(REDUCTION_CHUNK))
        .zip(partials.par_iter_mut())
        .for_each(|((((x, r), p), q), part)| {
            let mut acc = 0.0;
            for (((x, r), p), q) in x.iter_mut().zip(r.iter_mut()).zip(p).zip(q) {
                *x += alpha * p;
                *r -= alpha * q;
                acc += *r * *r;
            }
            part[0] = acc;
        });
    sum0(partials)
}

/// `x += α p`, `r -= α q`, `z = D⁻¹ r`; returns `(|r|², r · z)`.
#[allow(clippy::too_many_arguments)]
fn update_jacobi(
    x: &mut [f64],
    r: &mut [f64],
    z: &mut [f64],
    p: &[f64],
    q: &[f64],
    inv_diag: &[f64],
    alpha: f64,
    partials: &mut [[f64; 2]],
) -> (f64, f64) {
    x.par_chunks_mut(REDUCTION_CHUNK)
        .zip(r.par_chunks_mut(REDUCTION_CHUNK))
        .zip(z.par_chunks_mut(REDUCTION_CHUNK))
        .zip(p.par_chunks(REDUCTION_CHUNK))
        .zip(q.par_chunks(REDUCTION_CHUNK))
        .zip(inv_diag.par_chunks(REDUCTION_CHUNK))
        .zip(partials.par_iter_mut())
        .for_each(|((((((x, r), z), p), q), d), part)| {
            let (mut rr, mut rz) = (0.0, 0.0);
            let it = x.iter_mut().zip(r.iter_mut()).zip(z.iter_mut());
            for ((((x, r), z), p), (q, d)) in it.zip(p).zip(q.iter().zip(d)) {
                *x += alpha * p;
                *r -= alpha * q;
                *z = *r * d;
                rr += *r * *r;
                rz += *r * *z;
            }
            *part = [rr, rz];
        });
    partials
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]))
}

/// `p = z + β p`.
fn update_direction(p: &mut [f64], z: &[f64], beta: f64) {
    split_rows(p, None, &|first, p| {
        for (p, z) in p.iter_mut().zip(&z[first..]) {
            *p = z + beta * *p;
        }
    });
}
