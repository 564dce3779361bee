//! Numerical settings of the solver and the physics switches of a scene.
//!
//! Both tables deserialize straight from a scene file (`[solver]`, `[physics]`);
//! every field has a default, so a scene names only what it changes.
//! Lengths given "in l0" are multiples of the particle spacing.

use serde::Deserialize;

/// `[solver]`: radii, thresholds and the pressure solve.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSettings {
    /// Kernel radius for number density and gradient, in l0.
    pub re_density: f64,
    /// Kernel radius for the Laplacian (viscosity and pressure), in l0.
    pub re_laplacian: f64,
    /// Free-surface threshold: surface if `n* < surface_beta · n0`.
    pub surface_beta: f64,
    /// Second free-surface test (Gotoh et al. 2003b): surface if the neighbour
    /// count within `re_density` is below `surface_count_beta · N0`. 0 disables it.
    pub surface_count_beta: f64,
    /// Relative residual `|r| / |b|` at which conjugate gradients stops.
    pub cg_tolerance: f64,
    /// Iteration limit of conjugate gradients; reaching it is a divergence.
    pub cg_max_iterations: usize,
    /// Preconditioner of conjugate gradients; multigrid unless a scene
    /// names another (README, "Numerical choices").
    pub preconditioner: Preconditioner,
    /// Courant number `C` in `Δt ≤ C l0 / max|u|`.
    pub courant: f64,
    /// Upper bound of the time step \[s\].
    pub dt_max: f64,
    /// A time step smaller than this \[s\] is a divergence.
    pub dt_min: f64,
    /// Source term of the pressure Poisson equation.
    pub source: SourceTerm,
    /// Factor on the density-deviation part of the source: the whole source
    /// for `density` (the textbook code relaxes it to 0.2), the weight γ of
    /// the density part for `mixed` (Tanaka & Masunaga suggest 0.01–0.05).
    pub source_relaxation: f64,
    /// Artificial compressibility α \[1/Pa\]: adds `α ρ / Δt²` to each diagonal
    /// entry of the pressure matrix (keeps it definite without the flood fill).
    pub compressibility: f64,
    /// Pairs closer than this, in l0, are pushed apart by the collision guard.
    pub collision_distance: f64,
    /// Restitution coefficient of the collision guard.
    pub restitution: f64,
    /// Set negative pressures to zero after each solve.
    pub clamp_negative_pressure: bool,
    /// Reference pressure in the gradient.
    pub gradient: GradientForm,
    /// Shortest pair distance the liquid stage's pressure gradient sees, in
    /// l0: a pair closer than this contributes as if it were this far apart
    /// (in the same direction). The kernel's `w(r) / r²` grows as `1/r³`, so
    /// without it a pair the step has brought nearly together (a reacting
    /// gas particle 0.08 l0 from a liquid one on the breaking wave's run-up)
    /// is thrown apart at tens of m/s. The gas stage keeps the seed's
    /// gradient: bounded there too, the gas of a trapped pocket clumps and
    /// opens a free surface inside it. 0 is the seed's gradient.
    pub gradient_min_distance: f64,
    /// Shortest pair distance the liquid stage's number density sees, in
    /// l0: a pair closer than this adds the weight it would have at this
    /// distance. `w(r) = re/r − 1` is singular at r = 0, so without it a
    /// reacting gas particle 0.08 l0 from a liquid one makes a number
    /// density near 4.7 n0 and a pressure that throws the pair apart at
    /// about 20 m/s even through the bounded gradient. The gas stage and the
    /// reacting-gas thresholds keep the seed's weight. 0 (the default) is
    /// the seed's; no scene sets it yet (README, "Stability", for why).
    pub density_min_distance: f64,
    /// Velocity smoothing ε of the liquid (XSPH, Monaghan 1989) applied
    /// after each step: `u_i += ε Σ_j (u_j − u_i) w_ij / n0` over liquid
    /// neighbours within the density radius. 0 turns it off. See the README
    /// for why it is on by default, and why the breaking wave turns it off.
    pub velocity_smoothing: f64,
    /// The same smoothing for gas particles, over gas neighbours. Separate
    /// from the liquid's because a scene may leave its liquid unsmoothed
    /// (the breaking wave) while its light, lightly constrained gas still
    /// needs it.
    pub gas_velocity_smoothing: f64,
    /// Particles farther than this from the domain box, in l0, end the run.
    pub domain_margin: f64,
    /// Steps between renumberings of the particles in cell order (from the
    /// first step on), which keeps neighbours in space close in memory; 0
    /// (the default) never renumbers. Particle `id`s stay with the
    /// particles. Off by default because at the sizes measured it gains
    /// little and changes the rounding of every result (README, "Particle
    /// order").
    pub reorder_interval: u64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            re_density: 2.1,
            re_laplacian: 4.0,
            surface_beta: 0.97,
            surface_count_beta: 0.0,
            cg_tolerance: 1e-8,
            cg_max_iterations: 2000,
            preconditioner: Preconditioner::Multigrid,
            courant: 0.2,
            dt_max: 5e-4,
            dt_min: 1e-8,
            source: SourceTerm::Density,
            source_relaxation: 0.2,
            compressibility: 0.0,
            collision_distance: 0.5,
            restitution: 0.2,
            clamp_negative_pressure: true,
            gradient: GradientForm::MinNeighbour,
            gradient_min_distance: 0.5,
            density_min_distance: 0.0,
            velocity_smoothing: 0.3,
            gas_velocity_smoothing: 0.3,
            domain_margin: 0.0,
            reorder_interval: 0,
        }
    }
}

/// Preconditioner of the conjugate-gradient pressure solve.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Preconditioner {
    /// Diagonal scaling: cheap, parallel, many iterations.
    Jacobi,
    /// Incomplete Cholesky IC(0): fewer iterations, sequential triangular solves.
    IncompleteCholesky,
    /// IC(0) after a reordering that lets it run in parallel: the rows are
    /// cut into parts of consecutive rows, the rows coupled to a later part
    /// (the separator) are ordered last, and the rest of each part is a
    /// block factored and solved independently of the others.
    ParallelIncompleteCholesky,
    /// One V-cycle of smoothed-aggregation algebraic multigrid
    /// ([`crate::pressure::amg`]): an iteration count that hardly grows
    /// with resolution, at a higher cost per iteration.
    Multigrid,
}

/// The right-hand side of the pressure Poisson equation.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SourceTerm {
    /// `γ (ρ/Δt²)(n* − n0)/n0`: the number-density deviation
    /// (Koshizuka & Oka 1996; the seed's baseline).
    Density,
    /// `−(ρ/Δt) ∇·u* + γ (ρ/Δt²)(n* − n0)/n0`: velocity divergence plus a
    /// small density correction (Tanaka & Masunaga 2010), which removes most
    /// of the pressure noise of the density form and its growth as Δt shrinks.
    Mixed,
}

/// The reference pressure `p̂_i` of the MPS gradient (method.md §2).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum GradientForm {
    /// `p̂_i = min_j p_j` over the neighbours and `i` itself: purely repulsive,
    /// stable (Koshizuka & Oka 1996).
    MinNeighbour,
    /// `p̂_i = p_i` (the seed's eq. 7).
    Own,
}

/// `[physics]`: which terms of the momentum equation a scene turns on.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Physics {
    /// Viscous term `ν ∇²u`.
    pub viscosity: bool,
    /// Collision guard against particle clumping.
    pub collision: bool,
    /// Surface tension coefficient σ \[N/m\] of the liquid; 0 turns surface
    /// tension off (water against air: 0.0728).
    pub surface_tension: f64,
    /// Radius `r_st` of the curvature estimate (and of the normal), in l0.
    pub surface_tension_radius: f64,
    /// How the curvature and the force of surface tension are computed.
    pub surface_tension_model: SurfaceTensionModel,
}

/// The surface tension model (`[physics] surface_tension_model`); the
/// module `solver::surface_tension` states both in full.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceTensionModel {
    /// Curvature from the change of the outward normal between surface
    /// particles; force: the Laplace-pressure jump, written with the
    /// pressure gradient's operator across the surface layers.
    Normals,
    /// Nomura et al. (2001): curvature from the liquid count within `r_st`,
    /// force `σ κ / l0` on the surface particles.
    Count,
}

impl Default for Physics {
    fn default() -> Self {
        Physics {
            viscosity: true,
            collision: true,
            surface_tension: 0.0,
            surface_tension_radius: 4.1,
            surface_tension_model: SurfaceTensionModel::Normals,
        }
    }
}

impl Physics {
    /// Checks ranges; on failure returns the offending field name and why.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(self.surface_tension.is_finite() && self.surface_tension >= 0.0) {
            return Err((
                "surface_tension",
                format!(
                    "must be zero (off) or a positive coefficient in N/m, got {}",
                    self.surface_tension
                ),
            ));
        }
        if !(self.surface_tension_radius.is_finite()
            && self.surface_tension_radius >= 2.0
            && self.surface_tension_radius <= 8.0)
        {
            return Err((
                "surface_tension_radius",
                format!(
                    "must lie in [2, 8] l0 (a few spacings), got {}",
                    self.surface_tension_radius
                ),
            ));
        }
        Ok(())
    }
}

/// How gas and liquid are coupled (`[two_phase] coupling`).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// The seed's improved model: gas surrounded by liquid becomes reacting
    /// gas and joins the liquid pressure solve (method.md §4).
    Improved,
    /// Koshizuka et al. (1999): no reacting gas, the liquid sees all gas as a
    /// free surface.
    Koshizuka1999,
}

impl Coupling {
    pub fn name(self) -> &'static str {
        match self {
            Coupling::Improved => "improved",
            Coupling::Koshizuka1999 => "koshizuka1999",
        }
    }
}

/// `[two_phase]`: the gas–liquid coupling and the reacting-gas thresholds
/// (the seed's eqs. 13–17). Without gas particles none of it runs.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct TwoPhaseSettings {
    pub coupling: Coupling,
    /// Density threshold β_at: a gas particle whose standard-weight liquid
    /// number density exceeds `β_at · n0` is reacting gas. Lies in (0, 1].
    pub beta_at: f64,
    /// Count threshold n0^a2: a gas particle with at least this many liquid
    /// neighbours (step weight within the density radius) is reacting gas. ≥ 1.
    pub n0_a2: f64,
    /// **\[choice\]** beyond the seed: the count threshold that keeps a gas
    /// particle reacting if it reacted at the previous step (a hold against
    /// flicker at the thresholds). 0 (the default) is no hold, the seed's
    /// rule; otherwise at least 1, and taken as `n0_a2` where it exceeds it.
    pub reacting_hold: f64,
    /// Which pressure moves reacting gas.
    pub reacting_motion: ReactingMotion,
    /// **\[choice\]** beyond the seed (improved coupling only): a free-surface
    /// liquid particle bordering a sealed gas body (a trapped pocket or a
    /// bubble: gas with no path to the gas free surface) takes the body's
    /// mean gas-stage pressure of the previous step as its Dirichlet value,
    /// instead of 0. Without it the liquid feels only reacting gas, and a
    /// pocket wider than the reacting band at its rim is squeezed shut.
    pub sealed_gas_pressure: bool,
}

/// How reacting gas moves (`[two_phase] reacting_motion`).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ReactingMotion {
    /// With the gas stage, like all gas (the seed's eq. 6). Nothing carries
    /// the liquid's pressure to the gas, so bubbles do not rise.
    GasStage,
    /// **\[choice\]** With the liquid stage it takes part in: liquid inertia,
    /// gas weight. The liquid's pressure gradient then lifts it with about
    /// `g`, the start of a 2D bubble's rise (added mass = displaced mass).
    LiquidStage,
}

impl Default for TwoPhaseSettings {
    fn default() -> Self {
        TwoPhaseSettings {
            coupling: Coupling::Improved,
            beta_at: 0.85,
            n0_a2: 10.0,
            reacting_hold: 0.0,
            reacting_motion: ReactingMotion::LiquidStage,
            sealed_gas_pressure: true,
        }
    }
}

impl TwoPhaseSettings {
    /// Smallest and largest accepted β_at (the lower end is open).
    pub const BETA_AT_RANGE: (f64, f64) = (0.0, 1.0);
    /// Smallest accepted n0^a2.
    pub const N0_A2_MIN: f64 = 1.0;

    /// Checks ranges; on failure returns the offending field name and why.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let (lo, hi) = Self::BETA_AT_RANGE;
        if !(self.beta_at > lo && self.beta_at <= hi) {
            return Err((
                "beta_at",
                format!("must lie in (0, 1], got {}", self.beta_at),
            ));
        }
        if !(self.n0_a2.is_finite() && self.n0_a2 >= Self::N0_A2_MIN) {
            return Err((
                "n0_a2",
                format!("must be a number of at least 1, got {}", self.n0_a2),
            ));
        }
        if !(self.reacting_hold == 0.0
            || (self.reacting_hold.is_finite() && self.reacting_hold >= Self::N0_A2_MIN))
        {
            return Err((
                "reacting_hold",
                format!(
                    "must be 0 (no hold) or a number of at least 1, got {}",
                    self.reacting_hold
                ),
            ));
        }
        Ok(())
    }

    /// The count threshold for gas that reacted at the previous step.
    pub fn n0_a2_held(&self) -> f64 {
        if self.reacting_hold == 0.0 {
            self.n0_a2
        } else {
            self.reacting_hold.min(self.n0_a2)
        }
    }
}

/// How the gas density responds to pressure (`[gas] law`), method.md §4.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum GasLaw {
    /// `p V = const`: `∂ρ/∂p = ρ / p_abs`.
    Isothermal,
    /// `p V^γ = const`: `∂ρ/∂p = ρ / (γ p_abs)`.
    Adiabatic,
    /// `∂ρ/∂p = 0`; a gas pocket with no free surface then has no unique
    /// pressure and is grounded to 0 like an isolated liquid group.
    Incompressible,
}

/// `[gas]`: the gas phase. Only scenes with gas particles use it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GasSettings {
    /// Density ρ_g \[kg/m³\].
    pub density: f64,
    /// Dynamic viscosity μ_g \[Pa·s\].
    pub viscosity: f64,
    pub law: GasLaw,
    /// Ratio of specific heats γ for the adiabatic law.
    pub gamma: f64,
    /// Absolute pressure of the atmosphere \[Pa\]: pressures in `mps` are
    /// relative to it, and the gas laws need the absolute value.
    pub atmospheric_pressure: f64,
    /// **\[choice\]** Free-surface threshold of the gas stage: a gas (or
    /// near-gas liquid or wall) particle is on the edge of the modelled gas,
    /// at atmospheric pressure, if its number density over every neighbour
    /// is below `surface_beta · n0`. Lower than the liquid's β (0.97): a
    /// light gas opens small gaps inside a pocket, and a gap read as free
    /// surface would vent a sealed pocket to the atmosphere. In (0, 1).
    pub surface_beta: f64,
    /// Whether a void inside the gas (empty space not connected to the edge
    /// of the domain) is free surface too. `true` (the default) is the
    /// seed's rule: a void is at atmospheric pressure, so nothing pulls the
    /// gas back into it and a drop's wake stays empty. `false` (experimental)
    /// takes only empty space reached from the domain's edge as atmosphere;
    /// the gas then refills voids, but violently (see the README).
    pub voids_are_free_surface: bool,
}

impl Default for GasSettings {
    fn default() -> Self {
        GasSettings {
            density: 1.25,
            viscosity: 1.8e-5,
            law: GasLaw::Isothermal,
            gamma: 1.4,
            atmospheric_pressure: 101_325.0,
            surface_beta: 0.8,
            voids_are_free_surface: true,
        }
    }
}

/// Largest density of either phase \[kg/m³\]: far past any liquid's
/// (mercury 13,534), so a larger value is a unit mistake (1e308 overflowed
/// the first pressure solve).
pub const MAX_DENSITY: f64 = 1e5;

/// Largest accepted artificial compressibility α \[1/Pa\]: with α =
/// 1/(ρ c²), water (ρ = 1000 kg/m³) would have a sound speed of 1 m/s,
/// slower than the flows these scenes model. Above it the α ρ/Δt² term
/// swamps the Laplacian and the pressure no longer holds the volume: a
/// unit mistake, not a setting.
pub const MAX_COMPRESSIBILITY: f64 = 1e-3;

impl GasSettings {
    /// Checks ranges; on failure returns the offending field name and why.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((name, format!("must be a positive number, got {v}")))
            }
        };
        positive("density", self.density)?;
        if self.density > MAX_DENSITY {
            return Err((
                "density",
                format!(
                    "must be at most {:e} kg/m^3, got {:e} kg/m^3; check the units",
                    MAX_DENSITY, self.density
                ),
            ));
        }
        if !(self.surface_beta > 0.0 && self.surface_beta < 1.0) {
            return Err((
                "surface_beta",
                format!("must lie in (0, 1), got {}", self.surface_beta),
            ));
        }
        if !(self.viscosity.is_finite() && self.viscosity >= 0.0) {
            return Err((
                "viscosity",
                format!("must be zero or positive (Pa.s), got {}", self.viscosity),
            ));
        }
        if !(self.gamma.is_finite() && self.gamma >= 1.0) {
            return Err(("gamma", format!("must be at least 1, got {}", self.gamma)));
        }
        positive("atmospheric_pressure", self.atmospheric_pressure)
    }
}

/// Largest kernel radius accepted \[l0\].
pub const MAX_KERNEL_RADIUS: f64 = 10.0;

impl SolverSettings {
    /// The free-surface test: `n < β n0`, or (when `surface_count_beta > 0`)
    /// fewer neighbours than `β_N N0`; `lattice` is the density kernel's.
    pub fn on_free_surface(
        &self,
        n: f64,
        count: u32,
        lattice: &crate::kernel::LatticeSums,
    ) -> bool {
        n < self.surface_beta * lattice.n0
            || (count as f64) < self.surface_count_beta * lattice.count0 as f64
    }

    /// Checks ranges; on failure returns the offending field name and why.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        fn positive(name: &'static str, v: f64) -> Result<(), (&'static str, String)> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((name, format!("must be a positive number, got {v}")))
            }
        }
        for (field, v) in [
            ("re_density", self.re_density),
            ("re_laplacian", self.re_laplacian),
        ] {
            positive(field, v)?;
            if v <= 1.0 {
                return Err((
                    field,
                    "a kernel radius must exceed one spacing (1.0 l0)".into(),
                ));
            }
            if v > MAX_KERNEL_RADIUS {
                return Err((
                    field,
                    format!(
                        "must not exceed {MAX_KERNEL_RADIUS} l0, got {v}: MPS radii are 2-5 l0, \
                         and the work per particle grows with the radius squared (some 300 \
                         neighbours at 10 l0)"
                    ),
                ));
            }
        }
        if !(self.surface_beta > 0.0 && self.surface_beta < 1.0) {
            return Err((
                "surface_beta",
                format!("must lie in (0, 1), got {}", self.surface_beta),
            ));
        }
        if !(0.0..1.0).contains(&self.surface_count_beta) {
            return Err((
                "surface_count_beta",
                format!("must lie in [0, 1), got {}", self.surface_count_beta),
            ));
        }
        positive("cg_tolerance", self.cg_tolerance)?;
        if self.cg_tolerance >= 1.0 {
            // A relative residual of 1 is met by the starting guess: the
            // solve would return at once and leave the pressure as it was.
            return Err((
                "cg_tolerance",
                format!(
                    "must lie in (0, 1), got {}: at 1 or more a zero pressure already meets \
                     it, and the solve may stop before its first iteration",
                    self.cg_tolerance
                ),
            ));
        }
        if self.cg_max_iterations == 0 {
            return Err(("cg_max_iterations", "must be at least 1".into()));
        }
        positive("courant", self.courant)?;
        if self.courant > 1.0 {
            return Err((
                "courant",
                format!("must not exceed 1, got {}", self.courant),
            ));
        }
        positive("dt_max", self.dt_max)?;
        positive("dt_min", self.dt_min)?;
        if self.dt_min >= self.dt_max {
            return Err(("dt_min", "must be smaller than dt_max".into()));
        }
        positive("source_relaxation", self.source_relaxation)?;
        if self.source_relaxation > 1.0 {
            // Above 1 each step would more than undo the density deviation.
            return Err((
                "source_relaxation",
                format!("must lie in (0, 1], got {}", self.source_relaxation),
            ));
        }
        if !(self.compressibility >= 0.0 && self.compressibility.is_finite()) {
            return Err(("compressibility", "must be zero or positive".into()));
        }
        if self.compressibility > MAX_COMPRESSIBILITY {
            return Err((
                "compressibility",
                format!(
                    "must be at most {MAX_COMPRESSIBILITY:e} 1/Pa, got {:e}: it is 1/(rho c^2), \
                     and {MAX_COMPRESSIBILITY:e} already gives water a sound speed c of 1 m/s, \
                     slower than the flow (water's own is about 4.6e-10 1/Pa)",
                    self.compressibility
                ),
            ));
        }
        if !(self.collision_distance >= 0.0 && self.collision_distance < 1.0) {
            return Err(("collision_distance", "must lie in [0, 1) l0".into()));
        }
        if !(self.gradient_min_distance >= 0.0 && self.gradient_min_distance < 1.0) {
            return Err(("gradient_min_distance", "must lie in [0, 1) l0".into()));
        }
        if !(self.density_min_distance >= 0.0 && self.density_min_distance < 1.0) {
            return Err(("density_min_distance", "must lie in [0, 1) l0".into()));
        }
        if !(0.0..=1.0).contains(&self.restitution) {
            return Err(("restitution", "must lie in [0, 1]".into()));
        }
        if !(0.0..=1.0).contains(&self.velocity_smoothing) {
            return Err(("velocity_smoothing", "must lie in [0, 1]".into()));
        }
        if !(0.0..=1.0).contains(&self.gas_velocity_smoothing) {
            return Err(("gas_velocity_smoothing", "must lie in [0, 1]".into()));
        }
        if !(self.domain_margin >= 0.0 && self.domain_margin.is_finite()) {
            return Err(("domain_margin", "must be zero or positive".into()));
        }
        Ok(())
    }
}
