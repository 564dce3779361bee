//! The real [`Model`]: a solver with its diagnostics CSV and frames, on the
//! same output schedule as a headless run.

use super::{Model, Snapshot};
use crate::checkpoint;
use crate::output::vtk::VtkFormat;
use crate::run::{Recorder, RunError, earlier_output, prepare_output, settle_unless_stopped};
use crate::scene::Scene;
use crate::solver::Solver;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// How to start a live run.
#[derive(Clone, Debug)]
pub struct LiveOptions {
    /// Output folder (made if missing).
    pub out: PathBuf,
    /// Replace an earlier run's output in `out`.
    pub overwrite: bool,
    /// Worker threads of the solver's pool; default: one per core.
    pub threads: Option<usize>,
    pub vtk_format: VtkFormat,
    /// Wait for a resume command before the first step.
    pub start_paused: bool,
    /// Set by a signal: ends the scene's settling early, and the start with
    /// it ([`RunError::InterruptedSettling`]); `None` settles to the end.
    pub stop: Option<Arc<AtomicBool>>,
}

/// Logs a change of β_at or n0^a2: one diagnostics row at the state the new
/// values take effect from. Its `time` and `step` columns say when (the next
/// step starts there), its `beta_at` and `n0_a2` columns the new values, so
/// replaying the CSV's parameter history reproduces the run.
pub fn log_parameter_change(recorder: &mut Recorder, solver: &Solver) -> Result<(), RunError> {
    recorder.record_row(solver)
}

pub struct SolverModel {
    solver: Solver,
    recorder: Recorder,
    /// Kept whole for checkpoints, which store the scene text.
    scene: Scene,
    out: PathBuf,
    end_time: f64,
    row_interval: f64,
    next_row: f64,
    frame_interval: f64,
    next_frame: f64,
    last_dump: Option<u64>,
}

impl SolverModel {
    /// Builds the solver, prepares `options.out` and writes the t = 0 row.
    /// `settling` is called after every step of the scene's settling.
    pub fn new(
        scene: &Scene,
        options: &LiveOptions,
        settling: &mut dyn FnMut(&Solver),
    ) -> Result<SolverModel, RunError> {
        check_threads(options)?;
        // Refused before a settling that can take a while, not after it.
        earlier_output(&options.out, options.overwrite)?;
        let mut solver = Solver::from_scene(scene)?;
        settle_unless_stopped(&mut solver, scene, options.stop.as_deref(), settling)?;
        SolverModel::with_solver(scene.clone(), solver, options)
    }

    /// Continues from a loaded checkpoint with a fresh output folder: its
    /// rows and frames start at the checkpoint's time, on the scene's output grid.
    pub fn from_restored(
        restored: checkpoint::Restored,
        options: &LiveOptions,
    ) -> Result<SolverModel, RunError> {
        check_threads(options)?;
        SolverModel::with_solver(restored.scene, restored.solver, options)
    }

    fn with_solver(
        scene: Scene,
        solver: Solver,
        options: &LiveOptions,
    ) -> Result<SolverModel, RunError> {
        prepare_output(&options.out, options.overwrite)?;
        let mut recorder = Recorder::new(&scene, &options.out, options.vtk_format);
        recorder.record_row(&solver)?;
        let row_interval = scene.output.interval;
        let frame_interval = scene.output.vtk_interval.unwrap_or(row_interval);
        // The first multiple of each interval after the current time.
        let after = |interval: f64| ((solver.time / interval).floor() + 1.0) * interval;
        Ok(SolverModel {
            end_time: scene.output.end_time,
            row_interval,
            next_row: after(row_interval),
            frame_interval,
            next_frame: after(frame_interval),
            last_dump: None,
            solver,
            recorder,
            scene,
            out: options.out.clone(),
        })
    }

    pub fn solver(&self) -> &Solver {
        &self.solver
    }
}

fn check_threads(options: &LiveOptions) -> Result<(), RunError> {
    if options.threads == Some(0) {
        return Err(RunError::Options("--threads must be at least 1".into()));
    }
    Ok(())
}

/// Moves `next` past `time` in steps of `interval`; true if `time` had reached it.
fn due(next: &mut f64, time: f64, interval: f64) -> bool {
    if time < *next * (1.0 - 1e-12) {
        return false;
    }
    while *next <= time * (1.0 + 1e-12) {
        *next += interval;
    }
    true
}

impl Model for SolverModel {
    fn step(&mut self) -> Result<(), String> {
        let remaining = self.end_time - self.solver.time;
        self.solver
            .step_at_most(remaining)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    fn finished(&self) -> bool {
        self.solver.time >= self.end_time * (1.0 - 1e-12)
    }

    fn progress(&self) -> (f64, u64) {
        (self.solver.time, self.solver.step)
    }

    fn sample_interval(&self) -> f64 {
        self.row_interval
    }

    fn diagnostic(&self) -> f64 {
        self.solver.kinetic_energy()
    }

    fn parameters(&self) -> (f64, f64) {
        (self.solver.two_phase.beta_at, self.solver.two_phase.n0_a2)
    }

    fn set_parameters(&mut self, beta_at: f64, n0_a2: f64) -> Result<(), String> {
        self.solver.two_phase.beta_at = beta_at;
        self.solver.two_phase.n0_a2 = n0_a2;
        log_parameter_change(&mut self.recorder, &self.solver).map_err(|e| e.to_string())
    }

    fn after_step(&mut self, recording: bool) -> Result<Option<String>, String> {
        let time = self.solver.time;
        let done = self.finished();
        if due(&mut self.next_row, time, self.row_interval) || done {
            self.recorder
                .record_row(&self.solver)
                .map_err(|e| e.to_string())?;
        }
        if due(&mut self.next_frame, time, self.frame_interval) && recording {
            let path = self
                .recorder
                .write_numbered_frame(&self.solver)
                .map_err(|e| e.to_string())?;
            return Ok(Some(format!("recorded {}", path.display())));
        }
        Ok(None)
    }

    fn dump_frame(&mut self) -> Result<String, String> {
        let step = self.solver.step;
        if self.last_dump == Some(step) {
            return Ok(format!("step {step} is already dumped"));
        }
        let path = self
            .recorder
            .write_frame(&self.solver, &format!("dump_{step:08}"))
            .map_err(|e| e.to_string())?;
        self.last_dump = Some(step);
        Ok(format!("wrote {}", path.display()))
    }

    fn on_failure(&mut self) -> Option<String> {
        self.recorder.record_row(&self.solver).ok()?;
        let path = self.recorder.write_frame(&self.solver, "diverged").ok()?;
        Some(format!("last state kept in {}", path.display()))
    }

    fn save_checkpoint(&mut self) -> Result<String, String> {
        let path = self.out.join(checkpoint::FILE_NAME);
        checkpoint::save(&path, &self.solver, &self.scene, None).map_err(|e| e.to_string())?;
        Ok(format!(
            "checkpoint at t = {:.4} s in {}",
            self.solver.time,
            path.display()
        ))
    }

    fn capture(&self) -> Snapshot {
        Snapshot::capture(&self.solver, &self.scene.name)
    }
}
