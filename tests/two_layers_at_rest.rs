//! Water under a band of air stays at rest: the liquid stage sees the air as
//! a free surface, the gas stage sees the water as a wall, and neither phase
//! picks up speed.
//!
//! `cases/two_layer_at_rest.toml`: water 0.15 m deep under 0.05 m of air.
//! Averaged over 0.5 s ≤ t ≤ 1 s, the water pressure at the bottom and
//! mid-depth probes is within 3 % of ρ g h. Over that window no particle of
//! either phase is faster than 2 % of √(g H) (H the water depth): the same
//! bound as still water, since any spurious motion of the interface is a
//! long wave on it and would travel at that speed. A flat interface holds no
//! entrained air, so no gas particle may become reacting gas, and the air's
//! own pressure stays near its hydrostatic ρ_g g × 0.05 m ≈ 0.6 Pa.

use mps::particles::Kind;
use mps::scene::Scene;
use mps::solver::Solver;
use mps::validate::measure::{hydrostatic_pressure, top_of};
use std::path::Path;

#[test]
fn water_under_air_keeps_hydrostatic_pressure_and_both_phases_rest() {
    let scene = Scene::load(Path::new("cases/two_layer_at_rest.toml")).expect("scene loads");
    let mut solver = Solver::from_scene(&scene).expect("scene builds");
    assert!(solver.gas.is_some(), "the scene has gas particles");
    let g = scene.gravity.norm();
    let level = top_of(&solver, Kind::Liquid);
    let air_top = top_of(&solver, Kind::Gas);
    let depth = level;
    let speed_limit = 0.02 * (g * depth).sqrt();
    let (mut fastest_liquid, mut fastest_gas): (f64, f64) = (0.0, 0.0);
    let (mut most_reacting, mut max_gas_pressure) = (0usize, 0.0f64);
    let probes = hydrostatic_pressure(&scene, &mut solver, (0.5, 1.0), |s| {
        most_reacting = most_reacting.max(s.reacting_count());
        if s.time < 0.5 {
            return;
        }
        let p = &s.particles;
        for i in 0..p.len() {
            let speed = p.velocity[i].norm();
            match p.kind[i] {
                Kind::Liquid => fastest_liquid = fastest_liquid.max(speed),
                Kind::Gas => fastest_gas = fastest_gas.max(speed),
                _ => {}
            }
        }
        max_gas_pressure = max_gas_pressure.max(s.max_gas_pressure());
    })
    .expect("two layers at rest must not diverge");
    assert!(probes.len() >= 2, "the case needs two pressure probes");
    let gas = &solver.gas.as_ref().unwrap().settings;
    let air_hydrostatic = gas.density * g * (air_top - level);
    println!("two layers at rest: {} steps", solver.step);
    let mut worst: f64 = 0.0;
    for probe in &probes {
        let error = probe.relative_error();
        worst = worst.max(error);
        println!(
            "  {} at y = {:.4} m: mean p = {:.2} Pa, hydrostatic {:.2} Pa, error {:.2} %",
            probe.name,
            probe.y,
            probe.mean,
            probe.expected,
            100.0 * error
        );
    }
    println!(
        "  fastest over 0.5-1 s: water {fastest_liquid:.3e} m/s, air {fastest_gas:.3e} m/s (bound {speed_limit:.3e} m/s)"
    );
    println!(
        "  air pressure: max {max_gas_pressure:.3} Pa (hydrostatic at the interface {air_hydrostatic:.3} Pa); most reacting gas {most_reacting}"
    );
    assert!(
        worst <= 0.03,
        "water pressure off hydrostatic by {:.2} % (bound 3 %)",
        100.0 * worst
    );
    assert!(
        fastest_liquid <= speed_limit,
        "water moved at {fastest_liquid} m/s"
    );
    assert!(fastest_gas <= speed_limit, "air moved at {fastest_gas} m/s");
    assert_eq!(most_reacting, 0, "a flat interface made reacting gas");
    assert!(
        max_gas_pressure < 3.0 * air_hydrostatic,
        "air pressure {max_gas_pressure} Pa far above hydrostatic {air_hydrostatic} Pa"
    );
}
