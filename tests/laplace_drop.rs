//! A 2D drop in gas with surface tension and no gravity holds the Laplace
//! pressure jump `Δp = σ/R`, at two radii.
//!
//! A circular drop of water (R = 8 l0 and 16 l0, l0 = 1 mm) sits in a band
//! of air 4 l0 wide whose outer edge is a free surface at atmospheric
//! pressure; no gravity, σ = 0.5 N/m (large enough for σ/R to stand well
//! above the pressure noise), Δt ≤ 2e-4 s, below the capillary limit
//! `sqrt(ρ l0³ / (2π σ)) = 5.6e-4 s`. The mean liquid-stage pressure of the
//! liquid within R/2 of the drop's centroid, averaged over every step of
//! 0.1 s ≤ t ≤ 0.3 s, must be within 10 % of `σ/R`, with R the radius of
//! the disk the particles fill (`N l0² = π R²`). Throughout, the drop must
//! keep its shape: the distances of its surface particles from the centroid
//! spread by less than 0.5 l0 (0.33 l0 on the initial lattice).

use mps::scene::Scene;
use mps::solver::Solver;
use mps::validate::measure::{DropState, laplace_drop, laplace_drop_scene};

const L0: f64 = 0.001;
const SIGMA: f64 = 0.5;
const GAS_BAND_L0: f64 = 4.0;
const AVERAGE_FROM: f64 = 0.1;
const END: f64 = 0.3;
/// Largest standard deviation of the surface particles' distance from the
/// centroid, in l0.
const SHAPE_SPREAD_L0: f64 = 0.5;

fn scene(radius: f64) -> Scene {
    laplace_drop_scene(radius, L0, SIGMA, GAS_BAND_L0, 2e-4)
}

fn run(radius_l0: f64) -> DropState {
    let scene = scene(radius_l0 * L0);
    let mut solver = Solver::from_scene(&scene).expect("the drop scene builds");
    assert!(solver.gas.is_some(), "the drop sits in gas");
    laplace_drop(&mut solver, (AVERAGE_FROM, END), |s, spread| {
        assert!(
            spread.is_finite(),
            "R = {radius_l0} l0: no surface at t = {}",
            s.time
        );
        assert!(
            spread < SHAPE_SPREAD_L0,
            "R = {radius_l0} l0: the drop lost its shape at t = {:.4} s: surface radius \
             spread {spread:.2} l0",
            s.time
        );
    })
    .expect("the drop must not diverge")
}

#[test]
fn a_drop_s_inner_pressure_follows_laplace_at_two_radii() {
    for radius_l0 in [8.0, 16.0] {
        let drop = run(radius_l0);
        let laplace = SIGMA / drop.radius;
        let error = drop.relative_error(SIGMA);
        println!(
            "R = {radius_l0} l0 (filled {:.2} l0): inner pressure {:.2} Pa, σ/R = {:.2} Pa, \
             error {:+.1} %; surface radius spread at most {:.2} l0",
            drop.radius / L0,
            drop.pressure,
            laplace,
            100.0 * error,
            drop.spread
        );
        assert!(
            error.abs() < 0.1,
            "R = {radius_l0} l0: inner pressure {:.2} Pa against σ/R = {laplace:.2} Pa",
            drop.pressure
        );
    }
}

#[test]
fn surface_tension_caps_the_time_step_at_the_capillary_limit() {
    // A time step bound far above the capillary limit.
    let loose = laplace_drop_scene(8.0 * L0, L0, SIGMA, GAS_BAND_L0, 1.0);
    let solver = Solver::from_scene(&loose).expect("scene builds");
    // At rest only the capillary limit (and viscosity's, far larger) apply.
    let rho = 0.5 * (loose.liquid.density + loose.gas.density);
    let limit = (rho * L0.powi(3) / (2.0 * std::f64::consts::PI * SIGMA)).sqrt();
    let dt = solver.next_time_step();
    assert!(
        (dt - limit).abs() < 1e-12 * limit,
        "dt {dt} vs capillary limit {limit}"
    );
    let plain = laplace_drop_scene(8.0 * L0, L0, 0.0, GAS_BAND_L0, 1.0);
    let solver = Solver::from_scene(&plain).expect("scene builds");
    assert!(solver.capillary_time_step().is_none());
    assert!(solver.next_time_step() > 10.0 * limit);
}
