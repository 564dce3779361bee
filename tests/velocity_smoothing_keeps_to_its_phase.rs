//! The velocity smoothing (XSPH) has its own ε for each phase
//! (`velocity_smoothing` for the liquid, `gas_velocity_smoothing` for the
//! gas) and pairs only particles of the same phase, so one phase's ε leaves
//! the other phase's step untouched, bit for bit. The breaking wave relies
//! on it: its water runs unsmoothed while its air is smoothed.
//!
//! Each check steps the same state once with two settings that differ in
//! one ε. The smoothing is the last pass of a step, so before it the two
//! steps are the same; after it, only the phase whose ε differs may move
//! differently.

use mps::particles::{Kind, Vec2};
use mps::scene::Scene;
use mps::solver::Solver;
use std::path::Path;

/// The two-layer case (water under a band of air) with a swirl in every
/// fluid particle's velocity, so that there is something to smooth.
fn stirred(liquid_epsilon: f64, gas_epsilon: f64) -> Solver {
    let scene = Scene::load(Path::new("cases/two_layer_at_rest.toml")).expect("the case loads");
    let mut solver = Solver::from_scene(&scene).expect("the case builds");
    solver.settings.velocity_smoothing = liquid_epsilon;
    solver.settings.gas_velocity_smoothing = gas_epsilon;
    let p = &mut solver.particles;
    for i in 0..p.len() {
        if p.kind[i].is_fluid() {
            let r = p.position[i];
            p.velocity[i] = 0.01 * Vec2::new((157.0 * r.y).sin(), (211.0 * r.x).cos());
        }
    }
    solver
}

/// Velocities after one step, by kind.
fn one_step(liquid_epsilon: f64, gas_epsilon: f64) -> Vec<(Kind, Vec2)> {
    let mut solver = stirred(liquid_epsilon, gas_epsilon);
    solver.step().expect("one step");
    let p = &solver.particles;
    (0..p.len()).map(|i| (p.kind[i], p.velocity[i])).collect()
}

/// How many particles of `kind` end the step with other velocities.
fn moved_apart(a: &[(Kind, Vec2)], b: &[(Kind, Vec2)], kind: Kind) -> usize {
    a.iter()
        .zip(b)
        .filter(|((k, u), (_, v))| *k == kind && u != v)
        .count()
}

/// Steps with both ε at 0.3 and with `unsmoothed` taking its ε to 0:
/// most of its particles must move otherwise, and none of `other`'s.
fn only_one_phase_changes(unsmoothed: Kind, other: Kind) {
    let (liquid, gas) = if unsmoothed == Kind::Liquid {
        (0.0, 0.3)
    } else {
        (0.3, 0.0)
    };
    let (smoothed, changed) = (one_step(0.3, 0.3), one_step(liquid, gas));
    let count = smoothed.iter().filter(|(k, _)| *k == unsmoothed).count();
    assert!(
        moved_apart(&smoothed, &changed, unsmoothed) > count / 2,
        "the smoothing of {unsmoothed:?} did nothing"
    );
    assert_eq!(moved_apart(&smoothed, &changed, other), 0);
}

#[test]
fn the_liquids_epsilon_changes_only_the_liquid() {
    only_one_phase_changes(Kind::Liquid, Kind::Gas);
}

#[test]
fn the_gass_epsilon_changes_only_the_gas() {
    only_one_phase_changes(Kind::Gas, Kind::Liquid);
}

#[test]
fn an_epsilon_out_of_range_is_refused_by_name() {
    let text = std::fs::read_to_string("cases/two_layer_at_rest.toml").unwrap();
    let text = text.replace(
        "[particles]",
        "[solver]\ngas_velocity_smoothing = 1.5\n\n[particles]",
    );
    let error = Scene::parse(&text, Path::new("bad.toml"))
        .expect_err("ε = 1.5 is refused")
        .to_string();
    assert!(error.contains("gas_velocity_smoothing"), "{error}");
    assert!(error.contains("bad.toml"), "{error}");
}
