//! Number density at `r*` and the free surface (method.md §3.2–3.3).
//!
//! `n*_i = Σ_j w(|r_ij|)` over every neighbour (liquid, wall and dummy, and
//! reacting gas) with the density radius: this is the liquid stage, which
//! leaves non-reacting gas out, so liquid next to gas is free surface. A
//! particle is on the free surface when `n*_i < β n0`, or, with the second
//! test of Gotoh et al. (2003b) switched on, when its neighbour count is below
//! `β_N N0`. With `density_min_distance` set (0 by default, the seed's
//! weight) a pair closer than that many l0 counts as if it were that far
//! apart: the weight is singular at r = 0, and a pair the step has brought
//! nearly together (the collision guard only stops approach) reads as
//! several n0 and is thrown apart by its pressure.

use super::Solver;
use crate::kernel::density_and_count;
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, Particles};
use crate::pressure::PressureRole;
use rayon::prelude::*;

pub(super) fn number_density(s: &mut Solver) {
    let min_r = s.settings.density_min_distance * s.spacing;
    if let Some(gas) = s.gas.as_mut() {
        // The gas stage's number density comes out of the same pass.
        gas.number_densities(
            &s.particles,
            &s.neighbours,
            &s.kernels,
            min_r,
            &mut s.number_density,
            &mut s.neighbour_count,
        );
        return;
    }
    let p = &s.particles;
    let kernel = &s.kernels.density;
    let neighbours = &s.neighbours;
    // Without a gas phase there is no gas to leave out.
    let counts = |j: usize| p.kind[j] != Kind::Gas;
    s.number_density
        .par_iter_mut()
        .zip(s.neighbour_count.par_iter_mut())
        .enumerate()
        .for_each(|(i, (n, count))| {
            (*n, *count) = if p.kind[i] == Kind::Dummy {
                (0.0, 0)
            } else {
                density_and_count(&p.position, neighbours.near(i), i, kernel, min_r, counts)
            };
        });
}

pub(super) fn free_surface(s: &mut Solver) {
    let (n, count) = (&s.number_density, &s.neighbour_count);
    let (settings, lattice) = (&s.settings, &s.kernels.density);
    let on_surface = |i: usize| settings.on_free_surface(n[i], count[i], lattice);
    let kind = &s.particles.kind;
    let Some(gas) = s.gas.as_ref() else {
        s.pressure_system.classify(kind, on_surface);
        return;
    };
    let reacting = &gas.reacting;
    s.pressure_system.set_roles(|i| match kind[i] {
        Kind::Dummy => PressureRole::Excluded,
        Kind::Gas if !reacting[i] => PressureRole::Excluded,
        _ if on_surface(i) => PressureRole::Surface,
        _ => PressureRole::Unknown,
    });
    // A surface liquid particle bordering a sealed gas body takes the body's
    // pressure (the pocket pushes back); one next to reacting gas keeps its
    // previous pressure as the Dirichlet value, since dropping it to 0
    // against the reaction of the gas would be a pressure jump the interface
    // does not have; see [`pressure_beside_reacting_gas`] for its bound.
    let sealed = s.two_phase.sealed_gas_pressure
        && s.two_phase.coupling == super::settings::Coupling::Improved;
    let (p, re) = (&s.particles, s.kernels.density.re);
    let neighbours = &s.neighbours;
    let role = &s.pressure_system.role;
    s.pressure_system
        .dirichlet
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, d)| {
            if role[i] != PressureRole::Surface {
                return;
            }
            // Walls too: a wall facing the pocket at 0 would draw the liquid
            // up along it into the gas.
            if let Some(pocket) = sealed
                .then(|| gas.sealed_pressure_near(i, p, neighbours, re))
                .flatten()
            {
                *d = pocket;
            } else if p.kind[i] == Kind::Liquid
                && let Some(value) =
                    pressure_beside_reacting_gas(i, p, neighbours, role, reacting, re)
            {
                *d = value;
            }
        });
}

/// The Dirichlet value of surface liquid particle `i` if reacting gas lies
/// within `re` of it (`None` otherwise): its previous pressure, but no more
/// than the mean previous pressure of the liquid-stage unknowns within `re`
/// (liquid, wall and reacting gas), and 0 if there are none (a drop in the
/// air). Unbounded, a particle that was pressed at the last step, where a
/// jet lands, kept that pressure for as long as it stayed on the surface: in
/// the breaking wave 2–14 kPa for tens of steps, where the bed is at
/// 0.9 kPa, driving the particles around it until the run diverged (README,
/// "Stability"). One pass over the neighbours finds both.
fn pressure_beside_reacting_gas(
    i: usize,
    p: &Particles,
    neighbours: &NeighbourList,
    role: &[PressureRole],
    reacting: &[bool],
    re: f64,
) -> Option<f64> {
    let (mut beside_reacting, mut sum, mut count) = (false, 0.0, 0usize);
    for &j in neighbours.near(i) {
        let j = j as usize;
        if (p.position[j] - p.position[i]).norm_squared() >= re * re {
            continue;
        }
        beside_reacting |= reacting[j];
        if role[j] == PressureRole::Unknown {
            sum += p.pressure[j];
            count += 1;
        }
    }
    beside_reacting.then(|| {
        if count == 0 {
            0.0
        } else {
            (sum / count as f64).min(p.pressure[i])
        }
    })
}
