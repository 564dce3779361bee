//! The explicit part of the step (method.md §3.1): viscosity and gravity give
//! the provisional velocity `u* = u + Δt (ν ∇²u + g)`, and particles move to
//! `r* = r + Δt u*`. Wall and dummy particles enter the viscous sum with
//! their prescribed velocity (zero unless the wall moves), which makes the
//! walls no-slip. Each fluid particle uses the kinematic viscosity of its
//! own phase.

use super::Solver;
use super::settings::ReactingMotion;
use crate::particles::Kind;
use rayon::prelude::*;

pub(super) fn apply(s: &mut Solver, dt: f64) {
    let p = &s.particles;
    let (nu_liquid, nu_gas) = if s.physics.viscosity {
        let gas = s
            .gas
            .as_ref()
            .map_or(0.0, |g| g.settings.viscosity / g.settings.density);
        (s.liquid.kinematic_viscosity(), gas)
    } else {
        (0.0, 0.0)
    };
    let lap = s.kernels.laplacian;
    let laplacian = lap.laplacian_coefficient();
    let gravity = s.gravity;
    let neighbours = &s.neighbours;
    // Reacting gas moving with the liquid stage has liquid inertia and gas
    // weight: its gravity per unit (liquid) mass is ρ_g/ρ_l g. The marks are
    // the last step's, as this step's come after the explicit part.
    let light = match &s.gas {
        Some(g) if s.two_phase.reacting_motion == ReactingMotion::LiquidStage => {
            Some((&g.reacting, g.settings.density / s.liquid.density))
        }
        _ => None,
    };

    s.scratch
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, acceleration)| {
            if !p.kind[i].is_fluid() {
                *acceleration = super::Vec2::zeros();
                return;
            }
            let mut viscous = super::Vec2::zeros();
            let nu = if p.kind[i] == Kind::Gas {
                nu_gas
            } else {
                nu_liquid
            };
            if nu != 0.0 {
                let (ri, ui) = (p.position[i], p.velocity[i]);
                for &j in neighbours.of(i) {
                    let j = j as usize;
                    let r2 = (p.position[j] - ri).norm_squared();
                    if lap.has_weight(r2) {
                        viscous += (p.velocity[j] - ui) * crate::kernel::weight(r2.sqrt(), lap.re);
                    }
                }
            }
            let weight = match light {
                Some((reacting, ratio)) if reacting[i] => gravity * ratio,
                _ => gravity,
            };
            *acceleration = viscous * (nu * laplacian) + weight;
        });

    let acceleration = std::mem::take(&mut s.scratch);
    s.update_fluid(|i, u, r| {
        *u += acceleration[i] * dt;
        *r += *u * dt;
    });
    s.scratch = acceleration;
}
