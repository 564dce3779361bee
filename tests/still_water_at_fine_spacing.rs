//! Still water at the breaking wave's spacing and depth stays still for the
//! breaking wave's duration: `cases/still_water_fine.toml`, a closed tank
//! 0.4 m long with 0.08 m of water at l0 = 2 mm, the default settings, run
//! from rest to t = 2.3 s; over 0.5 s ≤ t ≤ 2.3 s no particle may be faster
//! than 2 % of √(g H), the bound of `tests/still_water.rs`.
//!
//! It fails today, which is why it is `#[ignore]`d (about 3 minutes on two
//! cores): the particle lattice is unstable at this spacing with the default
//! smoothing (XSPH ε = 0.3 per step at Δt = 5e-4 s, a damping rate ε/Δt of
//! 600 per second against a lattice growth rate of order √(g/l0) = 70 per
//! second). Measured on 2026-12-18 (this test, 249 s): the kinetic energy's
//! RMS speed 0.8 mm/s at t = 0.5 s, 8 mm/s at 1.0 s and 98 mm/s at 1.5 s,
//! the fastest particle 0.46 m/s at 1.51 s against the 17.7 mm/s bound.
//! The other settings tried, none of which passes, are in the README ("Why
//! velocity smoothing").
//! Run it with `cargo test --release --test still_water_at_fine_spacing --
//! --ignored --nocapture`.

use mps::particles::Kind;
use mps::scene::Scene;
use mps::solver::Solver;
use mps::validate::measure::{bottom_of, top_of};
use std::path::Path;

#[test]
#[ignore = "fails today: the lattice instability at l0 = 2 mm (about 3 minutes)"]
fn still_water_at_two_millimetres_stays_at_rest_for_the_breaking_waves_duration() {
    let scene = Scene::load(Path::new("cases/still_water_fine.toml")).expect("scene loads");
    let mut solver = Solver::from_scene(&scene).expect("scene builds");
    let depth = top_of(&solver, Kind::Liquid) - bottom_of(&solver, Kind::Liquid);
    let end = scene.output.end_time;
    let speed_limit = 0.02 * (scene.gravity.norm() * depth).sqrt();
    let liquid_mass = scene.liquid.density
        * solver.particles.count(Kind::Liquid) as f64
        * scene.spacing
        * scene.spacing;
    let mut fastest: (f64, f64) = (0.0, 0.0);
    let mut next_report = 0.1;
    while solver.time < end - 1e-9 {
        solver
            .step_at_most(end - solver.time)
            .expect("still water must not diverge");
        let speed = solver.max_speed();
        if solver.time >= 0.5 && speed > fastest.0 {
            fastest = (speed, solver.time);
        }
        if solver.time >= next_report {
            let rms = (2.0 * solver.kinetic_energy() / liquid_mass).sqrt();
            println!(
                "t = {:.2} s: RMS speed {:.2} mm/s, fastest {:.1} mm/s",
                solver.time,
                rms * 1e3,
                speed * 1e3
            );
            next_report += 0.1;
        }
    }
    assert!(
        fastest.0 < speed_limit,
        "fastest particle {:.1} mm/s at t = {:.2} s, bound {:.1} mm/s",
        fastest.0 * 1e3,
        fastest.1,
        speed_limit * 1e3
    );
}
