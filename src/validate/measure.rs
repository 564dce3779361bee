//! The measurements behind the reference cases: each steps a solver and
//! compares what it measures with an analytic or published reference.
//!
//! The reference tests (`tests/still_water.rs`, `tests/dam_break_front.rs`,
//! `tests/two_layers_at_rest.rs`, `tests/air_pocket_obeys_boyle.rs`,
//! `tests/laplace_drop.rs`, `tests/breaking_wave.rs`) and `mps validate`
//! call these functions, so both use one definition of each error. Every
//! function takes `each`, called after every step, for checks a caller
//! wants on top (the tests' speed and shape bounds).

use crate::particles::{Kind, Vec2};
use crate::pressure::PressureRole;
use crate::probes::{ProbeKind, ProbeSet, ProbeSpec};
use crate::scene::{Phase, Scene};
use crate::solver::{Solver, SolverError};
use crate::wall_motion::MotionLaw;
use std::path::Path;

/// Mean pressure of one probe over the averaging window against the
/// hydrostatic pressure at its height.
#[derive(Clone, Debug, PartialEq)]
pub struct HydrostaticProbe {
    pub name: String,
    /// Height of the probe \[m\].
    pub y: f64,
    /// Time-averaged pressure \[Pa\].
    pub mean: f64,
    /// `ρ g (level − y)` plus the weight of any air band above the water \[Pa\].
    pub expected: f64,
}

impl HydrostaticProbe {
    /// |mean − expected| / expected.
    pub fn relative_error(&self) -> f64 {
        (self.mean - self.expected).abs() / self.expected
    }
}

/// Top edge of the highest particle of `kind` (centre + l0/2) \[m\].
pub fn top_of(solver: &Solver, kind: Kind) -> f64 {
    heights_of(solver, kind).fold(f64::NEG_INFINITY, f64::max) + 0.5 * solver.spacing
}

/// Bottom edge of the lowest particle of `kind` (centre − l0/2) \[m\]: with
/// [`top_of`], the depth of a body of water at rest.
pub fn bottom_of(solver: &Solver, kind: Kind) -> f64 {
    heights_of(solver, kind).fold(f64::INFINITY, f64::min) - 0.5 * solver.spacing
}

/// The centres' heights of the particles of `kind`.
fn heights_of(solver: &Solver, kind: Kind) -> impl Iterator<Item = f64> + '_ {
    let p = &solver.particles;
    (0..p.len())
        .filter(move |&i| p.kind[i] == kind)
        .map(move |i| p.position[i].y)
}

/// Every measurement steps with full time steps until it passes the end of
/// its window (as the reference tests always have): landing exactly on the
/// end would end the run with a shortened step, and a short step kicks the
/// pressure (it scales as 1/Δt²); measured, in `two_layer_at_rest` it
/// raised the largest air pressure from 0.6 to 2.3 Pa.
///
/// Steps a tank at rest past `window.1` \[s\] and averages the scene's
/// pressure probes (liquid stage) over every step with `t ≥ window.0`. The
/// still-water level is the top of the water at t = 0; with gas above it,
/// the expected pressure adds `ρ_g g` times the air band's height.
pub fn hydrostatic_pressure(
    scene: &Scene,
    solver: &mut Solver,
    window: (f64, f64),
    mut each: impl FnMut(&Solver),
) -> Result<Vec<HydrostaticProbe>, SolverError> {
    let (g, rho) = (scene.gravity.norm(), scene.liquid.density);
    let level = top_of(solver, Kind::Liquid);
    let air_weight = match &solver.gas {
        Some(gas) => gas.settings.density * g * (top_of(solver, Kind::Gas) - level),
        None => 0.0,
    };
    let specs: Vec<ProbeSpec> = scene
        .probes
        .iter()
        .filter(|s| matches!(s.kind, ProbeKind::Pressure { .. }))
        .cloned()
        .collect();
    let mut probes = ProbeSet::new(
        specs.clone(),
        solver.spacing,
        solver.settings.re_density * solver.spacing,
    );
    let (mut sums, mut samples) = (vec![0.0; specs.len()], 0usize);
    let mut values = Vec::new();
    while solver.time < window.1 {
        solver.step()?;
        if solver.time >= window.0 {
            values.clear();
            probes.measure(&solver.particles, None, &mut values);
            for (s, v) in sums.iter_mut().zip(&values) {
                *s += v;
            }
            samples += 1;
        }
        each(solver);
    }
    Ok(specs
        .iter()
        .zip(&sums)
        .map(|(spec, sum)| {
            let ProbeKind::Pressure { at, .. } = spec.kind else {
                unreachable!("only pressure probes were kept")
            };
            HydrostaticProbe {
                name: spec.name.clone(),
                y: at.y,
                mean: sum / samples as f64,
                expected: rho * g * (level - at.y) + air_weight,
            }
        })
        .collect())
}

/// Martin & Moyce (1952), column height = 2 × width: (T, Z) with
/// `Z = z/a`, `T = t √(2g/a)`.
pub const MARTIN_MOYCE: [(f64, f64); 5] = [
    (0.832, 1.217),
    (1.219, 1.474),
    (1.997, 2.292),
    (2.547, 2.995),
    (3.345, 4.134),
];

/// Width `a` of the dam-break water column of `cases/dam_break.toml` \[m\].
pub const DAM_BREAK_COLUMN: f64 = 0.146;

/// Runs a dam break (column width `a` \[m\]) to dimensionless time
/// `t_end` and returns the front history `(T, Z)`, starting at (0, 1).
pub fn dam_break_front(
    solver: &mut Solver,
    a: f64,
    t_end: f64,
    mut each: impl FnMut(&Solver),
) -> Result<Vec<(f64, f64)>, SolverError> {
    let time_scale = (2.0 * solver.gravity.norm() / a).sqrt();
    let mut front = ProbeSet::new(
        vec![ProbeSpec {
            name: "front".into(),
            kind: ProbeKind::SurgeFront,
        }],
        solver.spacing,
        solver.settings.re_density * solver.spacing,
    );
    let mut z = Vec::new();
    let mut history = vec![(0.0, 1.0)];
    while solver.time * time_scale < t_end {
        solver.step()?;
        z.clear();
        front.measure(&solver.particles, None, &mut z);
        history.push((solver.time * time_scale, z[0] / a));
        each(solver);
    }
    Ok(history)
}

/// The front history against Martin & Moyce at their points up to
/// `t_max`: `(T, Z measured, Z reference)`, interpolating the history
/// linearly.
pub fn front_against_martin_moyce(history: &[(f64, f64)], t_max: f64) -> Vec<(f64, f64, f64)> {
    let at = |t: f64| {
        let k = history
            .partition_point(|&(tt, _)| tt < t)
            .clamp(1, history.len() - 1);
        let ((t0, z0), (t1, z1)) = (history[k - 1], history[k]);
        z0 + (z1 - z0) * (t - t0) / (t1 - t0)
    };
    MARTIN_MOYCE
        .iter()
        .filter(|(t, _)| *t <= t_max)
        .map(|&(t, z_ref)| (t, at(t), z_ref))
        .collect()
}

/// RMS of `(Z − Z_ref)/Z_ref` over the points.
pub fn rms_relative_error(points: &[(f64, f64, f64)]) -> f64 {
    let sum: f64 = points.iter().map(|(_, z, r)| ((z - r) / r).powi(2)).sum();
    (sum / points.len() as f64).sqrt()
}

/// Initial horizontal acceleration \[m/s²\] at height `y` of the free
/// face of a water column `width` wide and `height` high, released at rest
/// against a wall at its far side: linear potential theory for the first
/// instant (Pohle 1950; Stoker, *Water Waves*, 1957, §10.10). The pressure
/// is hydrostatic plus `Σ A_n cosh(k_n (x + a))/cosh(k_n a) cos(k_n y)`,
/// `k_n = (2n + 1)π/(2H)`, which vanishes on the face and the top and keeps
/// the bed's vertical acceleration zero; on the face it gives
/// `a_x = Σ 2g tanh(k_n a) cos(k_n y)/(H k_n)`. As `a → ∞` the sum is
/// `(2g/π) ln cot(πy/4H)`, which diverges at the bed: the toe of an
/// inviscid column starts infinitely fast, so the leading particle of a
/// particle model accelerates the harder the finer the spacing.
pub fn initial_face_acceleration(y: f64, width: f64, height: f64, g: f64) -> f64 {
    // The terms fall as 1/n with alternating sign in y; 20 000 of them
    // leave an error below 1e-4 g above y = 1 mm.
    (0..20_000)
        .map(|n| {
            let k = (2 * n + 1) as f64 * std::f64::consts::PI / (2.0 * height);
            2.0 * g * (k * width).tanh() * (k * y).cos() / (height * k)
        })
        .sum()
}

/// One particle of the dam-break column's free face: its height at t = 0
/// \[m\], its mean horizontal acceleration `2 Δx / t²` since the release and
/// [`initial_face_acceleration`] there \[m/s²\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceParticle {
    pub y: f64,
    pub measured: f64,
    pub theory: f64,
}

/// Heights \[m\] of the band of the face that [`face_acceleration_error`]
/// compares: above it the linear theory's toe singularity makes the motion
/// nonlinear within milliseconds (the displacement there is not small
/// against the height); above mid-height the acceleration falls towards
/// zero at the top corner, where a relative error says little.
pub const FACE_BAND: (f64, f64) = (0.02, 0.15);

/// Steps a dam break (liquid column at rest against the left wall, free
/// face on the right) past `t_end` \[s\] and returns the face particles,
/// lowest first. The column's width and height are the lattice's edges
/// (centres ± l0/2).
pub fn dam_break_face(
    solver: &mut Solver,
    t_end: f64,
    mut each: impl FnMut(&Solver),
) -> Result<Vec<FaceParticle>, SolverError> {
    let p = &solver.particles;
    let liquid: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Liquid)
        .collect();
    let edge = |f: fn(&Vec2) -> f64| {
        liquid
            .iter()
            .map(|&i| f(&p.position[i]))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (x_face, y_top) = (edge(|r| r.x), edge(|r| r.y));
    let half = 0.5 * solver.spacing;
    // By id: the solver renumbers its particles as it runs.
    let face: Vec<(u32, Vec2)> = liquid
        .iter()
        .filter(|&&i| (p.position[i].x - x_face).abs() < 1e-3 * solver.spacing)
        .map(|&i| (p.id[i], p.position[i]))
        .collect();
    let (width, height, g) = (x_face + half, y_top + half, solver.gravity.norm());
    while solver.time < t_end {
        solver.step()?;
        each(solver);
    }
    let t = solver.time;
    let p = &solver.particles;
    let index_of = p.index_by_id();
    let mut rows: Vec<FaceParticle> = face
        .iter()
        .map(|&(id, r0)| FaceParticle {
            y: r0.y,
            measured: 2.0 * (p.position[index_of[id as usize]].x - r0.x) / (t * t),
            theory: initial_face_acceleration(r0.y, width, height, g),
        })
        .collect();
    rows.sort_by(|a, b| a.y.total_cmp(&b.y));
    Ok(rows)
}

/// `(measured − theory)/theory` of each face particle inside [`FACE_BAND`].
pub fn face_band_deviations(face: &[FaceParticle]) -> impl Iterator<Item = f64> + '_ {
    face.iter()
        .filter(|f| (FACE_BAND.0..=FACE_BAND.1).contains(&f.y))
        .map(|f| (f.measured - f.theory) / f.theory)
}

/// RMS of `(measured − theory)/theory` over the face particles inside
/// [`FACE_BAND`].
pub fn face_acceleration_error(face: &[FaceParticle]) -> f64 {
    let (sum, count) = face_band_deviations(face).fold((0.0, 0), |(s, c), e| (s + e * e, c + 1));
    (sum / count as f64).sqrt()
}

/// x range of the air pocket's sealed arm in `cases/air_pocket.toml` \[m\].
pub const POCKET_ARM: (f64, f64) = (0.0, 0.05);
/// y of the sealed arm's lid (inner face) \[m\].
pub const POCKET_LID: f64 = 0.3;
/// The arm starts above the joining channel at this height \[m\].
pub const POCKET_CHANNEL_TOP: f64 = 0.05;

/// The rest state of a pocket of height `pocket` \[m\] at ambient pressure
/// `p0` \[Pa\] under a column `height` \[m\] higher in the open arm:
/// solves `ρ g (H − 2d) = p0 (L0/(L0 − d) − 1)` for the rise `d` by
/// bisection; returns (gauge pressure \[Pa\], V/V0).
pub fn pocket_rest_state(rho_g: f64, p0: f64, height: f64, pocket: f64) -> (f64, f64) {
    let f = |d: f64| rho_g * (height - 2.0 * d) - p0 * (pocket / (pocket - d) - 1.0);
    let (mut lo, mut hi) = (0.0, (0.5 * height).min(pocket) * 0.999);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let d = 0.5 * (lo + hi);
    (rho_g * (height - 2.0 * d), (pocket - d) / pocket)
}

/// The pocket area \[m²\]: for each lattice column of the arm, the lid
/// minus the top of the highest liquid particle there.
pub fn pocket_area(solver: &Solver) -> f64 {
    let (p, l0) = (&solver.particles, solver.spacing);
    let columns = ((POCKET_ARM.1 - POCKET_ARM.0) / l0).round() as usize;
    (0..columns)
        .map(|c| {
            let x = POCKET_ARM.0 + (c as f64 + 0.5) * l0;
            let top = (0..p.len())
                .filter(|&i| {
                    p.kind[i] == Kind::Liquid
                        && (p.position[i].x - x).abs() < 0.5 * l0
                        && p.position[i].y > POCKET_CHANNEL_TOP
                })
                .map(|i| p.position[i].y + 0.5 * l0)
                .fold(POCKET_CHANNEL_TOP, f64::max);
            l0 * (POCKET_LID - top)
        })
        .sum()
}

/// What the air pocket settled at, averaged over the window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PocketState {
    /// Mean gas-stage pressure of the pocket (gauge) \[Pa\].
    pub measured: f64,
    /// Boyle's `p0 (V0/V − 1)` on the measured area \[Pa\].
    pub boyle: f64,
    /// Mean measured V/V0.
    pub volume_ratio: f64,
    /// The analytic rest state: gauge pressure \[Pa\] and V/V0.
    pub rest_pressure: f64,
    pub rest_volume_ratio: f64,
}

impl PocketState {
    /// (measured − rest) / rest, signed.
    pub fn relative_error(&self) -> f64 {
        (self.measured - self.rest_pressure) / self.rest_pressure
    }
}

/// Steps the air pocket past `window.1` \[s\], averaging over the steps with
/// `t ≥ window.0`; `column` \[m\] is how much higher the open arm's water
/// starts.
pub fn air_pocket(
    scene: &Scene,
    solver: &mut Solver,
    column: f64,
    window: (f64, f64),
    mut each: impl FnMut(&Solver),
) -> Result<PocketState, SolverError> {
    let p0 = solver
        .gas
        .as_ref()
        .expect("the air pocket has gas")
        .settings
        .atmospheric_pressure;
    let area0 = pocket_area(solver);
    let (mut pressure, mut boyle, mut area, mut samples) = (0.0, 0.0, 0.0, 0usize);
    while solver.time < window.1 {
        solver.step()?;
        each(solver);
        if solver.time < window.0 {
            continue;
        }
        let gas = solver.gas.as_ref().expect("the air pocket has gas");
        let (sum, count) = (0..solver.particles.len())
            .filter(|&i| solver.particles.kind[i] == Kind::Gas)
            .fold((0.0, 0usize), |(s, c), i| (s + gas.pressure[i], c + 1));
        let v = pocket_area(solver);
        pressure += sum / count as f64;
        boyle += p0 * (area0 / v - 1.0);
        area += v;
        samples += 1;
    }
    let n = samples as f64;
    let (rest_pressure, rest_volume_ratio) = pocket_rest_state(
        scene.liquid.density * scene.gravity.norm(),
        p0,
        column,
        area0 / (POCKET_ARM.1 - POCKET_ARM.0),
    );
    Ok(PocketState {
        measured: pressure / n,
        boyle: boyle / n,
        volume_ratio: area / n / area0,
        rest_pressure,
        rest_volume_ratio,
    })
}

/// A circular water drop of `radius` \[m\] at spacing `l0` \[m\] in a band of
/// air `gas_band_l0` spacings wide whose outer edge is a free surface; no
/// gravity, surface tension `sigma` \[N/m\], `dt_max` \[s\].
pub fn laplace_drop_scene(
    radius: f64,
    l0: f64,
    sigma: f64,
    gas_band_l0: f64,
    dt_max: f64,
) -> Scene {
    let gas = radius + gas_band_l0 * l0;
    let half = gas + 10.0 * l0;
    let text = format!(
        r#"name = "Laplace drop"
gravity = [0.0, 0.0]

[domain]
min = [{lo:?}, {lo:?}]
max = [{half:?}, {half:?}]

[particles]
spacing = {l0:?}

[physics]
surface_tension = {sigma:?}

[solver]
dt_max = {dt_max:?}

[[fluid]]
phase = "gas"
shape = "circle"
center = [0.0, 0.0]
radius = {gas:?}

[[fluid]]
shape = "circle"
center = [0.0, 0.0]
radius = {radius:?}
"#,
        lo = -half
    );
    Scene::parse(&text, Path::new("laplace_drop.toml")).expect("the drop scene is valid")
}

/// A drop's inner pressure over the window and its shape over the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DropState {
    /// Radius of the disk the liquid particles fill, `N l0² = π R²` \[m\].
    pub radius: f64,
    /// Mean liquid pressure within R/2 of the centroid, time-averaged \[Pa\].
    pub pressure: f64,
    /// Largest standard deviation of the surface particles' distance from
    /// the centroid over the run, in l0.
    pub spread: f64,
}

impl DropState {
    /// pressure / (σ/R) − 1, signed.
    pub fn relative_error(&self, sigma: f64) -> f64 {
        self.pressure / (sigma / self.radius) - 1.0
    }
}

/// Steps a Laplace drop past `window.1` \[s\], averaging the inner pressure
/// over the steps with `t ≥ window.0`; `each` sees the solver and the
/// surface spread of that step (in l0).
pub fn laplace_drop(
    solver: &mut Solver,
    window: (f64, f64),
    mut each: impl FnMut(&Solver, f64),
) -> Result<DropState, SolverError> {
    let l0 = solver.spacing;
    let liquid_of = |s: &Solver| -> Vec<usize> {
        (0..s.particles.len())
            .filter(|&i| s.particles.kind[i] == Kind::Liquid)
            .collect()
    };
    let radius = (liquid_of(solver).len() as f64 / std::f64::consts::PI).sqrt() * l0;
    let (mut sum, mut samples, mut spread) = (0.0, 0usize, 0.0f64);
    while solver.time < window.1 {
        solver.step()?;
        // Found again each step: the solver renumbers its particles.
        let liquid = liquid_of(solver);
        let p = &solver.particles;
        let centroid = liquid.iter().map(|&i| p.position[i]).sum::<Vec2>() / liquid.len() as f64;
        let roles = solver.pressure_roles();
        let distances: Vec<f64> = liquid
            .iter()
            .filter(|&&i| roles[i] == PressureRole::Surface)
            .map(|&i| (p.position[i] - centroid).norm())
            .collect();
        let mean = distances.iter().sum::<f64>() / distances.len() as f64;
        let sd = (distances.iter().map(|d| (d - mean).powi(2)).sum::<f64>()
            / distances.len() as f64)
            .sqrt();
        spread = spread.max(sd / l0);
        each(solver, sd / l0);
        if solver.time < window.0 {
            continue;
        }
        let p = &solver.particles;
        let inner: Vec<f64> = liquid
            .iter()
            .filter(|&&i| (p.position[i] - centroid).norm() < 0.5 * radius)
            .map(|&i| p.pressure[i])
            .collect();
        sum += inner.iter().sum::<f64>() / inner.len() as f64;
        samples += 1;
    }
    Ok(DropState {
        radius,
        pressure: sum / samples as f64,
        spread,
    })
}

/// A scene with its air regions left out (the breaking wave without air:
/// until air is entrained the liquid stage sees non-reacting gas as free
/// surface, so the water moves as without it).
pub fn without_air(mut scene: Scene) -> Scene {
    scene.regions.retain(|r| r.phase != Phase::Gas);
    scene
}

/// Steps the solver to `until` \[s\], sampling the wave gauge `gauge` of the
/// scene every `sample` seconds; returns (times, elevations).
pub fn gauge_record(
    scene: &Scene,
    solver: &mut Solver,
    gauge: &str,
    until: f64,
    sample: f64,
    mut each: impl FnMut(&Solver),
) -> Result<(Vec<f64>, Vec<f64>), SolverError> {
    let spec = scene
        .probes
        .iter()
        .find(|p| p.name == gauge && matches!(p.kind, ProbeKind::WaveGauge { .. }))
        .unwrap_or_else(|| panic!("the scene has no wave gauge {gauge}"))
        .clone();
    let mut probes = ProbeSet::new(vec![spec], solver.spacing, solver.spacing);
    let (mut time, mut eta) = (vec![], vec![]);
    let mut value = Vec::new();
    let mut next = 0.0;
    while solver.time < until {
        if solver.time >= next - 1e-12 {
            value.clear();
            probes.measure(&solver.particles, None, &mut value);
            time.push(solver.time);
            eta.push(value[0]);
            next += sample;
        }
        solver.step_at_most(next - solver.time)?;
        each(solver);
    }
    Ok((time, eta))
}

/// When the first full wave of a scene's paddle can reach a gauge \[s\]: half
/// a period after the paddle's ramp has ended (a crest before that was made
/// during the ramp). The paddle is the scene's wall that moves by a ramped
/// sine.
pub fn after_the_ramp(scene: &Scene) -> f64 {
    scene
        .walls
        .iter()
        .find_map(|w| match w.motion.as_ref()?.law {
            MotionLaw::Sine { ramp, period, .. } => Some(ramp + 0.5 * period),
            _ => None,
        })
        .expect("the scene's paddle follows a ramped sine")
}
