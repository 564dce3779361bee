//! The gas–liquid coupling (method.md §4): reacting gas and the gas stage.
//!
//! The liquid stage (stage 1) is the single-phase pressure solve with two
//! changes made by the solver: non-reacting gas is left out, so liquid next to
//! gas is free surface, and reacting gas joins with liquid density. This
//! module holds what only a scene with gas needs: the reacting-gas marks and
//! the gas stage (stage 2), in which gas particles are the unknowns and the
//! liquid and wall particles near gas act as walls of gas density.
//!
//! A scene without gas particles never builds a [`GasPhase`], so none of this
//! runs (and the single-phase step costs what it did).

pub mod open_space;
pub mod reacting;

use crate::kernel::{Kernels, LatticeSums, weight};
use crate::neighbours::NeighbourList;
use crate::parallel::FrontierSearch;
use crate::particles::{Kind, Particles, Vec2};
use crate::pressure::pcg::CgOutcome;
use crate::pressure::{PressureRole, PressureSystem};
use crate::scene::Aabb;
use crate::solver::settings::{GasLaw, GasSettings, SolverSettings};
use open_space::OpenSpace;
use rayon::prelude::*;

/// Kind code of reacting gas in output files (after [`Kind`]'s 0–3).
pub const REACTING_GAS_CODE: i32 = 4;

/// State of the gas phase, reused every step.
#[derive(Clone, Debug)]
pub struct GasPhase {
    pub settings: GasSettings,
    /// Reacting gas of the current step (false for every non-gas particle).
    pub reacting: Vec<bool>,
    reacting_scratch: Vec<bool>,
    /// The previous step's marks, while the rule runs (for the hold).
    reacting_before: Vec<bool>,
    /// Sweeps the reacting-gas rule took to reach its fixed point.
    pub reacting_sweeps: usize,
    /// Gas-stage pressure \[Pa\] of gas particles and of the liquid and wall
    /// particles the gas stage treats as walls; 0 elsewhere.
    pub pressure: Vec<f64>,
    /// Number density at `r*` over every neighbour (gas stage).
    pub number_density: Vec<f64>,
    neighbour_count: Vec<u32>,
    /// Liquid and wall particles within the Laplacian radius of a gas particle.
    near_gas: Vec<bool>,
    pub system: PressureSystem,
    /// Outcome of the last gas-stage solve.
    pub last_solve: Option<CgOutcome>,
    /// Number density of a uniformly compressed lattice, for eq. 12.
    compressed_lattice: CompressedLattice,
    /// Per gas particle, the mean gas-stage pressure \[Pa\] of the sealed gas
    /// body it belongs to (NaN if its body reaches the free surface, and for
    /// every non-gas particle). Set after each gas-stage solve; the next
    /// liquid stage reads it (see [`GasPhase::sealed_pressure_near`]).
    pub sealed_pressure: Vec<f64>,
    bodies: GasBodies,
    open_space: OpenSpace,
    /// l0 \[m\].
    spacing: f64,
}

impl GasPhase {
    pub fn new(settings: GasSettings, n: usize, kernels: &Kernels, spacing: f64) -> Self {
        GasPhase {
            settings,
            reacting: vec![false; n],
            reacting_scratch: vec![false; n],
            reacting_before: vec![false; n],
            reacting_sweeps: 0,
            pressure: vec![0.0; n],
            number_density: vec![0.0; n],
            neighbour_count: vec![0; n],
            near_gas: vec![false; n],
            system: PressureSystem::new(n),
            last_solve: None,
            compressed_lattice: CompressedLattice::new(kernels.density.re / spacing),
            sealed_pressure: vec![f64::NAN; n],
            bodies: GasBodies::default(),
            open_space: OpenSpace::default(),
            spacing,
        }
    }

    /// Marks reacting gas at the current positions (`r*`).
    pub fn mark_reacting(
        &mut self,
        rule: &reacting::ReactingGasRule,
        particles: &Particles,
        neighbours: &NeighbourList,
    ) {
        self.reacting_sweeps = reacting::mark_reacting_gas(
            rule,
            &particles.kind,
            &particles.position,
            neighbours,
            &mut self.reacting,
            &mut self.reacting_before,
            &mut self.reacting_scratch,
        );
    }

    /// Moves the state the next step reads (reacting marks, gas and
    /// sealed-body pressures) to the particles' new indices: `values[k] ←
    /// values[order[k]]`.
    pub(crate) fn renumber(&mut self, order: &[u32], spare: &mut crate::solver::renumber::Spare) {
        spare.bool(&mut self.reacting, order);
        spare.f64(&mut self.pressure, order);
        spare.f64(&mut self.sealed_pressure, order);
    }

    /// Number of reacting gas particles.
    pub fn reacting_count(&self) -> usize {
        self.reacting.iter().filter(|&&r| r).count()
    }

    /// Stage 2: assembles and solves the gas pressure, on the number density
    /// [`GasPhase::number_densities`] left in this step's density pass.
    /// Returns the solve's outcome (also kept in `last_solve`).
    #[allow(clippy::too_many_arguments)]
    pub fn solve_gas_stage(
        &mut self,
        particles: &Particles,
        neighbours: &NeighbourList,
        kernels: &Kernels,
        dt: f64,
        settings: &SolverSettings,
        domain: &Aabb,
    ) -> CgOutcome {
        if !self.settings.voids_are_free_surface {
            // Cells of 1.5 l0 hold two particles on average, so the gaps of
            // a disordered fluid seldom leave a cell empty.
            self.open_space
                .update(&particles.position, domain, 1.5 * self.spacing);
        }
        self.classify(particles, kernels, settings);
        self.add_compressibility(particles, kernels, dt, settings);
        self.system.assemble(
            particles,
            neighbours,
            &self.number_density,
            kernels,
            self.settings.density,
            dt,
            settings,
        );
        let re = kernels.density.re;
        let bodies = &mut self.bodies;
        let (outcome, ()) = self
            .system
            .solve_beside(&mut self.pressure, settings, |role| {
                bodies.find_open(particles, neighbours, re, role)
            });
        self.last_solve = Some(outcome);
        if outcome.converged {
            self.bodies.measure_sealed(
                particles,
                neighbours,
                re,
                &self.pressure,
                &mut self.sealed_pressure,
            );
        }
        outcome
    }

    /// The largest sealed-body pressure \[Pa\] among the non-reacting gas
    /// within `re` of particle `i`, if any of it belongs to a sealed body.
    pub fn sealed_pressure_near(
        &self,
        i: usize,
        particles: &Particles,
        neighbours: &NeighbourList,
        re: f64,
    ) -> Option<f64> {
        let (kind, pos) = (&particles.kind, &particles.position);
        neighbours
            .near(i)
            .iter()
            .map(|&j| j as usize)
            .filter(|&j| {
                kind[j] == Kind::Gas
                    && !self.reacting[j]
                    && !self.sealed_pressure[j].is_nan()
                    && (pos[j] - pos[i]).norm_squared() < re * re
            })
            .map(|j| self.sealed_pressure[j])
            .reduce(f64::max)
    }

    /// The number densities at `r*` of both stages, in one pass over the
    /// near neighbours (the stages share it; a liquid or wall particle
    /// first looks through its full list for gas within the Laplacian
    /// radius): into `liquid` and `liquid_count`
    /// the liquid stage's, over every neighbour but non-reacting gas, for
    /// every particle but dummies; into the gas phase's own the gas
    /// stage's, over every neighbour, for gas particles and for the liquid
    /// and wall particles within the Laplacian radius of gas (0 elsewhere).
    /// Each sum adds its terms in neighbour order, as a pass of its own
    /// would. The liquid stage takes no pair closer than `liquid_min_r`
    /// \[m\] ([`crate::kernel::bounded_weight`]); the gas stage's sum is
    /// the seed's.
    pub fn number_densities(
        &mut self,
        particles: &Particles,
        neighbours: &NeighbourList,
        kernels: &Kernels,
        liquid_min_r: f64,
        liquid: &mut [f64],
        liquid_count: &mut [u32],
    ) {
        let (kind, pos) = (&particles.kind, &particles.position);
        let (re, re_lap) = (kernels.density.re, kernels.laplacian.re);
        // The liquid stage's weight of a pair closer than the bound (the
        // seed's `w` for every other pair, so nothing is computed twice).
        let w_at_bound = weight(liquid_min_r, re);
        let kernel = kernels.density;
        let reacting = &self.reacting;
        liquid
            .par_iter_mut()
            .zip(liquid_count.par_iter_mut())
            .zip(self.number_density.par_iter_mut())
            .zip(self.neighbour_count.par_iter_mut())
            .zip(self.near_gas.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((((n_liquid, c_liquid), n_gas), c_gas), near))| {
                (*n_liquid, *c_liquid, *n_gas, *c_gas, *near) = (0.0, 0, 0.0, 0, false);
                if kind[i] == Kind::Dummy {
                    return;
                }
                let ri = pos[i];
                if matches!(kind[i], Kind::Liquid | Kind::Wall) {
                    *near = neighbours.of(i).iter().any(|&j| {
                        let j = j as usize;
                        kind[j] == Kind::Gas && (pos[j] - ri).norm_squared() < re_lap * re_lap
                    });
                }
                // The sums need only the near list (the density radius),
                // which keeps the full list's order: the same terms, added
                // in the same order, without a square root for every pair
                // out to the Laplacian radius.
                for &j in neighbours.near(i) {
                    let j = j as usize;
                    let r2 = (pos[j] - ri).norm_squared();
                    if kernel.has_weight(r2) {
                        let r = r2.sqrt();
                        let w = weight(r, re);
                        *n_gas += w;
                        *c_gas += 1;
                        if kind[j] != Kind::Gas || reacting[j] {
                            *n_liquid += if r < liquid_min_r { w_at_bound } else { w };
                            *c_liquid += 1;
                        }
                    }
                }
                if kind[i] != Kind::Gas && !*near {
                    (*n_gas, *c_gas) = (0.0, 0);
                }
            });
    }

    /// Roles of the gas stage: gas and near-gas liquid and wall particles are
    /// unknowns unless on the free surface (the outer edge of the modelled
    /// gas, at atmospheric pressure); everything else is left out.
    fn classify(&mut self, particles: &Particles, kernels: &Kernels, settings: &SolverSettings) {
        let kind = &particles.kind;
        let gas_surface = SolverSettings {
            surface_beta: self.settings.surface_beta,
            ..*settings
        };
        let lattice = &kernels.density;
        let (n, count, near) = (&self.number_density, &self.neighbour_count, &self.near_gas);
        let (open, any_void) = (&self.open_space, self.settings.voids_are_free_surface);
        let (pos, re) = (&particles.position, lattice.re);
        self.system.set_roles(|i| {
            if kind[i] != Kind::Gas && !near[i] {
                PressureRole::Excluded
            } else if gas_surface.on_free_surface(n[i], count[i], lattice)
                && (any_void || open.is_open_near(pos[i], re))
            {
                PressureRole::Surface
            } else {
                PressureRole::Unknown
            }
        });
    }

    /// Eq. 12: the reference number density of a gas particle follows its
    /// pressure, `n0c(p)`. Linearised about the previous pressure `p'`,
    /// `n0c(p) ≈ n0c(p') + s (p − p')`, the source `γ (ρ/Δt²)(n* − n0c)/n0`
    /// puts `γ (ρ/Δt²) s / n0` on the diagonal and the rest on the right.
    fn add_compressibility(
        &mut self,
        particles: &Particles,
        kernels: &Kernels,
        dt: f64,
        settings: &SolverSettings,
    ) {
        if self.settings.law == GasLaw::Incompressible {
            return;
        }
        let n0 = kernels.density.n0;
        let scale = settings.source_relaxation * self.settings.density / (dt * dt) / n0;
        let (kind, role, previous) = (&particles.kind, &self.system.role, &self.pressure);
        let (gas, lattice) = (&self.settings, &self.compressed_lattice);
        self.system
            .extra
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, extra)| {
                if kind[i] != Kind::Gas || role[i] != PressureRole::Unknown {
                    return;
                }
                let p = previous[i];
                let (target, slope) = lattice.reference_density(gas, p, n0);
                *extra = (scale * slope, -scale * (target - slope * p - n0));
            });
    }

    /// Velocity correction of gas particles, `−(Δt/ρ_g) ⟨∇p⟩` with the
    /// gas-stage pressure over gas and liquid-as-wall neighbours, written into
    /// `du` (other entries untouched). `reacting_inertia`: the density \[kg/m³\]
    /// whose inertia reacting gas has when it moves with the liquid stage;
    /// its gas-stage force is then added to the liquid stage's correction
    /// already in `du`, so it feels the gas it borders as well as the liquid.
    pub fn gas_correction(
        &self,
        particles: &Particles,
        neighbours: &NeighbourList,
        kernels: &Kernels,
        dt: f64,
        reacting_inertia: Option<f64>,
        du: &mut [Vec2],
    ) {
        let (kind, pos) = (&particles.kind, &particles.position);
        let re = kernels.density.re;
        let kernel = kernels.density;
        let scale = -dt / self.settings.density * kernels.density.gradient_coefficient();
        let (role, p) = (&self.system.role, &self.pressure);
        let reacting = &self.reacting;
        du.par_iter_mut().enumerate().for_each(|(i, du)| {
            if kind[i] != Kind::Gas {
                return;
            }
            let ri = pos[i];
            let takes_part = |j: usize| {
                role[j] != PressureRole::Excluded && (pos[j] - ri).norm_squared() < re * re
            };
            // The smallest pressure around i keeps every pair term repulsive.
            let floor = neighbours
                .near(i)
                .iter()
                .map(|&j| j as usize)
                .filter(|&j| takes_part(j))
                .fold(p[i], |m, j| m.min(p[j]));
            let mut gradient = Vec2::zeros();
            for &j in neighbours.near(i) {
                let j = j as usize;
                if !takes_part(j) {
                    continue;
                }
                let d = pos[j] - ri;
                let r2 = d.norm_squared();
                if kernel.has_weight(r2) {
                    gradient += d * ((p[j] - floor) * weight(r2.sqrt(), re) / r2);
                }
            }
            match reacting_inertia {
                Some(rho) if reacting[i] => *du += gradient * (scale * self.settings.density / rho),
                _ => *du = gradient * scale,
            }
        });
    }

    /// Largest gas-stage pressure of a gas particle \[Pa\] (0 without gas).
    pub fn max_pressure(&self, particles: &Particles) -> f64 {
        (0..particles.len())
            .into_par_iter()
            .filter(|&i| particles.kind[i] == Kind::Gas)
            .map(|i| self.pressure[i])
            .reduce(|| 0.0, f64::max)
    }
}

/// Gas particles `i` and `j` closer than `re` belong to one body.
fn linked(kind: &[Kind], pos: &[Vec2], re: f64, i: usize, j: usize) -> bool {
    kind[j] == Kind::Gas && (pos[j] - pos[i]).norm_squared() < re * re
}

/// Connected bodies of gas (gas particles closer than the density radius are
/// linked): a body none of whose particles is on the gas stage's free surface
/// is sealed, a pocket or a bubble whose pressure the liquid around it feels.
#[derive(Clone, Debug, Default)]
struct GasBodies {
    /// The gas joined to a particle that is not an unknown of the gas stage:
    /// the open bodies. What it does not reach is sealed.
    open: FrontierSearch,
    /// Whether a gas particle of a sealed body has been visited yet.
    visited: Vec<bool>,
    queue: Vec<u32>,
    members: Vec<u32>,
}

impl GasBodies {
    /// Finds the open bodies: the gas joined to a gas particle that is not
    /// an unknown of the gas stage (`role`), by a parallel search from those
    /// particles. It needs the final roles but not the pressure, so it runs
    /// beside the gas-stage solve. Gas particles closer than `re` are
    /// linked, so `neighbours.near` must reach `re`.
    fn find_open(
        &mut self,
        particles: &Particles,
        neighbours: &NeighbourList,
        re: f64,
        role: &[PressureRole],
    ) {
        let (kind, pos) = (&particles.kind, &particles.position);
        self.open.run(
            particles.len(),
            |i| kind[i] == Kind::Gas && role[i] != PressureRole::Unknown,
            |i| neighbours.near(i),
            |i, j| linked(kind, pos, re, i, j),
        );
    }

    /// Writes each sealed body's mean pressure into `sealed_pressure` for
    /// its particles, NaN elsewhere, after [`GasBodies::find_open`]: only
    /// the sealed bodies (bubbles and pockets, a few particles) are walked,
    /// by a search (a stack) from their first particle, so that the mean
    /// adds its terms in an order that depends on nothing but the
    /// particles.
    fn measure_sealed(
        &mut self,
        particles: &Particles,
        neighbours: &NeighbourList,
        re: f64,
        pressure: &[f64],
        sealed_pressure: &mut [f64],
    ) {
        let (kind, pos) = (&particles.kind, &particles.position);
        let n = particles.len();
        sealed_pressure.par_iter_mut().for_each(|p| *p = f64::NAN);
        self.visited.clear();
        self.visited.resize(n, false);
        for (start, &k) in kind.iter().enumerate() {
            if k != Kind::Gas || self.open.reached(start) || self.visited[start] {
                continue;
            }
            self.visited[start] = true;
            self.queue.clear();
            self.members.clear();
            self.queue.push(start as u32);
            while let Some(i) = self.queue.pop() {
                let i = i as usize;
                self.members.push(i as u32);
                for &j in neighbours.near(i) {
                    let j = j as usize;
                    if !self.visited[j] && linked(kind, pos, re, i, j) {
                        self.visited[j] = true;
                        self.queue.push(j as u32);
                    }
                }
            }
            let members = &self.members;
            let mean =
                members.iter().map(|&i| pressure[i as usize]).sum::<f64>() / members.len() as f64;
            for &i in members {
                sealed_pressure[i as usize] = mean;
            }
        }
    }
}

/// The number density an interior particle has when the square lattice is
/// compressed uniformly to density ratio `x = ρ/ρ0`: the lattice spacing
/// becomes `l0/√x`, so it is the lattice sum for radius `re √x` (in l0).
/// **\[choice\]** The seed's eq. 12 takes `n0c − n0 ∝ ρ − ρ0`; on a real
/// lattice `n` grows faster than `ρ` (by `(n0 + N0)/(2 n0)` ≈ 1.42 at
/// `re = 2.1 l0`), so a linear map would misstate the gas law by that factor.
///
/// Three sums per gas particle and step made this a tenth of a two-phase
/// step, mostly square roots, so the lattice distances are computed once;
/// and since a sum only has terms inside the radius, the points are kept
/// per radius shell: a query adds the dozen points inside its radius, not
/// the hundred of the whole table.
#[derive(Clone, Debug)]
struct CompressedLattice {
    re_l0: f64,
    /// The distinct lattice distances (in l0) below [`Self::reach`],
    /// ascending.
    shells: Vec<f64>,
    /// `inside[k]`: the distances of the points on the first `k` shells,
    /// in the loop order of [`LatticeSums::square_lattice`], so that every
    /// sum has the same terms in the same order.
    inside: Vec<Vec<f64>>,
    /// Largest radius (in l0) the stored distances serve.
    reach: f64,
    /// `n_at(1.0)`, the uncompressed lattice's sum.
    uncompressed: f64,
}

impl CompressedLattice {
    fn new(re_l0: f64) -> Self {
        // Compressions to four times the density are served from the table.
        let reach = 2.0 * re_l0;
        let points = (reach.ceil() as i64 + 1).max(1);
        let mut distances = Vec::new();
        for i in -points..=points {
            for j in -points..=points {
                if i == 0 && j == 0 {
                    continue;
                }
                // As in `square_lattice` with l0 = 1.
                let r = 1.0 * ((i * i + j * j) as f64).sqrt();
                if r < reach {
                    distances.push(r);
                }
            }
        }
        let mut shells = distances.clone();
        shells.sort_by(f64::total_cmp);
        shells.dedup();
        let inside = (0..=shells.len())
            .map(|k| {
                let within = shells[..k].last().copied().unwrap_or(0.0);
                distances.iter().copied().filter(|&r| r <= within).collect()
            })
            .collect();
        let mut lattice = CompressedLattice {
            re_l0,
            shells,
            inside,
            reach,
            uncompressed: 0.0,
        };
        lattice.uncompressed = lattice.n_at(1.0);
        lattice
    }

    /// `LatticeSums::square_lattice(1.0, re_l0 √x).n0`, bit for bit: the
    /// sum runs over the points inside the radius in the same order, and
    /// the points left out have weight 0 and are skipped there too.
    fn n_at(&self, density_ratio: f64) -> f64 {
        let re = self.re_l0 * density_ratio.sqrt();
        if re.is_nan() || re >= self.reach {
            return LatticeSums::square_lattice(1.0, re).n0;
        }
        // Shells strictly inside the radius: `weight` needs r < re.
        let k = self.shells.partition_point(|&r| r < re);
        let mut n = 0.0;
        for &r in &self.inside[k] {
            let w = weight(r, re);
            if w > 0.0 {
                n += w;
            }
        }
        n
    }

    /// `(n0c(p), dn0c/dp)` at gauge pressure `p` \[Pa\], scaled so that
    /// `n0c(0) = n0` exactly (the solver's own n0).
    fn reference_density(&self, gas: &GasSettings, p: f64, n0: f64) -> (f64, f64) {
        let ratio = |p: f64| density_ratio(gas, p);
        let unit = n0 / self.uncompressed;
        let h = 1e-4 * gas.atmospheric_pressure;
        let target = unit * self.n_at(ratio(p));
        let slope = unit * (self.n_at(ratio(p + h)) - self.n_at(ratio(p - h))) / (2.0 * h);
        (target, slope)
    }
}

/// `ρ/ρ0` of the gas at gauge pressure `p` \[Pa\] (ρ0 at atmospheric).
pub fn density_ratio(gas: &GasSettings, p: f64) -> f64 {
    let absolute = (gas.atmospheric_pressure + p).max(1e-3 * gas.atmospheric_pressure);
    let relative = absolute / gas.atmospheric_pressure;
    match gas.law {
        GasLaw::Isothermal => relative,
        GasLaw::Adiabatic => relative.powf(1.0 / gas.gamma),
        GasLaw::Incompressible => 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_stages_number_densities_equal_separate_sums_bit_for_bit() {
        use crate::kernel::density_and_count;
        let l0 = 0.01;
        let mut particles = Particles::default();
        // A jittered lattice: water below, air above, a wall row, dummies.
        for k in 0..400u32 {
            let (x, y) = ((k % 20) as f64, (k / 20) as f64);
            let jitter = Vec2::new(
                0.2 * ((k as f64) * 1.7).sin(),
                0.2 * ((k as f64) * 2.3).cos(),
            );
            let kind = match k / 20 {
                0 => Kind::Dummy,
                1 => Kind::Wall,
                2..=9 => Kind::Liquid,
                _ => Kind::Gas,
            };
            particles.push(kind, (Vec2::new(x, y) + jitter) * l0);
        }
        let kernels = Kernels::new(l0, 2.1, 4.0);
        let mut neighbours = NeighbourList::new();
        neighbours.build_with_near(&particles.position, 4.6 * l0, 2.7 * l0);
        let n = particles.len();
        let mut gas = GasPhase::new(GasSettings::default(), n, &kernels, l0);
        for i in 200..220 {
            gas.reacting[i] = true;
        }
        let (mut liquid, mut count) = (vec![0.0; n], vec![0; n]);
        // Bounded at 0.7 l0, so that some of the jittered pairs are.
        let min_r = 0.7 * l0;
        gas.number_densities(
            &particles,
            &neighbours,
            &kernels,
            min_r,
            &mut liquid,
            &mut count,
        );
        let (kind, pos) = (&particles.kind, &particles.position);
        let re_lap = kernels.laplacian.re;
        let mut near_count = 0;
        for i in 0..n {
            let counted = |j: usize| kind[j] != Kind::Gas || gas.reacting[j];
            let expected = match kind[i] {
                Kind::Dummy => (0.0, 0),
                _ => density_and_count(pos, neighbours.of(i), i, &kernels.density, min_r, counted),
            };
            assert_eq!(
                (liquid[i].to_bits(), count[i]),
                (expected.0.to_bits(), expected.1)
            );
            let near = matches!(kind[i], Kind::Liquid | Kind::Wall)
                && neighbours.of(i).iter().any(|&j| {
                    kind[j as usize] == Kind::Gas
                        && (pos[j as usize] - pos[i]).norm_squared() < re_lap * re_lap
                });
            near_count += usize::from(near);
            let expected = if kind[i] == Kind::Gas || near {
                density_and_count(pos, neighbours.of(i), i, &kernels.density, 0.0, |_| true)
            } else {
                (0.0, 0)
            };
            assert_eq!(gas.near_gas[i], near, "particle {i}");
            assert_eq!(
                (gas.number_density[i].to_bits(), gas.neighbour_count[i]),
                (expected.0.to_bits(), expected.1),
                "particle {i}"
            );
        }
        assert!(near_count >= 20, "the water's top rows are near the air");
        let bounded = (0..n)
            .filter(|&i| kind[i] != Kind::Dummy)
            .filter(|&i| {
                let counted = |j: usize| kind[j] != Kind::Gas || gas.reacting[j];
                liquid[i]
                    != density_and_count(pos, neighbours.of(i), i, &kernels.density, 0.0, counted).0
            })
            .count();
        assert!(bounded > 0, "some pairs are closer than the bound");
    }

    #[test]
    fn compressed_lattice_matches_the_formula_for_small_compression() {
        // While no new shell enters the radius, n(x) = (n0 + N0) √x − N0.
        let lattice = CompressedLattice::new(2.1);
        let plain = LatticeSums::square_lattice(1.0, 2.1);
        let x: f64 = 1.1;
        let expected = (plain.n0 + plain.count0 as f64) * x.sqrt() - plain.count0 as f64;
        assert!((lattice.n_at(x) - expected).abs() < 1e-12);
    }

    #[test]
    fn compressed_lattice_table_gives_the_lattice_sums_bit_for_bit() {
        let lattice = CompressedLattice::new(2.1);
        // Also radii on a shell (x = 2²/2.1², 5/2.1²): such points are out.
        for x in [
            0.3,
            0.9,
            1.0,
            1.0001,
            1.37,
            2.5,
            3.99,
            4.0,
            7.5,
            4.0 / 4.41,
            5.0 / 4.41,
        ] {
            let direct = LatticeSums::square_lattice(1.0, 2.1 * f64::sqrt(x)).n0;
            assert_eq!(lattice.n_at(x).to_bits(), direct.to_bits(), "x = {x}");
        }
    }

    #[test]
    fn reference_density_is_n0_at_atmospheric_and_grows_with_pressure() {
        let gas = GasSettings::default();
        let lattice = CompressedLattice::new(2.1);
        let n0 = LatticeSums::square_lattice(1.0, 2.1).n0;
        let (target, slope) = lattice.reference_density(&gas, 0.0, n0);
        assert!((target - n0).abs() < 1e-12);
        // Isothermal: d(n/n0)/d(ρ/ρ0) = (n0 + N0)/(2 n0) at the lattice.
        let expected = (n0 + 12.0) / 2.0 / gas.atmospheric_pressure;
        assert!(
            (slope - expected).abs() < 1e-6 * expected,
            "{slope} vs {expected}"
        );
    }

    #[test]
    fn adiabatic_gas_is_stiffer_than_isothermal_by_gamma() {
        let iso = GasSettings::default();
        let adiabatic = GasSettings {
            law: GasLaw::Adiabatic,
            ..GasSettings::default()
        };
        let p = 10.0;
        let a = density_ratio(&iso, p) - 1.0;
        let b = density_ratio(&adiabatic, p) - 1.0;
        assert!((a / b - 1.4).abs() < 1e-3, "{a} {b}");
    }
}
