//! Preconditioned conjugate gradients on MPS-like pressure matrices, checked
//! against a dense direct solve.

use mps::neighbours::NeighbourList;
use mps::particles::Vec2;
use mps::pressure::pcg::{CgOutcome, Pcg};
use mps::pressure::sparse::CsrMatrix;
use mps::solver::settings::Preconditioner;
use nalgebra::{DMatrix, DVector};

const ALL: [Preconditioner; 4] = [
    Preconditioner::Jacobi,
    Preconditioner::IncompleteCholesky,
    Preconditioner::ParallelIncompleteCholesky,
    Preconditioner::Multigrid,
];

/// Small deterministic generator (xorshift64*), uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }

    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A 2D MPS pressure matrix: particles on a jittered `nx × ny` lattice of
/// spacing 1 (index order scrambled), weights `w = re/r - 1` for `r < re = 4`,
/// `A_ij = -w_ij`, `A_ii = Σ_j w_ij + extra_i`, where `extra_i > 0` on the
/// top two rows (free-surface neighbours with p = 0) and on a few random
/// rows. Rows are pushed diagonal first, then neighbours in neighbour-list
/// order, as the PPE assembly does.
fn mps_matrix(nx: usize, ny: usize, seed: u64) -> CsrMatrix {
    let mut rng = Rng::new(seed);
    let n = nx * ny;
    let mut positions = vec![Vec2::zeros(); n];
    let mut top = vec![false; n];
    for k in 0..n {
        let slot = (k * 7919 + 13) % n; // a permutation as n is not a multiple of 7919
        let (i, j) = (slot % nx, slot / nx);
        positions[k] = Vec2::new(
            i as f64 + 0.4 * (rng.next() - 0.5),
            j as f64 + 0.4 * (rng.next() - 0.5),
        );
        top[k] = j + 2 >= ny;
    }
    let re = 4.0;
    let mut list = NeighbourList::new();
    list.build(&positions, re);
    let mut a = CsrMatrix::new();
    for i in 0..n {
        let extra = if top[i] {
            3.0 + rng.next()
        } else if rng.next() < 0.01 {
            rng.next()
        } else {
            0.0
        };
        let start = a.col.len();
        a.push(i as u32, 0.0);
        let mut sum = extra;
        for &j in list.of(i) {
            let r = (positions[j as usize] - positions[i]).norm();
            let w = re / r - 1.0;
            a.push(j, -w);
            sum += w;
        }
        a.val[start] = sum;
        a.end_row();
    }
    a
}

fn random_vector(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    (0..n).map(|_| 2.0 * rng.next() - 1.0).collect()
}

fn dense(a: &CsrMatrix) -> DMatrix<f64> {
    let n = a.rows();
    let mut m = DMatrix::zeros(n, n);
    for i in 0..n {
        let (cols, vals) = a.row(i);
        for (&c, &v) in cols.iter().zip(vals) {
            m[(i, c as usize)] += v;
        }
    }
    m
}

fn dense_solve(a: &CsrMatrix, b: &[f64]) -> Vec<f64> {
    let chol = dense(a).cholesky().expect("test matrix must be SPD");
    chol.solve(&DVector::from_column_slice(b))
        .as_slice()
        .to_vec()
}

fn relative_error(x: &[f64], reference: &[f64]) -> f64 {
    let diff: f64 = x
        .iter()
        .zip(reference)
        .map(|(a, b)| (a - b) * (a - b))
        .sum();
    let norm: f64 = reference.iter().map(|b| b * b).sum();
    (diff / norm).sqrt()
}

fn solve(
    a: &CsrMatrix,
    b: &[f64],
    x0: &[f64],
    pre: Preconditioner,
    tol: f64,
    max: usize,
) -> (Vec<f64>, CgOutcome) {
    let mut x = x0.to_vec();
    let outcome = Pcg::new().solve(a, b, &mut x, pre, tol, max);
    (x, outcome)
}

#[test]
fn test_matrices_are_valid_and_symmetric() {
    let a = mps_matrix(30, 20, 1);
    a.validate().unwrap();
    assert!(a.is_symmetric(1e-14));
    assert!(a.nnz() > 40 * a.rows());
    let mut b = a.clone();
    b.val[1] *= 1.5;
    assert!(!b.is_symmetric(1e-10));
}

#[test]
fn mul_vec_matches_dense_product() {
    let a = mps_matrix(90, 60, 2); // 5400 rows: more than one chunk
    let x = random_vector(a.rows(), 3);
    let mut y = vec![0.0; a.rows()];
    a.mul_vec(&x, &mut y);
    let reference = dense(&a) * DVector::from_column_slice(&x);
    assert!(relative_error(&y, reference.as_slice()) < 1e-14);
    let d = a.diagonal();
    assert!((0..a.rows()).all(|i| d[i] == a.get(i, i) && d[i] > 0.0));
}

#[test]
fn pcg_matches_dense_solve() {
    for (nx, ny, seed) in [(20, 10, 1), (25, 36, 2), (50, 40, 3)] {
        let a = mps_matrix(nx, ny, seed);
        let b = random_vector(a.rows(), seed + 100);
        let exact = dense_solve(&a, &b);
        for pre in ALL {
            for x0 in [vec![0.0; a.rows()], random_vector(a.rows(), seed + 200)] {
                let (x, out) = solve(&a, &b, &x0, pre, 1e-13, 10_000);
                let err = relative_error(&x, &exact);
                println!("n = {} {pre:?}: {out:?}, error {err:.2e}", a.rows());
                assert!(out.converged, "{out:?}");
                assert!(out.residual <= 1e-13);
                assert!(err < 1e-8, "relative error {err:e}");
            }
        }
    }
}

#[test]
fn incomplete_cholesky_needs_fewer_iterations_than_jacobi() {
    for (nx, ny, seed) in [(20, 10, 4), (50, 40, 5)] {
        let a = mps_matrix(nx, ny, seed);
        let b = random_vector(a.rows(), seed);
        let x0 = vec![0.0; a.rows()];
        let (_, jacobi) = solve(&a, &b, &x0, Preconditioner::Jacobi, 1e-8, 10_000);
        let (_, ic) = solve(
            &a,
            &b,
            &x0,
            Preconditioner::IncompleteCholesky,
            1e-8,
            10_000,
        );
        println!(
            "n = {}: Jacobi {} iterations, IC(0) {} iterations",
            a.rows(),
            jacobi.iterations,
            ic.iterations
        );
        assert!(jacobi.converged && ic.converged);
        assert!(ic.iterations < jacobi.iterations);
    }
}

#[test]
fn bit_identical_with_one_and_two_threads() {
    // 12,000 unknowns: several reduction chunks.
    let a = mps_matrix(120, 100, 6);
    let b = random_vector(a.rows(), 7);
    for pre in ALL {
        let run = |threads: usize| {
            common::with_threads(threads, || {
                let mut x = vec![0.0; a.rows()];
                let out = Pcg::new().solve(&a, &b, &mut x, pre, 1e-10, 10_000);
                let mut y = vec![0.0; a.rows()];
                a.mul_vec(&x, &mut y);
                (x, out, y)
            })
        };
        let one = run(1);
        let two = run(2);
        assert!(one.1.converged);
        assert_eq!(one.1, two.1);
        assert!(
            one.0
                .iter()
                .zip(&two.0)
                .all(|(p, q)| p.to_bits() == q.to_bits())
        );
        assert!(
            one.2
                .iter()
                .zip(&two.2)
                .all(|(p, q)| p.to_bits() == q.to_bits())
        );
    }
}

#[test]
fn warm_start_from_exact_solution() {
    let a = mps_matrix(30, 30, 8);
    let b = random_vector(a.rows(), 9);
    let exact = dense_solve(&a, &b);
    for pre in ALL {
        let (x, out) = solve(&a, &b, &exact, pre, 1e-8, 1000);
        assert!(out.converged);
        assert!(out.iterations <= 1, "{out:?}");
        assert!(relative_error(&x, &exact) < 1e-8);
    }
}

#[test]
fn too_few_iterations_is_reported() {
    let a = mps_matrix(60, 40, 10);
    let b = random_vector(a.rows(), 11);
    for pre in ALL {
        let (x, out) = solve(&a, &b, &vec![0.0; a.rows()], pre, 1e-10, 2);
        assert!(!out.converged);
        assert_eq!(out.iterations, 2);
        assert!(out.residual > 1e-10);
        // The residual reported is the true one.
        let mut ax = vec![0.0; a.rows()];
        a.mul_vec(&x, &mut ax);
        let r: f64 = ax.iter().zip(&b).map(|(p, q)| (p - q) * (p - q)).sum();
        let bn: f64 = b.iter().map(|q| q * q).sum();
        assert!((r.sqrt() / bn.sqrt() - out.residual).abs() <= 1e-12 * out.residual);
    }
}

#[test]
fn zero_right_hand_side_gives_zero() {
    let a = mps_matrix(10, 10, 12);
    for pre in ALL {
        let (x, out) = solve(&a, &vec![0.0; 100], &vec![1.0; 100], pre, 1e-8, 100);
        assert_eq!(
            out,
            CgOutcome {
                iterations: 0,
                residual: 0.0,
                converged: true
            }
        );
        assert!(x.iter().all(|&v| v == 0.0));
    }
}

#[test]
fn empty_system() {
    let a = CsrMatrix::new();
    let mut x: Vec<f64> = Vec::new();
    let out = Pcg::new().solve(
        &a,
        &[],
        &mut x,
        Preconditioner::IncompleteCholesky,
        1e-8,
        10,
    );
    assert!(out.converged);
}

#[test]
fn incomplete_cholesky_is_exact_on_a_tridiagonal_matrix() {
    // No fill-in: IC(0) is the exact Cholesky factor, PCG converges at once.
    let n = 500;
    let mut a = CsrMatrix::new();
    for i in 0..n {
        // Columns deliberately out of order.
        if i + 1 < n {
            a.push(i as u32 + 1, -1.0);
        }
        a.push(i as u32, 2.0 + 0.01 * (i % 3) as f64);
        if i > 0 {
            a.push(i as u32 - 1, -1.0);
        }
        a.end_row();
    }
    let b = random_vector(n, 13);
    let (x, out) = solve(
        &a,
        &b,
        &vec![0.0; n],
        Preconditioner::IncompleteCholesky,
        1e-12,
        10,
    );
    assert!(out.converged && out.iterations == 1, "{out:?}");
    assert!(relative_error(&x, &dense_solve(&a, &b)) < 1e-10);
}

#[test]
fn incomplete_cholesky_pivot_breakdown_falls_back() {
    // A signed 4-cycle: SPD (eigenvalues 1 ± 0.6·√2) but IC(0) drops the fill
    // entry (3, 1) and the last pivot comes out negative.
    let c = 0.6;
    let rows: [&[(u32, f64)]; 4] = [
        &[(0, 1.0), (1, c), (3, -c)],
        &[(1, 1.0), (0, c), (2, c)],
        &[(2, 1.0), (1, c), (3, c)],
        &[(3, 1.0), (2, c), (0, -c)],
    ];
    let mut a = CsrMatrix::new();
    for row in rows {
        for &(j, v) in row {
            a.push(j, v);
        }
        a.end_row();
    }
    let b = [1.0, -2.0, 0.5, 3.0];
    let mut pcg = Pcg::new();
    let mut x = [0.0; 4];
    let out = pcg.solve(
        &a,
        &b,
        &mut x,
        Preconditioner::IncompleteCholesky,
        1e-12,
        50,
    );
    assert_eq!(pcg.ic_fallbacks(), 1);
    assert!(out.converged, "{out:?}");
    assert!(relative_error(&x, &dense_solve(&a, &b)) < 1e-10);
}

#[test]
fn workspace_reuse_across_sizes() {
    let mut pcg = Pcg::new();
    for (nx, ny, seed) in [(40, 30, 14), (10, 10, 15), (40, 30, 16)] {
        let a = mps_matrix(nx, ny, seed);
        let b = random_vector(a.rows(), seed);
        let exact = dense_solve(&a, &b);
        for pre in ALL {
            let mut x = vec![0.0; a.rows()];
            let out = pcg.solve(&a, &b, &mut x, pre, 1e-12, 10_000);
            assert!(out.converged);
            let fresh = solve(&a, &b, &vec![0.0; a.rows()], pre, 1e-12, 10_000);
            assert_eq!(out, fresh.1);
            assert_eq!(x, fresh.0);
            assert!(relative_error(&x, &exact) < 1e-8);
        }
    }
}

mod common;
use common::counting;

#[global_allocator]
static ALLOCATOR: counting::Counting = counting::Counting;

#[test]
fn steady_state_solves_do_not_allocate() {
    let a = mps_matrix(100, 60, 17); // 6000 unknowns: two reduction chunks
    let b = random_vector(a.rows(), 18);
    // One thread, the current one, so that all the work is counted.
    let pool = common::current_thread_pool();
    let mut pcg = Pcg::new();
    let mut x = vec![0.0; a.rows()];
    // Warm-up (from zero, so that the IC(0) factor is built too).
    for pre in ALL {
        x.fill(0.0);
        pcg.solve(&a, &b, &mut x, pre, 1e-10, 10_000);
    }
    for pre in ALL {
        let count = counting::allocations(|| {
            x.fill(0.0);
            let out = pcg.solve(&a, &b, &mut x, pre, 1e-10, 10_000);
            assert!(out.converged);
        });
        assert_eq!(count, 0, "{pre:?} allocated {count} times");
    }
    drop(pool);
}

#[test]
fn parallel_incomplete_cholesky_matches_ic0() {
    // 12,000 unknowns: two parts and a separator (scrambled order, so a wide
    // one), each solved to the tolerance in about IC(0)'s iteration count.
    let a = mps_matrix(120, 100, 11);
    let b = random_vector(a.rows(), 12);
    let x0 = vec![0.0; a.rows()];
    let (x_ic, ic) = solve(
        &a,
        &b,
        &x0,
        Preconditioner::IncompleteCholesky,
        1e-10,
        10_000,
    );
    let (x_par, par) = solve(
        &a,
        &b,
        &x0,
        Preconditioner::ParallelIncompleteCholesky,
        1e-10,
        10_000,
    );
    println!("IC(0) {ic:?}, parallel IC(0) {par:?}");
    assert!(ic.converged && par.converged);
    assert!(par.residual <= 1e-10);
    assert!(
        par.iterations <= ic.iterations + ic.iterations / 5,
        "parallel IC(0) {} iterations, IC(0) {}",
        par.iterations,
        ic.iterations
    );
    let diff = x_ic
        .iter()
        .zip(&x_par)
        .map(|(p, q)| (p - q).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm = x_ic.iter().map(|p| p * p).sum::<f64>().sqrt();
    assert!(diff <= 1e-8 * norm, "solutions differ by {:e}", diff / norm);
}

/// IC(0)'s count grows as the resolution (√N: four times for sixteen times
/// the unknowns); a V-cycle's grows with the number of levels, about as
/// log N.
#[test]
fn multigrid_iterations_grow_far_slower_than_incomplete_cholesky() {
    let mut counts = Vec::new();
    for (nx, ny, seed) in [(40, 30, 6), (160, 120, 7)] {
        let a = mps_matrix(nx, ny, seed);
        let b = random_vector(a.rows(), seed);
        let x0 = vec![0.0; a.rows()];
        let (_, ic) = solve(
            &a,
            &b,
            &x0,
            Preconditioner::IncompleteCholesky,
            1e-8,
            10_000,
        );
        let (x, mg) = solve(&a, &b, &x0, Preconditioner::Multigrid, 1e-8, 10_000);
        println!(
            "n = {}: IC(0) {} iterations, multigrid {} iterations",
            a.rows(),
            ic.iterations,
            mg.iterations
        );
        assert!(ic.converged && mg.converged);
        let mut ax = vec![0.0; a.rows()];
        a.mul_vec(&x, &mut ax);
        let r: f64 = ax.iter().zip(&b).map(|(l, r)| (l - r) * (l - r)).sum();
        let bb: f64 = b.iter().map(|v| v * v).sum();
        assert!((r / bb).sqrt() <= 1e-8);
        counts.push((ic.iterations as f64, mg.iterations as f64));
    }
    let (small, large) = (counts[0], counts[1]);
    assert!(large.1 < large.0 / 4.0, "{counts:?}");
    assert!(large.1 / small.1 < 0.5 * large.0 / small.0, "{counts:?}");
}
