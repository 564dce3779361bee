//! Velocity smoothing (XSPH, Monaghan 1989), the last pass of a step.
//!
//! `u_i += ε Σ_j (u_j − u_i) w_ij / n0` over neighbours of the same phase
//! within the density radius, with its own ε for each phase
//! (`velocity_smoothing`, `gas_velocity_smoothing`). The pair terms are
//! antisymmetric, so momentum is conserved; what it removes is
//! particle-scale velocity noise. Plain MPS in a tank at
//! rest grows such noise into circulation cells at the corners where the free
//! surface meets a wall (measured: 0.1 m/s after 0.3 s in 0.15 m of water);
//! this pass keeps it below 2 mm/s. The growth is the scheme's own (the
//! textbook step, `tools/textbook_still_water.c`, shows it too): the
//! minimum-neighbour gradient destabilises the particle lattice and the p = 0
//! surface particles; the walls only seed it (README, "Why velocity
//! smoothing"). It acts like an artificial kinematic
//! viscosity of about `ε λ / (2 D0 Δt)`, which is why the README reports the
//! dam-break front with and without it. The breaking wave leaves its liquid
//! unsmoothed: that viscosity is what kept its crest from overturning
//! (README, "Breaking wave").

use super::Solver;
use crate::kernel::weight;
use crate::particles::{Kind, Vec2};
use rayon::prelude::*;

/// Whether the pass has anything to do: a phase present with a non-zero ε.
pub(super) fn is_on(s: &Solver) -> bool {
    s.settings.velocity_smoothing > 0.0
        || (s.gas.is_some() && s.settings.gas_velocity_smoothing > 0.0)
}

pub(super) fn apply(s: &mut Solver) {
    let p = &s.particles;
    let re = s.kernels.density.re;
    let kernel = s.kernels.density;
    let n0 = s.kernels.density.n0;
    let liquid_scale = s.settings.velocity_smoothing / n0;
    let gas_scale = s.settings.gas_velocity_smoothing / n0;
    let neighbours = &s.neighbours;
    s.scratch.par_iter_mut().enumerate().for_each(|(i, du)| {
        *du = Vec2::zeros();
        let phase = p.kind[i];
        let scale = match phase {
            Kind::Liquid => liquid_scale,
            Kind::Gas => gas_scale,
            _ => 0.0,
        };
        if scale == 0.0 {
            return;
        }
        let (ri, ui) = (p.position[i], p.velocity[i]);
        for &j in neighbours.near(i) {
            let j = j as usize;
            if p.kind[j] == phase {
                let r2 = (p.position[j] - ri).norm_squared();
                if kernel.has_weight(r2) {
                    *du += (p.velocity[j] - ui) * weight(r2.sqrt(), re);
                }
            }
        }
        *du *= scale;
    });
    let du = &s.scratch;
    s.particles
        .velocity
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, u)| *u += du[i]);
}
