//! The reference cases of `mps validate`: what each measures, its bound,
//! the resolutions and windows of both modes, and how one run is made.

use super::{Mode, Variant};
use super::{measure, wave_record};
use crate::scene::Scene;
use crate::solver::{Solver, SolverError};
use std::path::Path;

/// Which measurement a case makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CaseKind {
    StillWater,
    DamBreak,
    DamBreakStart,
    TwoLayers,
    AirPocket,
    LaplaceDrop,
    BreakingWave,
}

/// Resolutions and simulated times of a case in one mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// Particle spacings l0 \[m\], coarsest first.
    pub spacings: &'static [f64],
    /// How many of the coarsest spacings also run the alternative variants.
    pub variant_spacings: usize,
    /// Averaging window (start, end) \[s\] of simulated time; for the dam
    /// break the end is the dimensionless time T of the last comparison,
    /// for the breaking wave the end of the gauge record.
    pub window: (f64, f64),
}

/// A reference case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Case {
    pub kind: CaseKind,
    /// Short name (report rows, file-safe).
    pub name: &'static str,
    /// What the error is, against which reference.
    pub error: &'static str,
    /// Largest relative error (a fraction) a baseline run may have.
    pub bound: f64,
    /// What other measurements say about why the error does not fall with
    /// resolution (the report adds it to the case); empty where it does.
    pub known: &'static str,
    pub full: Plan,
    pub quick: Plan,
}

impl Case {
    pub fn plan(&self, mode: Mode) -> &Plan {
        match mode {
            Mode::Full => &self.full,
            Mode::Quick => &self.quick,
        }
    }
}

/// Height of the incident wave the paddle of `cases/breaking_wave.toml`
/// is set to make \[m\] (the seed's H = 1.96 cm).
pub const TARGET_WAVE_HEIGHT: f64 = 0.0196;
/// The Laplace drop: radius \[m\], surface tension \[N/m\], air band in l0,
/// largest time step \[s\] (below the capillary limit at every spacing).
const DROP_RADIUS: f64 = 0.016;
const DROP_SIGMA: f64 = 0.5;
const DROP_GAS_BAND_L0: f64 = 4.0;
const DROP_DT_MAX: f64 = 2e-4;
/// The air pocket's open-arm column above the pocket's level \[m\].
const POCKET_COLUMN: f64 = 0.2;
/// Gauge sampling interval of the breaking wave \[s\].
const GAUGE_SAMPLE: f64 = 0.005;
/// The breaking wave's record \[s\]: as `tests/breaking_wave.rs`, long
/// enough for the trough after the second full wave to be whole.
const WAVE_RECORD: f64 = 2.4;

/// Every case, its bound and its resolutions.
///
/// | case | error | bound |
/// |---|---|---|
/// | still water | time-averaged bottom pressure vs ρ g h | 3 % |
/// | dam break | RMS of (Z − Z_MM)/Z_MM, Martin & Moyce, T ≤ 3 | 8 % |
/// | dam-break start | face acceleration at 2–15 cm vs linear potential theory, t = 15 ms | 5 % |
/// | two layers | worst water probe vs hydrostatic under the air | 3 % |
/// | air pocket | pocket pressure vs Boyle's-law rest state | 5 % |
/// | Laplace drop | inner pressure vs σ/R | 10 % |
/// | breaking wave | mean height of the full waves at `eta_flat` vs 1.96 cm | 10 % |
///
/// The bounds are the reference tests' (README, "Measured figures"). A
/// case is judged by its finest baseline run (the coarser ones are there to
/// measure the order of convergence, and are reported pass or fail but do
/// not fail the command). The quick mode runs the air pocket and the
/// breaking wave at one spacing only: the pocket diverges at every spacing
/// coarser than 5 mm that was tried (6.25, 8.33, 10 mm), and the wave costs
/// half a minute at 8 mm; the pocket's window is shorter (it has not
/// settled by 0.9 s). The wave's record runs to 2.4 s in both modes, as in
/// its test: two full waves. Spacings are chosen so that the full mode runs
/// in about half an hour and the quick mode in under 3 minutes on two
/// cores. Where a region is not a whole number of spacings the lattice
/// rounds it: the dam-break column (36.5 spacings at 4 mm) at every
/// spacing, the air band of `two_layers` at 7.5 mm (6.7 rows), the water of
/// the breaking wave at 6 mm (13.3 rows).
pub const CASES: [Case; 7] = [
    Case {
        kind: CaseKind::StillWater,
        name: "still_water",
        error: "time-averaged bottom pressure vs rho g h",
        bound: 0.03,
        known: "",
        full: Plan {
            spacings: &[0.0075, 0.006, 0.005],
            variant_spacings: 3,
            window: (0.5, 1.0),
        },
        quick: Plan {
            spacings: &[0.01, 0.0075, 0.005],
            variant_spacings: 1,
            window: (0.1, 0.25),
        },
    },
    Case {
        kind: CaseKind::DamBreak,
        name: "dam_break",
        error: "RMS relative error of the front Z vs Martin & Moyce (1952) up to T = 3",
        bound: 0.08,
        known: "Why: the case `dam_break_start` shows the method converging to linear \
                potential theory over the first 15 ms, and in that theory the acceleration of \
                the face grows without bound towards the bed (as ln cot(pi y / 4H)); the \
                leading particle, at y = l0/2, starts the faster the finer the lattice (2.47 g \
                at 4 mm, 2.95 g at 2 mm, 3.31 g at 1 mm). What holds a real toe back (the \
                release, friction on the bed, surface tension at a thin tip) is not modelled, \
                so the front leads the experiment by more as the lattice is refined. With \
                velocity smoothing 0.1 (at the default 0.3 the 2 mm run diverges) the front \
                converges, 3 and 2 mm agreeing within about 1 %, at 15 % RMS ahead of the \
                experiment (README, Measured figures).",
        full: Plan {
            spacings: &[0.008, 0.006, 0.004],
            variant_spacings: 3,
            window: (0.0, 3.0),
        },
        quick: Plan {
            spacings: &[0.01, 0.008, 0.006],
            variant_spacings: 1,
            window: (0.0, 3.0),
        },
    },
    Case {
        kind: CaseKind::DamBreakStart,
        name: "dam_break_start",
        error: "RMS relative error of the face's mean acceleration (2-15 cm up) at t = 15 ms vs linear potential theory",
        bound: 0.05,
        known: "",
        full: Plan {
            spacings: &[0.004, 0.002, 0.001],
            variant_spacings: 3,
            window: (0.0, 0.015),
        },
        quick: Plan {
            spacings: &[0.006, 0.004, 0.002],
            variant_spacings: 1,
            window: (0.0, 0.015),
        },
    },
    Case {
        kind: CaseKind::TwoLayers,
        name: "two_layers",
        error: "worst time-averaged water pressure (bottom, mid-depth) vs hydrostatic under the air band",
        bound: 0.03,
        known: "",
        full: Plan {
            spacings: &[0.0075, 0.006, 0.005],
            variant_spacings: 3,
            window: (0.5, 1.0),
        },
        quick: Plan {
            spacings: &[0.01, 0.0075, 0.005],
            variant_spacings: 1,
            window: (0.1, 0.25),
        },
    },
    Case {
        kind: CaseKind::AirPocket,
        name: "air_pocket",
        error: "time-averaged pocket pressure vs Boyle's-law rest state (0.2 m column)",
        bound: 0.05,
        known: "Why: whether a run survives hangs on rounding, not on the gas law: CG \
                tolerance 1e-4 changes which spacings survive, and so did the multigrid \
                preconditioner, where the divergence began as the gas around a water particle \
                that had strayed into the pocket turned reacting at once and took 14-21 kPa \
                against the pocket's 1.1 kPa; at 5.56 and 4.17 mm (IC(0)) seven or eight gas \
                particles of the rim, pushed into the water's top layer, turn reacting in one \
                step and one takes 21-31 kPa (README, Two-phase model and Numerical choices).",
        full: Plan {
            spacings: &[1.0 / 180.0, 0.005, 1.0 / 240.0],
            variant_spacings: 3,
            window: (1.0, 1.5),
        },
        quick: Plan {
            spacings: &[0.005],
            variant_spacings: 0,
            window: (0.7, 0.9),
        },
    },
    Case {
        kind: CaseKind::LaplaceDrop,
        name: "laplace_drop",
        error: "time-averaged inner pressure of a 16 mm drop vs sigma/R",
        bound: 0.10,
        known: "",
        full: Plan {
            spacings: &[0.002, 0.016 / 12.0, 0.001],
            variant_spacings: 3,
            window: (0.1, 0.3),
        },
        quick: Plan {
            spacings: &[0.002, 0.0016, 0.016 / 12.0],
            variant_spacings: 1,
            window: (0.05, 0.1),
        },
    },
    Case {
        kind: CaseKind::BreakingWave,
        name: "breaking_wave",
        error: "mean height of the full waves at gauge eta_flat vs 1.96 cm (no air)",
        bound: 0.10,
        known: "",
        full: Plan {
            spacings: &[0.006, 0.005, 0.004],
            variant_spacings: 1,
            window: (0.0, WAVE_RECORD),
        },
        quick: Plan {
            spacings: &[0.008],
            variant_spacings: 0,
            window: (0.0, WAVE_RECORD),
        },
    },
];

/// What one run measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    /// |relative error| against the reference (a fraction); NaN if the
    /// measurement saw nothing to measure.
    pub error: f64,
    /// Signed relative deviation (measured above the reference: positive).
    pub signed: f64,
    /// The measured figures in words, for the report.
    pub detail: String,
}

/// How far `mps validate` widens a scene's domain on every side, in l0: the
/// wall and dummy layers are whole spacings thick, so at a coarser l0 they
/// reach further out than the scene's domain allows for.
const DOMAIN_WIDENING_L0: f64 = 4.0;

/// `text` with the `[particles]` spacing set to `l0` \[m\] and the
/// `[domain]` box widened by [`DOMAIN_WIDENING_L0`] spacings on every side.
fn with_spacing(text: &str, l0: f64) -> String {
    let widen = DOMAIN_WIDENING_L0 * l0;
    let mut table = String::new();
    let mut out = Vec::new();
    for line in text.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            table = trimmed.to_string();
        }
        let key = trimmed.split('=').next().unwrap_or("").trim();
        let replaced = match (table.as_str(), key) {
            ("[particles]", "spacing") => Some(format!("spacing = {l0:?}")),
            ("[domain]", "min") => corner(trimmed, -widen).map(|c| format!("min = {c}")),
            ("[domain]", "max") => corner(trimmed, widen).map(|c| format!("max = {c}")),
            _ => None,
        };
        out.push(replaced.unwrap_or_else(|| line.to_string()));
    }
    out.join("\n")
}

/// The point `[x, y]` of a `key = [x, y]` line moved by `by` \[m\] in both
/// coordinates, as TOML; `None` if the line is not of that form.
fn corner(line: &str, by: f64) -> Option<String> {
    let value = line.split('=').nth(1)?;
    let inner = value
        .split('#')
        .next()?
        .trim()
        .strip_prefix('[')?
        .strip_suffix(']')?;
    let mut xy = inner.split(',').map(|v| v.trim().parse::<f64>());
    let (x, y) = (xy.next()?.ok()?, xy.next()?.ok()?);
    Some(format!("[{:?}, {:?}]", x + by, y + by))
}

/// The shipped scene text of a case (embedded, so `mps validate` runs from
/// any folder).
fn case_text(kind: CaseKind) -> (&'static str, &'static str) {
    match kind {
        CaseKind::StillWater => (
            "cases/still_water.toml",
            include_str!("../../cases/still_water.toml"),
        ),
        CaseKind::DamBreak | CaseKind::DamBreakStart => (
            "cases/dam_break.toml",
            include_str!("../../cases/dam_break.toml"),
        ),
        CaseKind::TwoLayers => (
            "cases/two_layer_at_rest.toml",
            include_str!("../../cases/two_layer_at_rest.toml"),
        ),
        CaseKind::AirPocket => (
            "cases/air_pocket.toml",
            include_str!("../../cases/air_pocket.toml"),
        ),
        CaseKind::BreakingWave => (
            "cases/breaking_wave.toml",
            include_str!("../../cases/breaking_wave.toml"),
        ),
        CaseKind::LaplaceDrop => ("laplace_drop.toml", ""),
    }
}

/// The scene of a case at spacing `l0` \[m\] with the variant's settings.
pub fn scene(kind: CaseKind, l0: f64, variant: &Variant) -> Scene {
    let mut scene = match kind {
        CaseKind::LaplaceDrop => {
            measure::laplace_drop_scene(DROP_RADIUS, l0, DROP_SIGMA, DROP_GAS_BAND_L0, DROP_DT_MAX)
        }
        _ => {
            let (path, text) = case_text(kind);
            let scene = Scene::parse(&with_spacing(text, l0), Path::new(path))
                .unwrap_or_else(|e| panic!("a shipped case at l0 = {l0} m is valid: {e}"));
            if kind == CaseKind::BreakingWave {
                measure::without_air(scene)
            } else {
                scene
            }
        }
    };
    variant.apply(&mut scene.solver);
    scene
}

/// Runs `solver` (built from `scene`) through the case's measurement.
pub fn measure(
    kind: CaseKind,
    scene: &Scene,
    solver: &mut Solver,
    window: (f64, f64),
) -> Result<Measurement, SolverError> {
    let percent = |x: f64| 100.0 * x;
    match kind {
        CaseKind::StillWater | CaseKind::TwoLayers => {
            let probes = measure::hydrostatic_pressure(scene, solver, window, |_| {})?;
            let worst = match kind {
                CaseKind::StillWater => probes
                    .iter()
                    .min_by(|a, b| a.y.total_cmp(&b.y))
                    .expect("the case has pressure probes"),
                _ => probes
                    .iter()
                    .max_by(|a, b| a.relative_error().total_cmp(&b.relative_error()))
                    .expect("the case has pressure probes"),
            };
            Ok(Measurement {
                error: worst.relative_error(),
                signed: worst.mean / worst.expected - 1.0,
                detail: format!(
                    "{} at y = {:.4} m: {:.2} Pa vs {:.2} Pa",
                    worst.name, worst.y, worst.mean, worst.expected
                ),
            })
        }
        CaseKind::DamBreak => {
            let a = measure::DAM_BREAK_COLUMN;
            let history = measure::dam_break_front(solver, a, window.1, |_| {})?;
            let points = measure::front_against_martin_moyce(&history, window.1);
            let rms = measure::rms_relative_error(&points);
            let lead: f64 = points.iter().map(|(_, z, r)| z - r).sum::<f64>() / points.len() as f64;
            let signed =
                points.iter().map(|(_, z, r)| z / r - 1.0).sum::<f64>() / points.len() as f64;
            Ok(Measurement {
                error: rms,
                signed,
                detail: format!(
                    "front leads by mean dZ = {lead:+.3} ({})",
                    points
                        .iter()
                        .map(|(t, z, r)| format!("T {t:.2}: {:+.1} %", percent(z / r - 1.0)))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
        }
        CaseKind::DamBreakStart => {
            let face = measure::dam_break_face(solver, window.1, |_| {})?;
            let (sum, count) =
                measure::face_band_deviations(&face).fold((0.0, 0), |(s, c), e| (s + e, c + 1));
            let signed = sum / count as f64;
            let (toe, g) = (face[0], solver.gravity.norm());
            Ok(Measurement {
                error: measure::face_acceleration_error(&face),
                signed,
                detail: format!(
                    "toe (y0 = {:.1} mm) {:.2} g vs {:.2} g; 2-15 cm up: mean {:+.1} %",
                    1000.0 * toe.y,
                    toe.measured / g,
                    toe.theory / g,
                    percent(signed)
                ),
            })
        }
        CaseKind::AirPocket => {
            let state = measure::air_pocket(scene, solver, POCKET_COLUMN, window, |_| {})?;
            Ok(Measurement {
                error: state.relative_error().abs(),
                signed: state.relative_error(),
                detail: format!(
                    "{:.1} Pa vs {:.1} Pa; V/V0 {:.3} vs {:.3}",
                    state.measured,
                    state.rest_pressure,
                    state.volume_ratio,
                    state.rest_volume_ratio
                ),
            })
        }
        CaseKind::LaplaceDrop => {
            let drop = measure::laplace_drop(solver, window, |_, _| {})?;
            let error = drop.relative_error(DROP_SIGMA);
            Ok(Measurement {
                error: error.abs(),
                signed: error,
                detail: format!(
                    "R = {:.2} l0: {:.2} Pa vs sigma/R = {:.2} Pa; surface spread <= {:.2} l0",
                    drop.radius / solver.spacing,
                    drop.pressure,
                    DROP_SIGMA / drop.radius,
                    drop.spread
                ),
            })
        }
        CaseKind::BreakingWave => {
            let (time, eta) =
                measure::gauge_record(scene, solver, "eta_flat", window.1, GAUGE_SAMPLE, |_| {})?;
            let after = measure::after_the_ramp(scene);
            let waves = wave_record::full_waves(&time, &eta, after);
            let Some(height) = wave_record::mean_height(&waves) else {
                return Ok(Measurement {
                    error: f64::NAN,
                    signed: f64::NAN,
                    detail: format!("no full wave passed the gauge after t = {after:.3} s"),
                });
            };
            let crests: Vec<String> = waves
                .iter()
                .map(|w| format!("{:.3}", w.crest_time))
                .collect();
            Ok(Measurement {
                error: (height / TARGET_WAVE_HEIGHT - 1.0).abs(),
                signed: height / TARGET_WAVE_HEIGHT - 1.0,
                detail: format!(
                    "{} full waves, crests at t = {} s, mean height {:.2} cm",
                    waves.len(),
                    crests.join(", "),
                    100.0 * height
                ),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spacing_is_set_and_only_the_domain_box_widened() {
        let text = "[domain]\nmin = [-0.025, -0.025]\nmax = [0.3, 0.25] # box\n\n\
                    [particles]\nspacing = 0.005   # note\n\n[[fluid]]\nmin = [0.0, 0.0]\n";
        let out = with_spacing(text, 0.01);
        assert!(out.contains("min = [-0.065, -0.065]"), "{out}");
        assert!(
            out.contains("max = [0.33999999999999997, 0.29]") || out.contains("max = [0.34, 0.29]"),
            "{out}"
        );
        assert!(out.contains("spacing = 0.01\n"), "{out}");
        assert!(out.contains("[[fluid]]\nmin = [0.0, 0.0]"), "{out}");
    }

    #[test]
    fn every_case_builds_at_every_spacing_of_both_modes() {
        for case in &CASES {
            for mode in [Mode::Quick, Mode::Full] {
                for &l0 in case.plan(mode).spacings {
                    let scene = scene(case.kind, l0, &super::super::VARIANTS[1]);
                    assert_eq!(
                        scene.solver.source,
                        crate::solver::settings::SourceTerm::Mixed
                    );
                    let solver = Solver::from_scene(&scene)
                        .unwrap_or_else(|e| panic!("{} at {l0}: {e}", case.name));
                    assert!(solver.particles.count(crate::particles::Kind::Liquid) > 0);
                }
            }
        }
    }
}
