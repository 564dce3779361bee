//! `mps validate`: every reference case at several resolutions and solver
//! settings, each run's error against its reference, and the report.
//!
//! [`validate`] runs the plan of [`cases::CASES`] (coarsest spacing first)
//! with the [`VARIANTS`], recording a [`RunRecord`] per run; a run that
//! diverges (or panics) is recorded as diverged with its message.
//! [`report::write`] writes `report.csv`, `report.md` and
//! `error_vs_time.svg`. [`failures`] lists the cases whose finest baseline
//! run is outside the case's bound (or diverged), which make the command
//! fail.

pub mod analysis;
pub mod cases;
pub mod measure;
pub mod report;
pub mod svg;
pub mod wave_record;

use crate::solver::settings::{SolverSettings, SourceTerm};
use crate::solver::{Solver, StageTimes};
use cases::{CASES, Case};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

/// How much to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Coarse spacings and short windows (under 3 minutes on two cores); the
    /// alternative variants at the coarsest spacing only; the air pocket and
    /// the breaking wave at one spacing.
    Quick,
    /// The spacings and windows of the reference tests' order.
    Full,
}

/// Solver settings a run uses on top of its scene's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    /// Short name (report rows).
    pub name: &'static str,
    /// What it is, for the report.
    pub description: &'static str,
    pub source: SourceTerm,
    /// `[solver] source_relaxation`; `None` keeps the scene's.
    pub source_relaxation: Option<f64>,
    /// `[solver] cg_tolerance` (relative residual).
    pub cg_tolerance: f64,
}

impl Variant {
    pub fn apply(&self, settings: &mut SolverSettings) {
        settings.source = self.source;
        if let Some(gamma) = self.source_relaxation {
            settings.source_relaxation = gamma;
        }
        settings.cg_tolerance = self.cg_tolerance;
    }
}

/// The baseline first, then the alternatives.
pub const VARIANTS: [Variant; 3] = [
    Variant {
        name: "baseline",
        description: "number-density source (Koshizuka & Oka 1996) relaxed by 0.2, CG tolerance 1e-8 (the defaults)",
        source: SourceTerm::Density,
        source_relaxation: None,
        cg_tolerance: 1e-8,
    },
    Variant {
        name: "mixed",
        description: "mixed source, velocity divergence + 0.05 x density deviation (Tanaka & Masunaga 2010), CG tolerance 1e-8",
        source: SourceTerm::Mixed,
        source_relaxation: Some(0.05),
        cg_tolerance: 1e-8,
    },
    Variant {
        name: "cg_1e-4",
        description: "number-density source as the baseline, CG tolerance 1e-4",
        source: SourceTerm::Density,
        source_relaxation: None,
        cg_tolerance: 1e-4,
    },
];

/// Pass, fail or diverged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Pass,
    Fail,
    Diverged,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::Diverged => "diverged",
        }
    }
}

/// One run of one case.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRecord {
    pub case: &'static str,
    pub variant: &'static str,
    /// Particle spacing \[m\].
    pub l0: f64,
    /// All particles (fluid, wall, dummy).
    pub particles: usize,
    pub steps: u64,
    /// Wall time of the run, setup included \[s\].
    pub wall_s: f64,
    /// The case's bound (a fraction).
    pub bound: f64,
    /// The measurement, or the divergence message.
    pub outcome: Result<cases::Measurement, String>,
    /// Wall time per pass of the step.
    pub times: StageTimes,
}

impl RunRecord {
    /// Particles × steps per wall second.
    pub fn particle_steps_per_s(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.wall_s
    }

    /// |relative error|, `None` for a diverged run.
    pub fn error(&self) -> Option<f64> {
        self.outcome.as_ref().ok().map(|m| m.error)
    }

    pub fn status(&self) -> Status {
        match self.error() {
            None => Status::Diverged,
            Some(e) if e <= self.bound => Status::Pass,
            // Also NaN: nothing measured is not a pass.
            Some(_) => Status::Fail,
        }
    }

    pub fn is_baseline(&self) -> bool {
        self.variant == VARIANTS[0].name
    }
}

/// The runs of a case in a mode: (spacing, variant), baseline at every
/// spacing first, coarsest first, then the alternatives.
pub fn plan_of(case: &Case, mode: Mode) -> Vec<(f64, &'static Variant)> {
    let plan = case.plan(mode);
    let mut runs: Vec<_> = plan.spacings.iter().map(|&l0| (l0, &VARIANTS[0])).collect();
    for &l0 in plan.spacings.iter().take(plan.variant_spacings) {
        runs.extend(VARIANTS[1..].iter().map(|v| (l0, v)));
    }
    runs
}

/// Runs one case at one spacing with one variant. A divergence, or a panic
/// anywhere in building or running the case, is recorded with its message.
pub fn run_one(case: &Case, mode: Mode, l0: f64, variant: &Variant) -> RunRecord {
    let start = Instant::now();
    let window = case.plan(mode).window;
    let mut built: Option<Solver> = None;
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let scene = cases::scene(case.kind, l0, variant);
        let solver = built.insert(
            Solver::start(&scene)
                .unwrap_or_else(|e| panic!("case {} at l0 = {l0} m builds: {e}", case.name)),
        );
        cases::measure(case.kind, &scene, solver, window)
    }));
    let outcome = match outcome {
        Ok(Ok(m)) => Ok(m),
        Ok(Err(e)) => Err(e.to_string()),
        Err(panic) => Err(format!("panicked: {}", panic_message(panic.as_ref()))),
    };
    RunRecord {
        case: case.name,
        variant: variant.name,
        l0,
        particles: built.as_ref().map_or(0, |s| s.particles.len()),
        steps: built.as_ref().map_or(0, |s| s.step),
        wall_s: start.elapsed().as_secs_f64(),
        bound: case.bound,
        outcome,
        times: built.as_ref().map_or_else(StageTimes::default, |s| s.times),
    }
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

/// Runs every case of the mode; `progress` sees each record as it is made.
pub fn validate(mode: Mode, mut progress: impl FnMut(&RunRecord)) -> Vec<RunRecord> {
    let mut records = Vec::new();
    for case in &CASES {
        for (l0, variant) in plan_of(case, mode) {
            let record = run_one(case, mode, l0, variant);
            progress(&record);
            records.push(record);
        }
    }
    records
}

/// The run each case is judged by: its baseline run at the finest spacing.
pub fn deciding_runs(records: &[RunRecord]) -> Vec<&RunRecord> {
    let mut out: Vec<&RunRecord> = Vec::new();
    for r in records.iter().filter(|r| r.is_baseline()) {
        match out.iter_mut().find(|d| d.case == r.case) {
            Some(d) if r.l0 < d.l0 => *d = r,
            Some(_) => {}
            None => out.push(r),
        }
    }
    out
}

/// The deciding runs ([`deciding_runs`]) that exceed their bound or
/// diverged: any of them fails the command.
pub fn failures(records: &[RunRecord]) -> Vec<&RunRecord> {
    deciding_runs(records)
        .into_iter()
        .filter(|r| r.status() != Status::Pass)
        .collect()
}
