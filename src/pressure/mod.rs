//! The pressure Poisson equation (method.md §3.4) and its solve.
//!
//! For every fluid or wall particle `i` inside the fluid (not on the free
//! surface) the discrete equation
//! `(2 D0 / (λ n0)) Σ_j w_ij (p_i − p_j) + α (ρ/Δt²) p_i = γ (ρ/Δt²) (n*_i − n0) / n0`
//! is one row of a sparse symmetric positive definite system: surface
//! particles carry a Dirichlet value (0 in single phase), which moves to the
//! right-hand side; dummy particles take no part. `γ` is the source
//! relaxation, `α` the artificial compressibility \[1/Pa\]. A group of unknowns
//! with no path to a Dirichlet particle would make the matrix singular when
//! `α = 0`; such groups are found by a flood fill from the surface and given
//! the Dirichlet value 0.

pub mod amg;
pub mod ic0;
pub mod pcg;
pub mod sparse;

use crate::kernel::{Kernels, weight};
use crate::neighbours::NeighbourList;
use crate::parallel::FrontierSearch;
use crate::particles::{Kind, Particles};
use crate::solver::settings::{SolverSettings, SourceTerm};
use pcg::{CgOutcome, Pcg};
use rayon::prelude::*;
use sparse::CsrMatrix;

/// The part a particle plays in the pressure solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PressureRole {
    /// An unknown of the system.
    Unknown,
    /// On the free surface: pressure prescribed (Dirichlet).
    Surface,
    /// Not in the system (dummy particles).
    Excluded,
}

/// The assembled system and the workspace to solve it, reused every step.
#[derive(Clone, Debug, Default)]
pub struct PressureSystem {
    /// Role of each particle in the current step.
    pub role: Vec<PressureRole>,
    /// Prescribed pressure of surface particles \[Pa\].
    pub dirichlet: Vec<f64>,
    /// Per-particle additions `(diagonal, right-hand side)` to an unknown's
    /// row, e.g. the gas compressibility of eq. 12. Reset by `set_roles`.
    pub extra: Vec<(f64, f64)>,
    row_of: Vec<u32>,
    particle_of: Vec<u32>,
    matrix: CsrMatrix,
    rhs: Vec<f64>,
    solution: Vec<f64>,
    pcg: Pcg,
    /// The search that grounds isolated groups of unknowns.
    grounding: FrontierSearch,
}

const NO_ROW: u32 = u32::MAX;

impl PressureSystem {
    pub fn new(n: usize) -> Self {
        PressureSystem {
            role: vec![PressureRole::Excluded; n],
            dirichlet: vec![0.0; n],
            row_of: vec![NO_ROW; n],
            extra: vec![(0.0, 0.0); n],
            ..Default::default()
        }
    }

    /// Sets each particle's role for a single-phase solve: dummies (and gas)
    /// are excluded; liquid and wall particles are unknowns unless
    /// `on_surface(i)`. Dirichlet values are reset to 0.
    pub fn classify(&mut self, kind: &[Kind], on_surface: impl Fn(usize) -> bool + Sync) {
        self.set_roles(|i| match kind[i] {
            Kind::Dummy | Kind::Gas => PressureRole::Excluded,
            Kind::Liquid | Kind::Wall if on_surface(i) => PressureRole::Surface,
            Kind::Liquid | Kind::Wall => PressureRole::Unknown,
        });
    }

    /// Sets each particle's role to `role_of(i)` and resets the Dirichlet
    /// values to 0 (callers with other values set `dirichlet` afterwards).
    pub fn set_roles(&mut self, role_of: impl Fn(usize) -> PressureRole + Sync) {
        let n = self.role.len();
        self.extra.resize(n, (0.0, 0.0));
        self.role
            .par_iter_mut()
            .zip(self.dirichlet.par_iter_mut())
            .zip(self.extra.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((role, d), extra))| {
                *role = role_of(i);
                *d = 0.0;
                *extra = (0.0, 0.0);
            });
    }

    /// Builds the matrix and right-hand side for the roles set by
    /// [`PressureSystem::classify`]; returns the number of unknowns.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble(
        &mut self,
        particles: &Particles,
        neighbours: &NeighbourList,
        number_density: &[f64],
        kernels: &Kernels,
        density: f64,
        dt: f64,
        settings: &SolverSettings,
    ) -> usize {
        let lap = kernels.laplacian;
        let re = lap.re;
        let pos = &particles.position;
        if settings.compressibility == 0.0 {
            self.ground_isolated_groups(particles, neighbours, re);
        }
        let extra = &self.extra;

        self.particle_of.clear();
        self.particle_of.extend(
            (0..particles.len() as u32).filter(|&i| self.role[i as usize] == PressureRole::Unknown),
        );
        let unknowns = self.particle_of.len();
        self.row_of.iter_mut().for_each(|r| *r = NO_ROW);
        for (row, &i) in self.particle_of.iter().enumerate() {
            self.row_of[i as usize] = row as u32;
        }

        let a = lap.laplacian_coefficient();
        let source = density / (dt * dt);
        let n0 = kernels.density.n0;
        let diagonal_extra = settings.compressibility * source;
        let relaxation = settings.source_relaxation;
        // Velocity-divergence part of the mixed source: −(ρ/Δt) ⟨∇·u*⟩ with
        // ⟨∇·u⟩_i = (D0/n0) Σ_j (u_j − u_i)·r_ij w_ij / |r_ij|² (density radius).
        let divergence_scale = match settings.source {
            SourceTerm::Density => 0.0,
            SourceTerm::Mixed => -density / dt * kernels.density.gradient_coefficient(),
        };
        let re_density = kernels.density.re;
        let velocity = &particles.velocity;
        let (role, dirichlet) = (&self.role, &self.dirichlet);

        // Pass 1: row lengths and right-hand sides.
        self.rhs.resize(unknowns, 0.0);
        self.matrix.row_start.resize(unknowns + 1, 0);
        let particle_of = &self.particle_of;
        self.rhs
            .par_iter_mut()
            .zip(self.matrix.row_start[1..].par_iter_mut())
            .enumerate()
            .for_each(|(row, (b, len))| {
                let i = particle_of[row] as usize;
                let mut entries = 1;
                let mut rhs = relaxation * source * (number_density[i] - n0) / n0 + extra[i].1;
                let mut divergence = 0.0;
                for &j in neighbours.of(i) {
                    let j = j as usize;
                    let d = pos[j] - pos[i];
                    let r2 = d.norm_squared();
                    // A pair without weight has no entry; an unknown
                    // neighbour needs only to be counted here.
                    if !lap.has_weight(r2) {
                        continue;
                    }
                    if divergence_scale != 0.0 && role[j] != PressureRole::Excluded {
                        let r = r2.sqrt();
                        let wd = weight(r, re_density);
                        if wd > 0.0 {
                            divergence += (velocity[j] - velocity[i]).dot(&d) * wd / (r * r);
                        }
                    }
                    match role[j] {
                        PressureRole::Unknown => entries += 1,
                        PressureRole::Surface => rhs += a * weight(r2.sqrt(), re) * dirichlet[j],
                        PressureRole::Excluded => {}
                    }
                }
                *b = rhs + divergence_scale * divergence;
                *len = entries;
            });
        self.matrix.lengths_to_offsets();

        // Pass 2: the entries, diagonal first.
        let row_of = &self.row_of;
        let CsrMatrix {
            row_start,
            col,
            val,
        } = &mut self.matrix;
        crate::parallel::fill_rows(0..unknowns, row_start, col, val, &|row, cols, vals| {
            let i = particle_of[row] as usize;
            let mut diagonal = diagonal_extra + extra[i].0;
            let mut k = 1;
            for &j in neighbours.of(i) {
                let j = j as usize;
                if role[j] == PressureRole::Excluded {
                    continue;
                }
                let r2 = (pos[j] - pos[i]).norm_squared();
                if !lap.has_weight(r2) {
                    continue;
                }
                let w = weight(r2.sqrt(), re);
                diagonal += a * w;
                if role[j] == PressureRole::Unknown {
                    cols[k] = row_of[j];
                    vals[k] = -a * w;
                    k += 1;
                }
            }
            cols[0] = row as u32;
            vals[0] = diagonal;
        });
        unknowns
    }

    /// Unknowns that cannot reach a Dirichlet particle through the Laplacian
    /// stencil get the Dirichlet value 0 (otherwise the system is singular).
    /// The search starts from the surface particles and the unknowns with a
    /// diagonal term of their own, and goes from unknown to unknown within
    /// `re`.
    fn ground_isolated_groups(
        &mut self,
        particles: &Particles,
        neighbours: &NeighbourList,
        re: f64,
    ) {
        let pos = &particles.position;
        let (role, extra) = (&self.role, &self.extra);
        self.grounding.run(
            role.len(),
            |i| {
                role[i] == PressureRole::Surface
                    || (role[i] == PressureRole::Unknown && extra[i].0 > 0.0)
            },
            |i| neighbours.of(i),
            |i, j| role[j] == PressureRole::Unknown && (pos[j] - pos[i]).norm() < re,
        );
        let reached = &self.grounding;
        self.role
            .par_iter_mut()
            .zip(self.dirichlet.par_iter_mut())
            .enumerate()
            .for_each(|(i, (role, dirichlet))| {
                if *role == PressureRole::Unknown && !reached.reached(i) {
                    *role = PressureRole::Surface;
                    *dirichlet = 0.0;
                }
            });
    }

    /// Solves the system, warm-started from `pressure`, and writes the new
    /// pressures back: unknowns from the solution (negative values set to zero
    /// if the settings ask), surface particles their Dirichlet value, excluded
    /// particles zero.
    pub fn solve(&mut self, pressure: &mut [f64], settings: &SolverSettings) -> CgOutcome {
        self.solve_beside(pressure, settings, |_| ()).0
    }

    /// [`PressureSystem::solve`], running `beside(roles)` at the same time
    /// (on another thread when there is one): work that needs this step's
    /// final roles but not its pressure, taken off the path of a step.
    pub fn solve_beside<R: Send>(
        &mut self,
        pressure: &mut [f64],
        settings: &SolverSettings,
        beside: impl FnOnce(&[PressureRole]) -> R + Send,
    ) -> (CgOutcome, R) {
        let particle_of = &self.particle_of;
        self.solution.resize(particle_of.len(), 0.0);
        self.solution
            .par_iter_mut()
            .enumerate()
            .for_each(|(row, x)| *x = pressure[particle_of[row] as usize]);
        let (pcg, matrix, rhs, solution) =
            (&mut self.pcg, &self.matrix, &self.rhs, &mut self.solution);
        let (outcome, aside) = rayon::join(
            || {
                pcg.solve(
                    matrix,
                    rhs,
                    solution,
                    settings.preconditioner,
                    settings.cg_tolerance,
                    settings.cg_max_iterations,
                )
            },
            || beside(&self.role),
        );
        let clamp = settings.clamp_negative_pressure;
        let (role, dirichlet, row_of, x) =
            (&self.role, &self.dirichlet, &self.row_of, &self.solution);
        pressure.par_iter_mut().enumerate().for_each(|(i, p)| {
            *p = match role[i] {
                PressureRole::Unknown => {
                    let v = x[row_of[i] as usize];
                    if clamp { v.max(0.0) } else { v }
                }
                PressureRole::Surface => dirichlet[i],
                PressureRole::Excluded => 0.0,
            };
        });
        (outcome, aside)
    }

    /// The assembled matrix (for tests and diagnostics).
    pub fn matrix(&self) -> &CsrMatrix {
        &self.matrix
    }

    /// The assembled right-hand side.
    pub fn rhs(&self) -> &[f64] {
        &self.rhs
    }
}
