//! Renumbering the particles in cell order (`[solver] reorder_interval`)
//! moves every particle together with its state:
//! - a run that renumbers every few steps follows, particle by particle (by
//!   `id`), the same flow as a run that never does: with a moving paddle and
//!   a band of air, and with a sealed bubble of reacting gas;
//! - right after a renumbering the particles are in the neighbour grid's
//!   cell order;
//! - a renumbered run with a paddle resumes from a checkpoint bit for bit.

mod common;

use common::with_threads;
use mps::checkpoint;
use mps::particles::Kind;
use mps::scene::Scene;
use mps::solver::Solver;
use std::path::Path;

/// `cases/breaking_wave.toml` (paddle, slope, air band) at a coarse
/// spacing, with the domain deepened for its thicker wall layers.
fn coarse_breaking_wave() -> Scene {
    let path = Path::new("cases/breaking_wave.toml");
    let text: String = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|line| match line.trim_start() {
            l if l.starts_with("spacing =") => "spacing = 0.008\n".to_string(),
            "min = [-0.08, -0.02]" => "min = [-0.08, -0.06]\n".to_string(),
            "max = [1.52, 0.25]" => "max = [1.56, 0.25]\n".to_string(),
            _ => format!("{line}\n"),
        })
        .collect();
    Scene::parse(&text, path).unwrap()
}

/// A solver for `scene` whose pressure solves converge far below the
/// differences a renumbering makes in rounding, so that two runs differing
/// only in particle order agree to a few ulps of the pressure.
fn tight_solver(scene: &Scene, reorder_interval: u64) -> Solver {
    let mut solver = Solver::from_scene(scene).unwrap();
    solver.settings.cg_tolerance = 1e-11;
    solver.settings.reorder_interval = reorder_interval;
    solver
}

/// Runs `scene` `steps` steps without renumbering and renumbering every
/// `every` steps, and compares the two particle by particle.
fn compare_orders(scene: &Scene, steps: usize, every: u64) -> (Solver, Solver) {
    with_threads(2, || {
        let mut plain = tight_solver(scene, 0);
        let mut renumbered = tight_solver(scene, every);
        for _ in 0..steps {
            let (a, b) = (plain.step().unwrap(), renumbered.step().unwrap());
            assert_eq!(a.unknowns, b.unknowns, "step {}", plain.step);
        }
        let moved = renumbered
            .particles
            .id
            .iter()
            .enumerate()
            .filter(|&(i, &id)| i != id as usize)
            .count();
        assert!(moved > 0, "the renumbered run renumbered nothing");
        let (a, b) = (&plain.particles, &renumbered.particles);
        let (ia, ib) = (a.index_by_id(), b.index_by_id());
        let max_pressure = a.pressure.iter().fold(0.0f64, |m, p| m.max(p.abs()));
        for id in 0..a.len() {
            let (i, j) = (ia[id], ib[id]);
            assert_eq!(a.kind[i], b.kind[j], "particle {id}");
            assert!(
                (a.position[i] - b.position[j]).norm() < 1e-9,
                "particle {id} ({:?}): {:?} against {:?}",
                a.kind[i],
                a.position[i],
                b.position[j]
            );
            assert!(
                (a.velocity[i] - b.velocity[j]).norm() < 1e-6,
                "particle {id}"
            );
            assert!(
                (a.pressure[i] - b.pressure[j]).abs() <= 1e-6 * max_pressure,
                "particle {id}: {} Pa against {} Pa",
                a.pressure[i],
                b.pressure[j]
            );
            assert_eq!(
                plain.is_reacting(i),
                renumbered.is_reacting(j),
                "particle {id}"
            );
        }
        (plain, renumbered)
    })
}

#[test]
fn a_renumbered_run_with_a_paddle_and_air_follows_the_same_flow() {
    let scene = coarse_breaking_wave();
    let (plain, _) = compare_orders(&scene, 40, 7);
    // The paddle moved: its particles were placed by index, so a stale
    // member list would have moved the wrong particles.
    let (offset, _) = plain.moving_walls.states(plain.time).next().unwrap();
    assert!(offset.norm() > 1e-6, "the paddle has moved {offset:?}");
    assert!(plain.particles.count(Kind::Gas) > 0);
}

#[test]
fn a_renumbered_run_with_a_reacting_bubble_follows_the_same_flow() {
    let scene = Scene::load(Path::new("cases/bubble_at_rest.toml")).unwrap();
    let (plain, _) = compare_orders(&scene, 30, 4);
    assert!(plain.reacting_count() > 0, "the bubble has reacting gas");
}

#[test]
fn after_a_renumbering_the_particles_are_in_cell_order() {
    let scene = coarse_breaking_wave();
    with_threads(2, || {
        let mut solver = tight_solver(&scene, 5);
        for _ in 0..11 {
            solver.step().unwrap();
        }
        // Step 10 renumbered first and then built its neighbour list on the
        // renumbered positions: the cell order of that list is the identity.
        let order = solver.neighbours.cell_order();
        assert!(order.iter().enumerate().all(|(k, &i)| i as usize == k));
        // A step that does not renumber leaves the order alone.
        let ids = solver.particles.id.clone();
        solver.step().unwrap();
        assert_eq!(solver.particles.id, ids);
    });
}

#[test]
fn a_renumbered_run_with_a_paddle_resumes_bit_for_bit() {
    let scene = coarse_breaking_wave();
    let dir = tempfile::tempdir().unwrap();
    with_threads(2, || {
        let mut original = Solver::from_scene(&scene).unwrap();
        original.settings.reorder_interval = 6;
        for _ in 0..9 {
            original.step().unwrap();
        }
        let path = dir.path().join("renumbered.checkpoint");
        checkpoint::save(&path, &original, &scene, None).unwrap();
        let mut copy = checkpoint::load(&path).unwrap().solver;
        assert_eq!(copy.particles, original.particles);
        for _ in 0..15 {
            assert_eq!(original.step().unwrap(), copy.step().unwrap());
        }
        assert_eq!(copy.particles, original.particles);
        assert_eq!(copy.moving_walls, original.moving_walls);
    });
}
