//! Speed of the pressure solve: PCG with Jacobi, IC(0) (plain and
//! reordered for two threads) and smoothed-aggregation multigrid on a 20,000-unknown
//! MPS-like pressure matrix (jittered 200 × 100 lattice in lattice order,
//! `re = 4 l0`, about 50 nonzeros per row), with 1 and 2 rayon threads; also
//! the neighbour search that builds the pattern.
//!
//! Run: `cargo bench --bench linear_solver`.

use criterion::{Criterion, criterion_group, criterion_main};
use mps::neighbours::NeighbourList;
use mps::particles::Vec2;
use mps::pressure::pcg::Pcg;
use mps::pressure::sparse::CsrMatrix;
use mps::solver::settings::Preconditioner;

/// Deterministic uniform numbers in [0, 1) (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn lattice(nx: usize, ny: usize) -> Vec<Vec2> {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    (0..nx * ny)
        .map(|k| {
            Vec2::new(
                (k % nx) as f64 + 0.4 * (rng.next() - 0.5),
                (k / nx) as f64 + 0.4 * (rng.next() - 0.5),
            )
        })
        .collect()
}

/// `A_ij = -(re/r - 1)`, `A_ii = Σ w + extra` with `extra > 0` on the top two
/// rows (Dirichlet free surface); diagonal pushed first.
fn mps_matrix(positions: &[Vec2], ny: usize) -> CsrMatrix {
    let re = 4.0;
    let mut list = NeighbourList::new();
    list.build(positions, re);
    let mut a = CsrMatrix::new();
    for (i, p) in positions.iter().enumerate() {
        let start = a.col.len();
        a.push(i as u32, 0.0);
        let mut sum = if p.y > ny as f64 - 2.5 { 3.0 } else { 0.0 };
        for &j in list.of(i) {
            let w = re / (positions[j as usize] - p).norm() - 1.0;
            a.push(j, -w);
            sum += w;
        }
        a.val[start] = sum;
        a.end_row();
    }
    a
}

fn linear_solver(c: &mut Criterion) {
    let (nx, ny) = (200, 100);
    let positions = lattice(nx, ny);
    let a = mps_matrix(&positions, ny);
    let n = a.rows();
    let mut rng = Rng(42);
    let b: Vec<f64> = (0..n).map(|_| 2.0 * rng.next() - 1.0).collect();
    println!(
        "{n} unknowns, {:.1} nonzeros per row",
        a.nnz() as f64 / n as f64
    );

    let mut group = c.benchmark_group("pcg_20k");
    group.sample_size(10);
    group.measurement_time(std::time::Duration::from_secs(6));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for (name, pre) in [
            ("jacobi", Preconditioner::Jacobi),
            ("ic0", Preconditioner::IncompleteCholesky),
            ("parallel_ic0", Preconditioner::ParallelIncompleteCholesky),
            ("multigrid", Preconditioner::Multigrid),
        ] {
            let mut pcg = Pcg::new();
            let mut x = vec![0.0; n];
            let out = pool.install(|| pcg.solve(&a, &b, &mut x, pre, 1e-8, 5000));
            println!("{name}, {threads} thread(s): {out:?}");
            group.bench_function(format!("{name}_{threads}t"), |bench| {
                bench.iter(|| {
                    x.fill(0.0);
                    pool.install(|| pcg.solve(&a, &b, &mut x, pre, 1e-8, 5000))
                })
            });
        }
        let mut list = NeighbourList::new();
        group.bench_function(format!("neighbours_re4_{threads}t"), |bench| {
            bench.iter(|| pool.install(|| list.build(&positions, 4.0)))
        });
        let mut y = vec![0.0; n];
        group.bench_function(format!("mul_vec_{threads}t"), |bench| {
            bench.iter(|| pool.install(|| a.mul_vec(&b, &mut y)))
        });
    }
    group.finish();
}

criterion_group!(benches, linear_solver);
criterion_main!(benches);
