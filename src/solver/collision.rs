//! The collision guard against clumping (common practice in MPS codes, e.g.
//! Koshizuka's textbook code): a fluid particle approaching a neighbour closer
//! than `collision_distance · l0` loses the approaching part of its relative
//! normal velocity, with restitution `e`. Fluid pairs share the impulse by
//! mass (equal for a pair of one phase; a gas particle gives way to liquid);
//! walls are infinitely heavy. Each new velocity is computed from the
//! old ones (two buffers), so the result does not depend on particle order.

use super::Solver;
use crate::particles::Kind;
use rayon::prelude::*;

pub(super) fn apply(s: &mut Solver, dt: f64) {
    let p = &s.particles;
    let limit = s.settings.collision_distance * s.spacing;
    if limit <= 0.0 {
        return;
    }
    let limit2 = limit * limit;
    let restitution = s.settings.restitution;
    let neighbours = &s.neighbours;
    let liquid = s.liquid.density;
    let gas = s.gas.as_ref().map_or(liquid, |g| g.settings.density);
    let density = |k: Kind| if k == Kind::Gas { gas } else { liquid };

    s.scratch.par_iter_mut().enumerate().for_each(|(i, new_u)| {
        let ui = p.velocity[i];
        *new_u = ui;
        if !p.kind[i].is_fluid() {
            return;
        }
        let ri = p.position[i];
        for &j in neighbours.near(i) {
            let j = j as usize;
            let d = p.position[j] - ri;
            let d2 = d.norm_squared();
            if d2 >= limit2 || d2 == 0.0 {
                continue;
            }
            // Approach speed along the line of centres.
            let approach = (ui - p.velocity[j]).dot(&d) / d2.sqrt();
            if approach <= 0.0 {
                continue;
            }
            // i takes the share m_j / (m_i + m_j) of the exchanged impulse.
            let mass_share = if p.kind[j].is_fluid() {
                let (mi, mj) = (density(p.kind[i]), density(p.kind[j]));
                mj / (mi + mj)
            } else {
                1.0
            };
            let n = d / d2.sqrt();
            *new_u -= n * ((1.0 + restitution) * mass_share * approach);
        }
    });

    let new_velocity = std::mem::take(&mut s.scratch);
    s.update_fluid(|i, u, r| {
        // Move as if the corrected velocity had applied over the whole step.
        *r += (new_velocity[i] - *u) * dt;
        *u = new_velocity[i];
    });
    s.scratch = new_velocity;
}
