//! The seed's claim on `cases/bubble_at_rest.toml`: small bubbles of air in
//! still water (a 2 × 2 block, three in a row, a pair and a single particle,
//! under a band of air).
//!
//! - With the 1999 coupling (no reacting gas) the water ignores the bubbles,
//!   closes in on them and the run diverges: the test measures when, and
//!   how high the gas pressure had climbed.
//! - With the improved coupling the run lasts 2 s with bounded pressure in
//!   both stages and no interpenetration (no liquid particle ever closer than
//!   half a spacing, the collision distance, to a bubble's gas particle).
//!   Bounded means: no step above 50 ρ g H (H the water depth), and the
//!   largest pressure of the second second no more than twice that of the
//!   first (no growth). The bound was set after measuring: spikes of 10–20
//!   ρ g H come when a bubble's particles start reacting, while the 1999
//!   coupling passes 10^11 Pa before it stops.
//! - And the bubbles rise: their mean height gains at least 1 cm over the 2 s
//!   (reacting gas moves with the liquid stage, `reacting_motion =
//!   "liquid_stage"`, the default: liquid inertia, gas weight).

use mps::particles::Kind;
use mps::scene::Scene;
use mps::solver::settings::Coupling;
use mps::solver::{Solver, SolverError};
use std::path::Path;

struct Outcome {
    /// The divergence and the time it happened at, if any.
    diverged: Option<SolverError>,
    time: f64,
    max_liquid_pressure: f64,
    max_gas_pressure: f64,
    /// Largest pressure of either stage in the first and the second half of the run.
    max_by_half: [f64; 2],
    /// Closest approach of a liquid particle to a bubble's gas particle, in l0.
    min_distance_l0: f64,
    /// Mean height of the bubbles' gas particles at the start and the end [m].
    bubble_y: (f64, f64),
    most_reacting: usize,
}

fn run(coupling: Coupling, until: f64) -> Outcome {
    let scene = Scene::load(Path::new("cases/bubble_at_rest.toml")).expect("scene loads");
    let mut solver = Solver::from_scene(&scene).expect("scene builds");
    solver.two_phase.coupling = coupling;
    let p = &solver.particles;
    let level = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Liquid)
        .map(|i| p.position[i].y)
        .fold(f64::NEG_INFINITY, f64::max);
    // The bubbles are the gas below the water level at the start; they are
    // followed by id, since the solver renumbers its particles as it runs.
    let bubbles: Vec<u32> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Gas && p.position[i].y < level)
        .map(|i| p.id[i])
        .collect();
    let liquid: Vec<u32> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Liquid)
        .map(|i| p.id[i])
        .collect();
    let mean_y = |s: &Solver| {
        let at = s.particles.index_by_id();
        bubbles
            .iter()
            .map(|&id| s.particles.position[at[id as usize]].y)
            .sum::<f64>()
            / bubbles.len() as f64
    };
    let start_y = mean_y(&solver);
    let mut out = Outcome {
        diverged: None,
        time: 0.0,
        max_liquid_pressure: 0.0,
        max_gas_pressure: 0.0,
        max_by_half: [0.0; 2],
        min_distance_l0: f64::INFINITY,
        bubble_y: (start_y, start_y),
        most_reacting: 0,
    };
    while solver.time < until {
        if let Err(e) = solver.step() {
            out.diverged = Some(e);
            break;
        }
        out.max_liquid_pressure = out.max_liquid_pressure.max(solver.max_pressure());
        out.max_gas_pressure = out.max_gas_pressure.max(solver.max_gas_pressure());
        let half = usize::from(solver.time > 0.5 * until);
        out.max_by_half[half] = out.max_by_half[half]
            .max(solver.max_pressure())
            .max(solver.max_gas_pressure());
        out.most_reacting = out.most_reacting.max(solver.reacting_count());
        let pos = &solver.particles.position;
        let at = solver.particles.index_by_id();
        for &g in &bubbles {
            for &l in &liquid {
                let d = (pos[at[g as usize]] - pos[at[l as usize]]).norm() / scene.spacing;
                out.min_distance_l0 = out.min_distance_l0.min(d);
            }
        }
    }
    out.time = solver.time;
    out.bubble_y.1 = mean_y(&solver);
    println!(
        "{}: t = {:.4} s{}; max pressure liquid stage {:.1} Pa, gas stage {:.1} Pa (by half: {:.1?}); closest liquid to bubble gas {:.2} l0; most reacting {}; bubble mean y {:.4} -> {:.4} m",
        coupling.name(),
        out.time,
        out.diverged
            .as_ref()
            .map_or(String::new(), |e| format!(" (diverged: {e})")),
        out.max_liquid_pressure,
        out.max_gas_pressure,
        out.max_by_half,
        out.min_distance_l0,
        out.most_reacting,
        out.bubble_y.0,
        out.bubble_y.1,
    );
    out
}

/// 50 ρ g H for the scene's water depth H = 0.15 m.
const PRESSURE_BOUND: f64 = 50.0 * 1000.0 * 9.81 * 0.15;

#[test]
fn the_1999_coupling_diverges_with_entrained_gas() {
    let out = run(Coupling::Koshizuka1999, 2.0);
    assert!(
        out.diverged.is_some() || out.max_gas_pressure > PRESSURE_BOUND,
        "the 1999 coupling neither diverged nor let the gas pressure run away"
    );
    assert!(
        out.most_reacting == 0,
        "the 1999 coupling made reacting gas"
    );
}

#[test]
fn the_improved_coupling_keeps_entrained_gas_bounded_and_the_bubbles_rise() {
    let out = run(Coupling::Improved, 2.0);
    assert!(out.diverged.is_none(), "diverged at t = {}", out.time);
    assert!(out.most_reacting > 0, "no gas particle ever reacted");
    assert!(
        out.max_liquid_pressure < PRESSURE_BOUND && out.max_gas_pressure < PRESSURE_BOUND,
        "pressure {} / {} Pa exceeds {PRESSURE_BOUND} Pa",
        out.max_liquid_pressure,
        out.max_gas_pressure
    );
    let [first, second] = out.max_by_half;
    assert!(
        second <= 2.0 * first,
        "pressure grows: largest {first:.1} Pa in the first second, {second:.1} Pa in the second"
    );
    assert!(
        out.min_distance_l0 >= 0.5,
        "a liquid particle came within {:.2} l0 of a bubble",
        out.min_distance_l0
    );
    assert!(
        out.bubble_y.1 > out.bubble_y.0 + 0.01,
        "the bubbles did not rise: mean height {:.4} -> {:.4} m",
        out.bubble_y.0,
        out.bubble_y.1
    );
}
