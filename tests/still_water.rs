//! Still water stays still: a tank of water at rest keeps a hydrostatic
//! pressure and no particle picks up speed.
//!
//! `cases/still_water.toml`: water 0.15 m deep. After 1 s of simulated time
//! the pressure at the bottom and mid-depth probes, averaged over
//! 0.5 s ≤ t ≤ 1 s, is within 3 % of ρ g h (h: depth of the probe below the
//! still-water level), and over that window no particle is faster than
//! 2 % of √(g H). Both with the default preconditioner (multigrid) and with
//! the parallel IC(0).

use mps::particles::Kind;
use mps::scene::Scene;
use mps::solver::Solver;
use mps::solver::settings::Preconditioner;
use mps::validate::measure::{bottom_of, hydrostatic_pressure, top_of};
use std::path::Path;

#[test]
fn still_water_keeps_hydrostatic_pressure_and_rest() {
    check(None);
}

#[test]
fn still_water_keeps_hydrostatic_pressure_and_rest_with_incomplete_cholesky() {
    check(Some(Preconditioner::ParallelIncompleteCholesky));
}

/// The test, with the scene's preconditioner or the one given.
fn check(preconditioner: Option<Preconditioner>) {
    let scene = Scene::load(Path::new("cases/still_water.toml")).expect("scene loads");
    let mut solver = Solver::from_scene(&scene).expect("scene builds");
    if let Some(p) = preconditioner {
        solver.settings.preconditioner = p;
    }
    let g = scene.gravity.norm();
    // Still-water level: top edge of the highest liquid particle at t = 0.
    let level = top_of(&solver, Kind::Liquid);
    let depth = level - bottom_of(&solver, Kind::Liquid);
    let speed_limit = 0.02 * (g * depth).sqrt();
    let mut fastest: f64 = 0.0;
    let probes = hydrostatic_pressure(&scene, &mut solver, (0.5, 1.0), |s| {
        if s.time >= 0.5 {
            fastest = fastest.max(s.max_speed());
        }
    })
    .expect("still water must not diverge");
    assert!(
        probes.len() >= 2,
        "the case needs a bottom and a mid-depth probe"
    );
    println!(
        "still water ({:?}): {} steps, depth {depth:.4} m",
        solver.settings.preconditioner, solver.step
    );
    let mut worst: f64 = 0.0;
    for probe in &probes {
        let error = probe.relative_error();
        worst = worst.max(error);
        println!(
            "  {} at y = {:.4} m: mean p = {:.2} Pa, rho g h = {:.2} Pa, error {:.2} %",
            probe.name,
            probe.y,
            probe.mean,
            probe.expected,
            100.0 * error
        );
    }
    println!(
        "  fastest particle over 0.5-1 s: {fastest:.4e} m/s (limit {speed_limit:.4e} m/s = {:.2} % of sqrt(gH))",
        100.0 * fastest / (g * depth).sqrt()
    );
    assert!(
        worst <= 0.03,
        "hydrostatic pressure off by {:.2} % (bound 3 %)",
        100.0 * worst
    );
    assert!(
        fastest <= speed_limit,
        "a particle moved at {fastest} m/s (bound {speed_limit} m/s)"
    );
}
