//! A surface liquid particle next to reacting gas takes its previous
//! pressure as its Dirichlet value (dropping it to 0 against the gas's
//! reaction would be a jump the interface does not have), but no more than
//! the mean previous pressure of the liquid-stage unknowns around it. Without
//! the bound, a particle pressed hard at one step (where a jet lands) kept
//! that pressure for as long as it stayed on the surface, 2–14 kPa over tens
//! of steps in the breaking wave, and drove the run to diverge (README,
//! "Stability").

use mps::particles::{Kind, Vec2};
use mps::pressure::PressureRole;
use mps::scene::Scene;
use mps::solver::Solver;
use std::path::Path;

fn nearest(solver: &Solver, at: Vec2) -> usize {
    let p = &solver.particles;
    (0..p.len())
        .filter(|&i| p.kind[i].is_fluid())
        .min_by(|&i, &j| {
            (p.position[i] - at)
                .norm()
                .total_cmp(&(p.position[j] - at).norm())
        })
        .unwrap()
}

#[test]
fn a_surface_particle_beside_reacting_gas_holds_no_more_than_the_water_around_it() {
    // Water under a band of air; one water particle of the second row from
    // the top turned into gas, so that liquid surrounds it and it reacts.
    let scene = Scene::load(Path::new("cases/two_layer_at_rest.toml")).expect("the case loads");
    let mut solver = Solver::from_scene(&scene).expect("the case builds");
    let l0 = solver.spacing;
    let top = 0.15 - 0.5 * l0;
    let x = 0.15 + 0.5 * l0;
    let gas = nearest(&solver, Vec2::new(x, top - l0));
    let above = nearest(&solver, Vec2::new(x, top));
    let beside = nearest(&solver, Vec2::new(x + l0, top));
    let p = &mut solver.particles;
    assert_eq!(
        (p.kind[gas], p.kind[above], p.kind[beside]),
        (Kind::Liquid, Kind::Liquid, Kind::Liquid)
    );
    p.kind[gas] = Kind::Gas;
    // The previous pressures: 100 Pa everywhere but at the two surface
    // particles, one pressed far above the water around it, one below it.
    p.pressure.fill(100.0);
    p.pressure[above] = 1.0e4;
    p.pressure[beside] = 40.0;

    solver.step().expect("one step");
    assert!(solver.is_reacting(gas), "liquid surrounds the gas particle");
    let role = solver.pressure_roles();
    assert_eq!(
        (role[above], role[beside]),
        (PressureRole::Surface, PressureRole::Surface)
    );
    let dirichlet = &solver.pressure_system.dirichlet;
    // The unknowns around `above` were all at 100 Pa.
    assert!(
        (dirichlet[above] - 100.0).abs() < 1e-9,
        "pressed: {} Pa",
        dirichlet[above]
    );
    assert!(
        (dirichlet[beside] - 40.0).abs() < 1e-9,
        "below the water around it: {} Pa",
        dirichlet[beside]
    );
}

#[test]
fn a_drop_on_reacting_gas_with_no_water_around_it_is_at_zero_pressure() {
    // A gas particle of the air band turned into a liquid drop and moved
    // to 0.3 l0 from another: the gas particle reacts by the density test
    // (the seed's lone droplet), and neither has an unknown of the liquid
    // stage within reach.
    let scene = Scene::load(Path::new("cases/two_layer_at_rest.toml")).expect("the case loads");
    let mut solver = Solver::from_scene(&scene).expect("the case builds");
    let l0 = solver.spacing;
    let centre = Vec2::new(0.15 + 0.5 * l0, 0.175 + 0.5 * l0);
    let gas = nearest(&solver, centre);
    let drop = nearest(&solver, centre + Vec2::new(l0, 0.0));
    let p = &mut solver.particles;
    assert_eq!((p.kind[gas], p.kind[drop]), (Kind::Gas, Kind::Gas));
    p.kind[drop] = Kind::Liquid;
    p.position[drop] = p.position[gas] + Vec2::new(0.3 * l0, 0.0);
    p.pressure[drop] = 1.0e4;

    solver.step().expect("one step");
    assert!(solver.is_reacting(gas), "the drop makes the gas react");
    assert_eq!(solver.pressure_roles()[drop], PressureRole::Surface);
    assert_eq!(solver.pressure_system.dirichlet[drop], 0.0);
}
