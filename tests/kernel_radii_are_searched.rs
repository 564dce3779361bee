//! The neighbour search reaches every kernel radius the passes use, and the
//! near sub-list the passes at the number-density radius walk holds every
//! neighbour within that radius.

use mps::particles::Kind;
use mps::scene::Scene;
use mps::solver::Solver;
use std::path::Path;

/// `cases/still_water.toml` (a tank 0.3 m long, 0.15 m of water at 5 mm)
/// with `[solver]` lines added.
fn still_water(solver: &str) -> Solver {
    let text = format!(
        "{}\n[solver]\n{solver}\n",
        include_str!("../cases/still_water.toml")
    );
    let scene = Scene::parse(&text, Path::new("cases/still_water.toml")).expect("scene");
    Solver::from_scene(&scene).expect("solver")
}

/// The liquid particle nearest to the middle of the water.
fn middle(solver: &Solver) -> usize {
    let p = &solver.particles;
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Liquid)
        .min_by(|&a, &b| {
            let d = |i: usize| (p.position[i] - mps::particles::Vec2::new(0.15, 0.075)).norm();
            d(a).total_cmp(&d(b))
        })
        .expect("liquid")
}

#[test]
fn a_density_radius_beyond_the_laplacian_radius_is_searched_in_full() {
    // re_density = 5 l0 exceeds the Laplacian's 4 l0 (and its 0.6 l0 skin):
    // the search must still reach it, or a particle in the middle of the
    // water would miss its outer ring and count as free surface.
    let mut solver = still_water("re_density = 5.0\nre_laplacian = 4.0");
    solver.step().expect("step");
    let i = middle(&solver);
    let n0 = solver.kernels.density.n0;
    let n = solver.number_density[i];
    assert!(
        (n / n0 - 1.0).abs() < 0.01,
        "number density {n} against n0 = {n0} in the middle of the water"
    );
    let radius = solver.neighbours.near_radius().expect("a near list");
    assert!((radius - 5.6 * solver.spacing).abs() < 1e-12, "{radius}");
}

#[test]
fn the_near_list_holds_every_neighbour_within_the_density_radius() {
    let mut solver = still_water("");
    for _ in 0..5 {
        solver.step().expect("step");
    }
    let (p, list) = (&solver.particles, &solver.neighbours);
    let re = solver.kernels.density.re;
    let mut total_near = 0;
    for i in 0..p.len() {
        let near = list.near(i);
        total_near += near.len();
        // A sub-list of the full list, in its order.
        let mut rest = list.of(i).iter();
        assert!(near.iter().all(|j| rest.any(|k| k == j)), "particle {i}");
        // Every neighbour within re at the end of the step is in it.
        for &j in list.of(i) {
            if (p.position[j as usize] - p.position[i]).norm() < re {
                assert!(near.contains(&j), "particle {i} misses {j}");
            }
        }
    }
    // And it is much shorter than the full list (why it exists).
    assert!(
        3 * total_near < list.total(),
        "{total_near} of {}",
        list.total()
    );
}
