//! The pressure-gradient correction (method.md §3.5):
//! `u' = −(Δt/ρ) ⟨∇p⟩`, `u = u* + u'`, `r = r* + Δt u'`, with
//! `⟨∇p⟩_i = (D0/n0) Σ_j (p_j − p̂_i) r_ij w_ij / |r_ij|²` over fluid and wall
//! neighbours within the density radius. With `p̂_i = min(p_i, min_j p_j)`
//! every term pushes particles apart, which keeps the particle arrangement
//! stable; `p̂_i = p_i` is the seed's eq. 7. A pair closer than
//! `gradient_min_distance` l0 is taken at that distance
//! ([`crate::kernel::gradient_factor`]).

use super::Solver;
use super::settings::{GradientForm, ReactingMotion};
use crate::kernel::gradient_factor;
use crate::particles::{Kind, Vec2};
use rayon::prelude::*;

/// Writes the liquid's correction velocity `u'` into `s.scratch` (zero for
/// every other particle); [`apply_correction`] applies it.
pub(super) fn liquid_correction(s: &mut Solver, dt: f64) {
    let p = &s.particles;
    let re = s.kernels.density.re;
    let kernel = s.kernels.density;
    let coefficient = s.kernels.density.gradient_coefficient();
    let scale = -dt / s.liquid.density;
    let form = s.settings.gradient;
    let min_r = s.settings.gradient_min_distance * s.spacing;
    let neighbours = &s.neighbours;
    // Reacting gas is part of the liquid stage: its pressure is its
    // reaction on the liquid.
    let reacting: &[bool] = s.gas.as_ref().map_or(&[], |g| &g.reacting);
    let with_liquid_stage = s.two_phase.reacting_motion == ReactingMotion::LiquidStage;
    let takes_part = |j: usize| match p.kind[j] {
        Kind::Liquid | Kind::Wall => true,
        Kind::Gas => reacting[j],
        Kind::Dummy => false,
    };

    // p̂_i: the smallest pressure around each particle taking part.
    let minimum = &mut s.pressure_floor;
    minimum.par_iter_mut().enumerate().for_each(|(i, m)| {
        *m = p.pressure[i];
        if form == GradientForm::Own || !matches!(p.kind[i], Kind::Liquid | Kind::Gas) {
            return;
        }
        let ri = p.position[i];
        for &j in neighbours.near(i) {
            let j = j as usize;
            if takes_part(j) && (p.position[j] - ri).norm_squared() < re * re {
                *m = m.min(p.pressure[j]);
            }
        }
    });
    let minimum = &s.pressure_floor;

    let moves_with_liquid = |i: usize| match p.kind[i] {
        Kind::Liquid => true,
        Kind::Gas => with_liquid_stage && reacting[i],
        _ => false,
    };
    s.scratch.par_iter_mut().enumerate().for_each(|(i, du)| {
        *du = Vec2::zeros();
        if !moves_with_liquid(i) {
            return;
        }
        let ri = p.position[i];
        let mut gradient = Vec2::zeros();
        for &j in neighbours.near(i) {
            let j = j as usize;
            if !takes_part(j) {
                continue;
            }
            let d = p.position[j] - ri;
            let r2 = d.norm_squared();
            if !kernel.has_weight(r2) {
                continue;
            }
            let factor = gradient_factor(r2, re, min_r);
            if factor > 0.0 {
                gradient += d * ((p.pressure[j] - minimum[i]) * factor);
            }
        }
        *du = gradient * (coefficient * scale);
    });
}

/// `u = u* + u'`, `r = r* + Δt u'` with `u'` from `s.scratch`.
pub(super) fn apply_correction(s: &mut Solver, dt: f64) {
    let p = &mut s.particles;
    let du = &s.scratch;
    p.velocity
        .par_iter_mut()
        .zip(p.position.par_iter_mut())
        .enumerate()
        .for_each(|(i, (u, r))| {
            *u += du[i];
            *r += du[i] * dt;
        });
}
