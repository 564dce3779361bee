//! The time step of the MPS method as a pipeline of named passes.
//!
//! [`Solver::step`] reads like method.md §3: choose Δt; find neighbours; the
//! explicit part (viscosity and gravity) gives `u*`, `r*`; the collision guard;
//! the number density `n*` and the free surface; the pressure Poisson equation
//! assembled and solved; the pressure-gradient correction. With a gas phase
//! the gas stage's pressure (method.md §4) is solved at the same time as the
//! liquid's: neither needs the other's result. Each pass is timed, so a
//! profile of the step comes for free ([`StageTimes`]).

mod collision;
mod density;
mod error;
mod explicit;
mod gradient;
pub mod renumber;
pub mod settings;
mod settle;
mod smoothing;
pub mod surface_tension;

pub use error::SolverError;

use crate::kernel::Kernels;
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, Particles, Vec2};
use crate::pressure::pcg::CgOutcome;
use crate::pressure::{PressureRole, PressureSystem};
use crate::scene::{Aabb, FluidProperties, Scene, SceneError};
use crate::two_phase::GasPhase;
use crate::two_phase::reacting::ReactingGasRule;
use crate::wall_motion::MovingWalls;
use rayon::prelude::*;
use settings::{Physics, SolverSettings, TwoPhaseSettings};
use std::time::{Duration, Instant};

/// Extra search radius beyond the Laplacian radius (and, for the near
/// sub-list, the number-density radius), in l0, for Courant number `C`: the
/// neighbour list is built once per step at `r^n` and reused at `r*`, so it
/// must cover the relative displacement of two particles within the step's
/// explicit part, at most about `2 C l0` (both moving at the fastest speed
/// the step was sized for, towards each other). 0.6 l0 for `C ≤ 0.25` (the
/// default is 0.2), and a fifth more than `2 C l0` above that.
fn search_skin_l0(courant: f64) -> f64 {
    (2.4 * courant).max(0.6)
}

/// Wall time spent in each pass, accumulated over all steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    pub neighbours: Duration,
    pub explicit: Duration,
    pub density: Duration,
    pub assembly: Duration,
    pub solve: Duration,
    pub correction: Duration,
    /// The gas stage: its density, roles, assembly and solve.
    pub gas_stage: Duration,
    /// Wall time of the two pressure stages together: `assembly + solve +
    /// gas_stage` when they run one after the other, less when the liquid
    /// stage and the gas stage run at once on two threads.
    pub pressure_stages: Duration,
    /// Steps and conjugate-gradient iterations counted over the same period.
    pub steps: u64,
    pub cg_iterations: u64,
}

impl std::ops::AddAssign for StageTimes {
    /// Sums two periods' times and counts (e.g. rounds of a benchmark).
    fn add_assign(&mut self, other: StageTimes) {
        // Destructured, so that a new field cannot be left out of the sum.
        let StageTimes {
            neighbours,
            explicit,
            density,
            assembly,
            solve,
            correction,
            gas_stage,
            pressure_stages,
            steps,
            cg_iterations,
        } = other;
        self.neighbours += neighbours;
        self.explicit += explicit;
        self.density += density;
        self.assembly += assembly;
        self.solve += solve;
        self.correction += correction;
        self.gas_stage += gas_stage;
        self.pressure_stages += pressure_stages;
        self.steps += steps;
        self.cg_iterations += cg_iterations;
    }
}

impl StageTimes {
    pub fn total(&self) -> Duration {
        self.neighbours + self.explicit + self.density + self.pressure_stages + self.correction
    }
}

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    pub dt: f64,
    pub cg_iterations: usize,
    pub cg_residual: f64,
    /// Unknowns of the liquid-stage pressure system.
    pub unknowns: usize,
    /// Iterations and residual of the gas stage (`None` without gas).
    pub gas_cg_iterations: Option<usize>,
    pub gas_cg_residual: Option<f64>,
}

/// The state of a simulation and everything needed to advance it.
pub struct Solver {
    pub particles: Particles,
    /// Simulated time \[s\].
    pub time: f64,
    /// Steps taken so far.
    pub step: u64,
    pub settings: SolverSettings,
    pub physics: Physics,
    /// Coupling model and reacting-gas thresholds; changes take effect at the
    /// next step.
    pub two_phase: TwoPhaseSettings,
    pub liquid: FluidProperties,
    /// Gravitational acceleration \[m/s²\].
    pub gravity: Vec2,
    /// Particle spacing l0 \[m\].
    pub spacing: f64,
    pub domain: Aabb,
    pub kernels: Kernels,
    pub neighbours: NeighbourList,
    /// The gas phase; `None` when the scene has no gas particles, so a
    /// single-phase scene runs none of the two-phase passes.
    pub gas: Option<GasPhase>,
    /// Number density at `r*` of the current step as the liquid stage sees
    /// it (non-reacting gas left out; 0 for dummies).
    pub number_density: Vec<f64>,
    /// Neighbours within the density radius at `r*` (step-function weight).
    pub neighbour_count: Vec<u32>,
    pub pressure_system: PressureSystem,
    /// Walls the scene moves (the wave paddle); empty for fixed walls, and
    /// then no pass runs for them.
    pub moving_walls: MovingWalls,
    /// Report of the last step, `None` before the first.
    pub last_report: Option<StepReport>,
    pub times: StageTimes,
    scratch: Vec<Vec2>,
    pressure_floor: Vec<f64>,
    /// Working space of surface tension (empty until it first runs).
    surface: surface_tension::Scratch,
    renumbering: renumber::Renumbering,
}

impl Solver {
    /// A solver at t = 0 for a scene, as laid out: not settled (a run starts
    /// from [`Solver::start`], which settles a scene that asks for it).
    pub fn from_scene(scene: &Scene) -> Result<Solver, SceneError> {
        let mut particles = scene.build_particles()?;
        let moving_walls = scene
            .moving_walls(&particles)
            .expect("a scene's own layout fits its moving walls");
        moving_walls.place(&mut particles, 0.0);
        let mut solver = Solver::new(
            particles,
            scene.spacing,
            scene.domain,
            scene.gravity,
            scene.liquid,
            scene.physics.clone(),
            scene.solver.clone(),
        )
        .with_two_phase(scene.two_phase.clone())
        .with_gas(scene.gas.clone());
        solver.moving_walls = moving_walls;
        Ok(solver)
    }

    /// The same solver with gas properties; builds the gas phase if there
    /// are gas particles.
    pub fn with_gas(mut self, gas: crate::solver::settings::GasSettings) -> Solver {
        self.gas = (self.particles.count(Kind::Gas) > 0)
            .then(|| GasPhase::new(gas, self.particles.len(), &self.kernels, self.spacing));
        self
    }

    /// The same solver with other two-phase settings.
    pub fn with_two_phase(mut self, two_phase: TwoPhaseSettings) -> Solver {
        self.two_phase = two_phase;
        self
    }

    pub fn new(
        particles: Particles,
        spacing: f64,
        domain: Aabb,
        gravity: Vec2,
        liquid: FluidProperties,
        physics: Physics,
        settings: SolverSettings,
    ) -> Solver {
        let n = particles.len();
        let kernels = Kernels::new(spacing, settings.re_density, settings.re_laplacian);
        Solver {
            particles,
            time: 0.0,
            step: 0,
            settings,
            physics,
            two_phase: TwoPhaseSettings::default(),
            liquid,
            gravity,
            spacing,
            domain,
            kernels,
            neighbours: NeighbourList::new(),
            gas: None,
            number_density: vec![0.0; n],
            neighbour_count: vec![0; n],
            pressure_system: PressureSystem::new(n),
            moving_walls: MovingWalls::default(),
            last_report: None,
            times: StageTimes::default(),
            scratch: vec![Vec2::zeros(); n],
            pressure_floor: vec![0.0; n],
            surface: surface_tension::Scratch::default(),
            renumbering: renumber::Renumbering::default(),
        }
    }

    /// Largest fluid speed \[m/s\].
    pub fn max_speed(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .into_par_iter()
            .filter(|&i| p.kind[i].is_fluid())
            .map(|i| p.velocity[i].norm())
            .reduce(|| 0.0, f64::max)
    }

    /// The time step the next step will take: the Courant condition on the
    /// current largest speed, the viscous diffusion limit and, with surface
    /// tension, the capillary-wave limit, capped by `dt_max`.
    pub fn next_time_step(&self) -> f64 {
        let l0 = self.spacing;
        let mut dt = self.settings.dt_max;
        let u = self.max_speed();
        if u > 0.0 {
            dt = dt.min(self.settings.courant * l0 / u);
        }
        let nu = self.liquid.kinematic_viscosity().max(
            self.gas
                .as_ref()
                .map_or(0.0, |g| g.settings.viscosity / g.settings.density),
        );
        if self.physics.viscosity && nu > 0.0 {
            dt = dt.min(0.2 * l0 * l0 / nu);
        }
        if let Some(limit) = self.capillary_time_step() {
            dt = dt.min(limit);
        }
        dt
    }

    /// What sets [`Solver::next_time_step`] (for the message of a step too
    /// short to run).
    pub fn time_step_limit(&self) -> TimeStepLimit {
        let dt = self.next_time_step();
        let u = self.max_speed();
        if u > 0.0 && self.settings.courant * self.spacing / u <= dt {
            return TimeStepLimit::Courant { speed: u };
        }
        if self.capillary_time_step().is_some_and(|c| c <= dt) {
            return TimeStepLimit::Capillary;
        }
        if dt < self.settings.dt_max {
            let gas_nu = self
                .gas
                .as_ref()
                .map_or(0.0, |g| g.settings.viscosity / g.settings.density);
            return TimeStepLimit::Viscous {
                gas: gas_nu > self.liquid.kinematic_viscosity(),
            };
        }
        TimeStepLimit::DtMax
    }

    /// Brackbill et al. (1992): a capillary wave of the shortest resolved
    /// length must not cross a spacing in one step, `Δt ≤ √(ρ̄ l0³ / (2π σ))`
    /// with `ρ̄` the mean density of the two sides (gas, or none). `None`
    /// without surface tension.
    pub fn capillary_time_step(&self) -> Option<f64> {
        let sigma = self.physics.surface_tension;
        if sigma <= 0.0 {
            return None;
        }
        let outside = self.gas.as_ref().map_or(0.0, |g| g.settings.density);
        let mean_density = 0.5 * (self.liquid.density + outside);
        Some((mean_density * self.spacing.powi(3) / (2.0 * std::f64::consts::PI * sigma)).sqrt())
    }

    /// Advances the state by one time step.
    pub fn step(&mut self) -> Result<StepReport, SolverError> {
        self.step_at_most(f64::INFINITY)
    }

    /// Advances by one time step no longer than `limit` \[s\] (to land on an
    /// end time). Only the Courant step is checked against `dt_min`.
    ///
    /// A remaining time between one and two steps is split in halves, so the
    /// landing step is never a sliver: the pressure scales as `1/Δt²` and its
    /// velocity correction as `1/Δt`, so a step of a few microseconds kicks
    /// the particles hard.
    pub fn step_at_most(&mut self, limit: f64) -> Result<StepReport, SolverError> {
        let courant_dt = self.next_time_step();
        let dt = if limit > courant_dt && limit < 2.0 * courant_dt {
            0.5 * limit
        } else {
            courant_dt.min(limit)
        };
        if courant_dt < self.settings.dt_min {
            return Err(SolverError::TimeStepTooSmall {
                dt: courant_dt,
                dt_min: self.settings.dt_min,
                step: self.step,
                time: self.time,
            });
        }

        let t = Instant::now();
        let surface_tension = self.physics.surface_tension > 0.0;
        // The search reaches every radius a pass uses; the near sub-list the
        // number-density radius, which most passes stop at.
        let mut reach = self.settings.re_laplacian.max(self.settings.re_density);
        if surface_tension {
            reach = reach.max(self.physics.surface_tension_radius);
        }
        let skin = search_skin_l0(self.settings.courant);
        let radius = (reach + skin) * self.spacing;
        let near_radius = (self.settings.re_density + skin) * self.spacing;
        if renumber::due(self) {
            // Only the list's cell order is used, so no near list yet.
            self.neighbours.build(&self.particles.position, radius);
            let list = std::mem::take(&mut self.neighbours);
            renumber::by_cell(self, &list);
            self.neighbours = list;
        }
        self.neighbours
            .build_with_near(&self.particles.position, radius, near_radius);
        let t = self.lap(t, |s| &mut s.neighbours);

        if surface_tension {
            surface_tension::apply(self, dt);
        }
        explicit::apply(self, dt);
        if self.physics.collision {
            collision::apply(self, dt);
        }
        // Walls go where they will be at the end of the step, so that the
        // number density and the pressure solve see them there.
        if !self.moving_walls.is_empty() {
            self.moving_walls.place(&mut self.particles, self.time + dt);
        }
        let t = self.lap(t, |s| &mut s.explicit);

        if let Some(gas) = self.gas.as_mut() {
            let rule = ReactingGasRule {
                beta_at: self.two_phase.beta_at,
                n0_a2: self.two_phase.n0_a2,
                n0_a2_held: self.two_phase.n0_a2_held(),
                n0: self.kernels.density.n0,
                re: self.kernels.density.re,
            };
            if self.two_phase.coupling == settings::Coupling::Improved {
                gas.mark_reacting(&rule, &self.particles, &self.neighbours);
            } else {
                gas.reacting.iter_mut().for_each(|r| *r = false);
            }
        }
        density::number_density(self);
        density::free_surface(self);
        let t = self.lap(t, |s| &mut s.density);

        let (liquid, gas_outcome) = self.pressure_stages(dt);
        let t = self.lap(t, |s| &mut s.pressure_stages);
        let (unknowns, outcome) = liquid;
        if !outcome.converged {
            return Err(self.not_converged(outcome, "liquid"));
        }
        if let Some(o) = gas_outcome
            && !o.converged
        {
            return Err(self.not_converged(o, "gas"));
        }

        gradient::liquid_correction(self, dt);
        if let Some(gas) = &self.gas {
            gas.gas_correction(
                &self.particles,
                &self.neighbours,
                &self.kernels,
                dt,
                (self.two_phase.reacting_motion == settings::ReactingMotion::LiquidStage)
                    .then_some(self.liquid.density),
                &mut self.scratch,
            );
        }
        gradient::apply_correction(self, dt);
        if smoothing::is_on(self) {
            smoothing::apply(self);
        }
        self.lap(t, |s| &mut s.correction);

        self.time += dt;
        self.step += 1;
        self.times.steps += 1;
        self.times.cg_iterations += outcome.iterations as u64;
        self.check_state()?;
        let report = StepReport {
            dt,
            cg_iterations: outcome.iterations,
            cg_residual: outcome.residual,
            unknowns,
            gas_cg_iterations: gas_outcome.map(|o| o.iterations),
            gas_cg_residual: gas_outcome.map(|o| o.residual),
        };
        self.last_report = Some(report);
        Ok(report)
    }

    /// The pressure of both stages (method.md §4): the liquid stage's
    /// assembly and solve, and the gas stage. Neither reads what the other
    /// computes this step (the gas stage sees liquid as walls by position;
    /// the liquid stage's Dirichlet values were set with the free surface),
    /// so with a gas phase they run at once, on two threads when there are
    /// two, and the stage times of [`StageTimes`] overlap. Returns the
    /// liquid system's unknowns and outcome, and the gas stage's outcome.
    fn pressure_stages(&mut self, dt: f64) -> ((usize, CgOutcome), Option<CgOutcome>) {
        let mut pressure = std::mem::take(&mut self.particles.pressure);
        let (particles, neighbours, kernels) = (&self.particles, &self.neighbours, &self.kernels);
        let (settings, domain, density) = (&self.settings, &self.domain, self.liquid.density);
        let system = &mut self.pressure_system;
        let mut liquid_stage = || {
            let start = Instant::now();
            let unknowns = system.assemble(
                particles,
                neighbours,
                &self.number_density,
                kernels,
                density,
                dt,
                settings,
            );
            let assembled = Instant::now();
            let outcome = system.solve(&mut pressure, settings);
            ((unknowns, outcome), assembled - start, assembled.elapsed())
        };
        let (liquid, gas) = match self.gas.as_mut() {
            None => (liquid_stage(), None),
            Some(gas) => {
                let gas_stage = || {
                    let start = Instant::now();
                    let o =
                        gas.solve_gas_stage(particles, neighbours, kernels, dt, settings, domain);
                    (o, start.elapsed())
                };
                let (liquid, gas) = rayon::join(liquid_stage, gas_stage);
                (liquid, Some(gas))
            }
        };
        self.particles.pressure = pressure;
        let (result, assembly, solve) = liquid;
        self.times.assembly += assembly;
        self.times.solve += solve;
        if let Some((_, time)) = gas {
            self.times.gas_stage += time;
        }
        (result, gas.map(|(o, _)| o))
    }

    fn not_converged(
        &self,
        outcome: crate::pressure::pcg::CgOutcome,
        stage: &'static str,
    ) -> SolverError {
        SolverError::PressureNotConverged {
            stage,
            iterations: outcome.iterations,
            residual: outcome.residual,
            step: self.step,
            time: self.time,
        }
    }

    fn lap(
        &mut self,
        since: Instant,
        stage: impl FnOnce(&mut StageTimes) -> &mut Duration,
    ) -> Instant {
        let now = Instant::now();
        *stage(&mut self.times) += now - since;
        now
    }

    /// A diverged state ends the run: non-finite values or particles outside the
    /// domain box (widened by `domain_margin`).
    fn check_state(&self) -> Result<(), SolverError> {
        let p = &self.particles;
        let margin = self.settings.domain_margin * self.spacing;
        let (lo, hi) = (self.domain.min, self.domain.max);
        let bad = (0..p.len()).into_par_iter().find_first(|&i| {
            let r = p.position[i];
            let finite =
                r.x.is_finite() && r.y.is_finite() && p.velocity[i].iter().all(|v| v.is_finite());
            let pressure_ok = p.pressure[i].is_finite();
            let inside = r.x >= lo.x - margin
                && r.x <= hi.x + margin
                && r.y >= lo.y - margin
                && r.y <= hi.y + margin;
            !(finite && pressure_ok && inside)
        });
        let Some(i) = bad else { return Ok(()) };
        let r = p.position[i];
        let finite =
            r.x.is_finite() && r.y.is_finite() && p.velocity[i].iter().all(|v| v.is_finite());
        if !finite || !p.pressure[i].is_finite() {
            Err(SolverError::NonFinite {
                id: p.id[i],
                step: self.step,
                time: self.time,
            })
        } else {
            Err(SolverError::LeftDomain {
                id: p.id[i],
                x: r.x,
                y: r.y,
                step: self.step,
                time: self.time,
            })
        }
    }

    /// Total kinetic energy of the fluid per unit depth \[J/m\]: particle mass
    /// is `ρ l0²`.
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        let mass = self.liquid.density * self.spacing * self.spacing;
        crate::parallel::sum(p.len(), |i| {
            if p.kind[i] == Kind::Liquid {
                0.5 * mass * p.velocity[i].norm_squared()
            } else {
                0.0
            }
        })
    }

    /// Number of reacting gas particles in the last step.
    pub fn reacting_count(&self) -> usize {
        self.gas.as_ref().map_or(0, |g| g.reacting_count())
    }

    /// Mean position of the reacting gas \[m\] (entrained air); NaN if none.
    pub fn reacting_centroid(&self) -> Vec2 {
        match &self.gas {
            Some(gas) => self.particles.centroid_of(|i| gas.reacting[i]),
            None => Vec2::repeat(f64::NAN),
        }
    }

    /// Whether particle `i` was reacting gas in the last step.
    pub fn is_reacting(&self, i: usize) -> bool {
        self.gas.as_ref().is_some_and(|g| g.reacting[i])
    }

    /// Largest gas-stage pressure of a gas particle \[Pa\] (0 without gas).
    pub fn max_gas_pressure(&self) -> f64 {
        self.gas
            .as_ref()
            .map_or(0.0, |g| g.max_pressure(&self.particles))
    }

    /// Largest pressure of a fluid particle \[Pa\].
    pub fn max_pressure(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .into_par_iter()
            .filter(|&i| p.kind[i].is_fluid())
            .map(|i| p.pressure[i])
            .reduce(|| 0.0, f64::max)
    }

    /// Applies `update(i, u, r)` to the velocity and position of every fluid
    /// particle, in parallel; walls and dummies keep their prescribed state.
    fn update_fluid(&mut self, update: impl Fn(usize, &mut Vec2, &mut Vec2) + Sync) {
        let p = &mut self.particles;
        p.velocity
            .par_iter_mut()
            .zip(p.position.par_iter_mut())
            .zip(p.kind.par_iter())
            .enumerate()
            .for_each(|(i, ((u, r), kind))| {
                if kind.is_fluid() {
                    update(i, u, r);
                }
            });
    }

    /// Role of each particle in the last pressure solve.
    pub fn pressure_roles(&self) -> &[PressureRole] {
        &self.pressure_system.role
    }
}

/// What sets the time step ([`Solver::time_step_limit`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeStepLimit {
    /// The Courant condition on the fastest fluid particle \[m/s\].
    Courant { speed: f64 },
    /// The capillary limit of the surface tension.
    Capillary,
    /// `0.2 l0² / ν`, of the gas if its ν is the larger.
    Viscous { gas: bool },
    /// `solver.dt_max`.
    DtMax,
}

impl std::fmt::Display for TimeStepLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TimeStepLimit::Courant { speed } => write!(
                f,
                "the Courant condition on the fastest fluid particle, {speed:.3e} m/s (the fluid \
                 regions' velocity, solver.courant)"
            ),
            TimeStepLimit::Capillary => write!(f, "the capillary limit of physics.surface_tension"),
            TimeStepLimit::Viscous { gas } => write!(
                f,
                "the viscous limit, 0.2 l0^2 / nu ({}.viscosity and density)",
                if *gas { "gas" } else { "liquid" }
            ),
            TimeStepLimit::DtMax => write!(f, "solver.dt_max"),
        }
    }
}
