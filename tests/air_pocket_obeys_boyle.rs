//! A trapped air pocket, compressed by a water column, obeys Boyle's law.
//!
//! `cases/air_pocket.toml`: a U-tube whose left arm is sealed over 0.15 m of
//! air and whose open arm starts with its water 0.2 m higher; a second level
//! starts the column 0.1 m higher. The pocket has no free surface (the gas
//! stage needs eq. 12's diagonal to be solvable), and the water feels it
//! through the sealed-gas rule. Once the (viscous) liquid has settled,
//! averaged over 1.0 s ≤ t ≤ 1.5 s, the pocket's mean gas-stage pressure
//! must be within 5 % of the analytic rest state: Boyle's law
//! `p0 + p = p0 L0/(L0 − d)` with the hydrostatic balance
//! `p = ρ g (H − 2 d)` (the left level rises by d, the right falls by d, H
//! the initial difference). The test also prints Boyle's `p0 (V0/V − 1)` with
//! V measured from the water level in each particle column of the arm: that
//! reading is only as good as the interface position (±l0/2), which at the
//! smaller compression moves the prediction by several per cent.

use mps::particles::Kind;
use mps::scene::Scene;
use mps::solver::Solver;
use mps::validate::measure::{PocketState, air_pocket};
use std::path::Path;

fn run(column_top: f64) -> PocketState {
    let path = Path::new("cases/air_pocket.toml");
    let text = std::fs::read_to_string(path).expect("case readable");
    let text = text.replace(
        "max = [0.15, 0.35]",
        &format!("max = [0.15, {column_top:?}]"),
    );
    let scene = Scene::parse(&text, path).expect("scene loads");
    let mut solver = Solver::from_scene(&scene).expect("scene builds");
    // Initially both levels are at 0.15 m except the column in the open arm.
    air_pocket(&scene, &mut solver, column_top - 0.15, (1.0, 1.5), |s| {
        if s.time < 1.0 {
            return;
        }
        let gas = s.gas.as_ref().expect("gas");
        assert!(
            gas.system
                .role
                .iter()
                .zip(&s.particles.kind)
                .all(|(r, k)| { *k != Kind::Gas || *r == mps::pressure::PressureRole::Unknown }),
            "a pocket particle was put on the gas free surface at t = {}",
            s.time
        );
    })
    .expect("the air pocket must not diverge")
}

#[test]
fn a_trapped_air_pocket_follows_boyles_law_at_two_compressions() {
    let levels = std::thread::scope(|s| {
        let a = s.spawn(|| run(0.35));
        let b = s.spawn(|| run(0.25));
        [a.join().expect("level 1"), b.join().expect("level 2")]
    });
    for (column, level) in ["0.2 m", "0.1 m"].iter().zip(&levels) {
        let error = level.relative_error();
        println!(
            "column {column}: pocket {:.1} Pa vs rest state {:.1} Pa ({:+.2} %); \
             V/V0 {:.3} vs {:.3}; Boyle on the measured V {:.1} Pa ({:+.1} %)",
            level.measured,
            level.rest_pressure,
            100.0 * error,
            level.volume_ratio,
            level.rest_volume_ratio,
            level.boyle,
            100.0 * (level.measured - level.boyle) / level.boyle,
        );
        assert!(
            level.rest_volume_ratio < 0.9,
            "the level hardly compresses the pocket"
        );
        assert!(
            error.abs() <= 0.05,
            "column {column}: error {:+.2} % exceeds 5 %",
            100.0 * error
        );
        assert!(
            (level.volume_ratio - level.rest_volume_ratio).abs() < 0.05,
            "column {column}: the pocket settled at V/V0 = {:.3}, not {:.3}",
            level.volume_ratio,
            level.rest_volume_ratio
        );
    }
}
