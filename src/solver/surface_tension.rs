//! Surface tension on the liquid's free surface (method.md §5), applied
//! before the explicit part so it acts like the other body forces and the
//! pressure solve of the same step answers it.
//!
//! Two models ([`SurfaceTensionModel`]):
//!
//! **`normals`** (the default). A liquid particle is a surface particle when
//! the free-surface test of the liquid stage holds for it
//! ([`SolverSettings::on_free_surface`](super::settings::SolverSettings::on_free_surface)
//! with the liquid stage's number density, at the start of the step). Its
//! outward unit normal `n̂` points from the centroid of the liquid within
//! `r_st` towards the particle. On a circle through two particles
//! `r_j − r_i = R (n̂_j − n̂_i)`, so the curvature of the line of surface
//! particles is the least-squares slope
//! `κ_c = Σ_j (n̂_j − n̂_i)·r_ij / Σ_j |r_ij|²` over the surface neighbours
//! within `r_st`, whatever their spacing along the surface. The interface
//! lies half a spacing outside the centres of the surface particles (that is
//! how a shape is filled on the lattice), so `κ = κ_c / (1 + κ_c l0/2)`,
//! with `|κ_c| ≤ 1/l0` (no radius below a spacing is resolved). Every liquid
//! particle on the surface or within the density radius of it takes the
//! mean `κ̄` of the surface particles within `r_st`.
//!
//! The force is the jump of the Laplace pressure, written with the pressure
//! gradient's own operator: the MPS gradient of the capillary pressure
//! `p_c = σ κ̄_i` on the liquid (and walls and reacting gas) around `i`, 0 on
//! surface particles, with the same reference `p̂` as the pressure gradient
//! (`[solver] gradient`). The pressure solve puts `p = 0` on surface
//! particles; with this force the state `p = σ κ̄` inside is then balanced
//! particle by particle, on the two or three layers the pressure gradient
//! reaches across the surface, so the drop's pressure is the Laplace jump
//! `σ/R`. (A force `σ κ / l0` on the surface particles alone, Nomura's form,
//! pulls the surface layer in while the layer below is pushed out: see the
//! README.)
//!
//! **`count`** (Nomura et al. 2001, as method.md §5 states it). A surface
//! particle (number density of liquid and solid below `β n0`) counts the
//! liquid particles within `r_st` (step weight, itself included); against
//! the count of a flat surface on the lattice this gives the angle
//! `θ = π · count / count_flat` of the disk the liquid covers. A circle
//! through `i` of radius `R` covers `θ` with `cos(θ/2) = r_st / (2R)`, so
//! `κ = (2 / r_st) cos(θ/2)`. The force per unit volume `σ κ δ`, `δ = 1/l0`,
//! acts on the surface particle along the inward normal, from the gradient
//! of the liquid number density.

use super::Solver;
use super::settings::{GradientForm, SurfaceTensionModel};
use crate::kernel::{density_and_count, weight};
use crate::particles::{Kind, Vec2};
use rayon::prelude::*;

/// Per-particle working space of the `normals` model, sized once.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    /// Outward unit normal of a surface particle, zero for any other.
    normal: Vec<Vec2>,
    /// Curvature of a surface particle \[1/m\] (NaN: none).
    own: Vec<f64>,
    /// Mean curvature around a particle on or next to the surface (NaN: none).
    mean: Vec<f64>,
}

impl Scratch {
    pub fn new(n: usize) -> Scratch {
        Scratch {
            normal: vec![Vec2::zeros(); n],
            own: vec![f64::NAN; n],
            mean: vec![f64::NAN; n],
        }
    }
}

/// Liquid particles (the particle itself included) within `r_st_l0` of a
/// particle of a flat lattice surface, the particle's own row included.
pub fn flat_surface_count(r_st_l0: f64) -> usize {
    let reach = r_st_l0.ceil() as i64;
    let mut count = 0;
    for i in -reach..=reach {
        for j in -reach..=0 {
            if ((i * i + j * j) as f64).sqrt() < r_st_l0 {
                count += 1;
            }
        }
    }
    count
}

/// Curvature \[1/m\] from the liquid count within `r_st` \[m\].
pub fn curvature(count: usize, count_flat: usize, r_st: f64) -> f64 {
    let theta = (std::f64::consts::PI * count as f64 / count_flat as f64)
        .clamp(0.0, 2.0 * std::f64::consts::PI);
    2.0 / r_st * (0.5 * theta).cos()
}

pub(super) fn apply(s: &mut Solver, dt: f64) {
    match s.physics.surface_tension_model {
        SurfaceTensionModel::Count => count_force(s),
        SurfaceTensionModel::Normals => {
            let mut scratch = std::mem::take(&mut s.surface);
            if scratch.normal.len() != s.particles.len() {
                scratch = Scratch::new(s.particles.len());
            }
            estimate(s, &mut scratch);
            jump_force(s, &scratch);
            s.surface = scratch;
        }
    }
    let acceleration = &s.scratch;
    s.particles
        .velocity
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, u)| *u += acceleration[i] * dt);
}

/// The mean curvature `κ̄` \[1/m\] the `normals` model would use at each
/// particle in the current state (`None` away from the surface), for
/// diagnostics and tests. The neighbour list must be current (it is after a
/// step) and reach `surface_tension_radius`.
pub fn curvatures(s: &Solver) -> Vec<Option<f64>> {
    let mut scratch = Scratch::new(s.particles.len());
    estimate(s, &mut scratch);
    scratch
        .mean
        .iter()
        .map(|&k| k.is_finite().then_some(k))
        .collect()
}

/// Normals, curvatures and their means for the `normals` model.
fn estimate(s: &Solver, out: &mut Scratch) {
    let p = &s.particles;
    let neighbours = &s.neighbours;
    let l0 = s.spacing;
    let r_st = s.physics.surface_tension_radius * l0;
    let (settings, lattice) = (&s.settings, &s.kernels.density);
    let re = lattice.re;
    let reacting: &[bool] = s.gas.as_ref().map_or(&[], |g| &g.reacting);
    let counts = |j: usize| p.kind[j] != Kind::Gas || reacting[j];

    out.normal
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, normal)| {
            *normal = Vec2::zeros();
            if p.kind[i] != Kind::Liquid {
                return;
            }
            let (n, count) =
                density_and_count(&p.position, neighbours.near(i), i, lattice, 0.0, counts);
            if !settings.on_free_surface(n, count, lattice) {
                return;
            }
            let ri = p.position[i];
            let mut inward = Vec2::zeros();
            for &j in neighbours.of(i) {
                let j = j as usize;
                let d = p.position[j] - ri;
                if p.kind[j] == Kind::Liquid && d.norm_squared() < r_st * r_st {
                    inward += d;
                }
            }
            let length = inward.norm();
            if length > 0.0 {
                *normal = -inward / length;
            }
        });

    let normal = &out.normal;
    let surface = |j: usize| normal[j] != Vec2::zeros();
    out.own.par_iter_mut().enumerate().for_each(|(i, kappa)| {
        *kappa = f64::NAN;
        if !surface(i) {
            return;
        }
        let ri = p.position[i];
        let (mut turn, mut length2) = (0.0, 0.0);
        for &j in neighbours.of(i) {
            let j = j as usize;
            let d = p.position[j] - ri;
            let r2 = d.norm_squared();
            if j != i && surface(j) && r2 < r_st * r_st {
                turn += (normal[j] - normal[i]).dot(&d);
                length2 += r2;
            }
        }
        if length2 > 0.0 {
            let centres = (turn / length2).clamp(-1.0 / l0, 1.0 / l0);
            *kappa = centres / (1.0 + 0.5 * l0 * centres);
        }
    });

    let own = &out.own;
    out.mean.par_iter_mut().enumerate().for_each(|(i, mean)| {
        *mean = f64::NAN;
        if p.kind[i] != Kind::Liquid {
            return;
        }
        let ri = p.position[i];
        let mut near = surface(i);
        let (mut sum, mut count) = (0.0, 0usize);
        if own[i].is_finite() {
            sum += own[i];
            count += 1;
        }
        for &j in neighbours.of(i) {
            let j = j as usize;
            if j == i || !surface(j) {
                continue;
            }
            let r2 = (p.position[j] - ri).norm_squared();
            near |= r2 < re * re;
            if r2 < r_st * r_st && own[j].is_finite() {
                sum += own[j];
                count += 1;
            }
        }
        if near && count > 0 {
            *mean = sum / count as f64;
        }
    });
}

/// Acceleration of the Laplace-pressure jump into `s.scratch`: the MPS
/// gradient (density radius) of `p_c`, which is `σ κ̄_i` on every neighbour
/// of `i` that takes part in the liquid stage and 0 on surface particles,
/// divided by ρ.
fn jump_force(s: &mut Solver, scratch: &Scratch) {
    let p = &s.particles;
    let neighbours = &s.neighbours;
    let re = s.kernels.density.re;
    let coefficient = s.kernels.density.gradient_coefficient() / s.liquid.density;
    let sigma = s.physics.surface_tension;
    let min_reference = s.settings.gradient == GradientForm::MinNeighbour;
    let reacting: &[bool] = s.gas.as_ref().map_or(&[], |g| &g.reacting);
    let takes_part = |j: usize| match p.kind[j] {
        Kind::Liquid | Kind::Wall => true,
        Kind::Gas => reacting[j],
        Kind::Dummy => false,
    };
    let (normal, mean) = (&scratch.normal, &scratch.mean);
    let surface = |j: usize| normal[j] != Vec2::zeros();

    s.scratch
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, acceleration)| {
            *acceleration = Vec2::zeros();
            if !mean[i].is_finite() {
                return;
            }
            let jump = sigma * mean[i];
            let capillary = |j: usize| if surface(j) { 0.0 } else { jump };
            let ri = p.position[i];
            // Σ p_c,j r_ij w / r² and Σ r_ij w / r²: the reference p̂ is
            // subtracted once it is known.
            let (mut weighted, mut plain) = (Vec2::zeros(), Vec2::zeros());
            let mut reference = capillary(i);
            for &j in neighbours.near(i) {
                let j = j as usize;
                if !takes_part(j) {
                    continue;
                }
                let d = p.position[j] - ri;
                let r2 = d.norm_squared();
                let w = weight(r2.sqrt(), re);
                if w > 0.0 {
                    let term = d * (w / r2);
                    weighted += term * capillary(j);
                    plain += term;
                    if min_reference {
                        reference = reference.min(capillary(j));
                    }
                }
            }
            *acceleration = (weighted - plain * reference) * coefficient;
        });
}

/// Nomura's model: `σ κ / l0` along the inward normal of each surface
/// particle, `κ` from the liquid count, into `s.scratch` (divided by ρ).
fn count_force(s: &mut Solver) {
    let sigma = s.physics.surface_tension;
    let l0 = s.spacing;
    let r_st = s.physics.surface_tension_radius * l0;
    let count_flat = flat_surface_count(s.physics.surface_tension_radius);
    let re = s.kernels.density.re;
    let n_limit = s.settings.surface_beta * s.kernels.density.n0;
    // σ κ δ / ρ, δ = 1/l0.
    let scale = sigma / (s.liquid.density * l0);
    let p = &s.particles;
    let neighbours = &s.neighbours;
    // The liquid and the solid hold the surface; gas does not.
    let dense = |k: Kind| k != Kind::Gas;

    s.scratch
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, acceleration)| {
            *acceleration = Vec2::zeros();
            if p.kind[i] != Kind::Liquid {
                return;
            }
            let ri = p.position[i];
            let (mut n, mut count, mut inward) = (0.0, 1usize, Vec2::zeros());
            for &j in neighbours.of(i) {
                let j = j as usize;
                let d = p.position[j] - ri;
                let r = d.norm();
                if dense(p.kind[j]) {
                    n += weight(r, re);
                }
                if p.kind[j] == Kind::Liquid && r < r_st && r > 0.0 {
                    count += 1;
                    inward += d * (weight(r, r_st) / (r * r));
                }
            }
            let length = inward.norm();
            if n >= n_limit || length == 0.0 {
                return;
            }
            let kappa = curvature(count, count_flat, r_st);
            *acceleration = inward * (scale * kappa / length);
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    const L0: f64 = 0.001;

    /// A solver for one liquid region on the lattice (l0 = 1 mm), with its
    /// neighbour list built.
    fn lattice(region: &str) -> Solver {
        let text = format!(
            "gravity = [0.0, 0.0]\n[domain]\nmin = [-0.05, -0.05]\nmax = [0.05, 0.05]\n\
             [particles]\nspacing = {L0:?}\n[physics]\nsurface_tension = 0.5\n\
             [[fluid]]\n{region}\n"
        );
        let scene = Scene::parse(&text, std::path::Path::new("lattice.toml")).unwrap();
        let mut s = Solver::from_scene(&scene).unwrap();
        let positions = s.particles.position.clone();
        s.neighbours.build(&positions, 5.0 * L0);
        s
    }

    #[test]
    fn on_a_lattice_disk_the_curvature_is_one_over_the_radius() {
        for radius in [8.0, 16.0] {
            let s = lattice(&format!(
                "shape = \"circle\"\ncenter = [0.0, 0.0]\nradius = {:?}",
                radius * L0
            ));
            // The radius of the disk the particles fill.
            let filled = (s.particles.len() as f64 / std::f64::consts::PI).sqrt() * L0;
            let on_surface: Vec<f64> = curvatures(&s)
                .iter()
                .zip(&s.particles.position)
                .filter(|(_, r)| r.norm() > filled - 1.5 * L0)
                .map(|(k, _)| k.expect("every particle near the edge has a curvature"))
                .collect();
            let mean = on_surface.iter().sum::<f64>() / on_surface.len() as f64;
            assert!(
                (mean * filled - 1.0).abs() < 0.05,
                "R = {radius} l0: κ R = {}",
                mean * filled
            );
        }
    }

    #[test]
    fn a_flat_surface_has_no_curvature_away_from_its_corners() {
        let s = lattice("shape = \"rectangle\"\nmin = [-0.02, 0.0]\nmax = [0.02, 0.01]");
        let kappa = curvatures(&s);
        for (i, r) in s.particles.position.iter().enumerate() {
            if r.x.abs() < 0.01 && r.y > 0.0095 {
                let k = kappa[i].expect("a top particle has a curvature");
                assert!(k.abs() * L0 < 1e-9, "κ = {k} at {r:?}");
            }
        }
    }

    #[test]
    fn a_flat_surface_has_no_curvature_and_a_lone_particle_the_most() {
        let flat = flat_surface_count(3.1);
        assert!(curvature(flat, flat, 0.0031).abs() < 1e-9);
        // Alone: θ = π / flat, κ close to 2 / r_st.
        let lone = curvature(1, flat, 0.0031);
        assert!(lone > 0.9 * 2.0 / 0.0031, "{lone}");
        // Inside a concave corner the liquid covers more than half: κ < 0.
        assert!(curvature(flat + flat / 2, flat, 0.0031) < 0.0);
    }

    #[test]
    fn the_flat_count_is_half_the_disk_and_the_row() {
        // Within 3.1 l0 a full lattice disk holds 29 points (self included),
        // the row through the centre 7: a half disk with the row is (29 + 7) / 2.
        assert_eq!(flat_surface_count(3.1), 18);
    }
}
