//! A run that steps in a background thread and is steered while it runs: the
//! library side of the terminal explorer.
//!
//! Commands go in through a channel and are applied between steps; the state
//! comes out as [`Snapshot`]s through a latest-value slot that the reader never
//! waits on (a stale snapshot is simply replaced). The thread owns its own
//! rayon pool, and a panic inside a step is caught and published as
//! [`RunState::Failed`] instead of tearing the process down.
//!
//! The runner drives any [`Model`]; [`SolverModel`] is the real one (a
//! [`Solver`](crate::solver::Solver) with its diagnostics and frames), and
//! tests or benchmarks can plug in a fake one without touching the physics.

mod session;
mod snapshot;
mod worker;

pub use session::{LiveOptions, SolverModel, log_parameter_change};
pub use snapshot::{ClassCounts, DisplayClass, RunState, Snapshot, reacting_gas_flags};

use crate::run::RunError;
use crate::scene::Scene;
use std::sync::mpsc::{self, Sender};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Names of the solver thread and its pool's workers start with this, so a
/// panic hook can tell a caught solver panic from one in the interface.
pub const SOLVER_THREAD_PREFIX: &str = "mps-solver";

/// What the interface can ask of a live run. Applied between steps, in order.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    Pause,
    Resume,
    /// One step, then stay paused.
    Step,
    /// New β_at for the next step; refused outside (0, 1].
    SetBetaAt(f64),
    /// New n0^a2 for the next step; refused below 1.
    SetN0A2(f64),
    /// Write the current state as a VTK frame and list it in the .pvd.
    DumpFrame,
    /// Write frames every output interval, or stop doing so.
    SetRecording(bool),
    /// Save the whole state to the output folder's `checkpoint` file.
    SaveCheckpoint,
    Quit,
    /// A signal: save a checkpoint, as [`Command::SaveCheckpoint`], then
    /// quit; [`LiveRun::interrupt`] says how the saving went.
    Interrupt,
}

/// The simulation a live run steps. Every method runs on the solver thread.
pub trait Model: Send + 'static {
    /// Advances one time step.
    fn step(&mut self) -> Result<(), String>;
    /// The end time has been reached: no further steps.
    fn finished(&self) -> bool;
    /// Simulated time \[s\] and steps taken.
    fn progress(&self) -> (f64, u64);
    /// Simulated time between two samples of the charted diagnostic \[s\].
    fn sample_interval(&self) -> f64;
    /// The charted diagnostic now (see [`Snapshot::HISTORY_LABEL`]).
    fn diagnostic(&self) -> f64;
    /// The current β_at and n0^a2.
    fn parameters(&self) -> (f64, f64);
    /// Sets β_at and n0^a2 (already validated) for the next step and logs the change.
    fn set_parameters(&mut self, beta_at: f64, n0_a2: f64) -> Result<(), String>;
    /// Interval bookkeeping after a step; returns a message if a frame was written.
    fn after_step(&mut self, recording: bool) -> Result<Option<String>, String>;
    /// Writes the current state as a frame; returns what was written.
    fn dump_frame(&mut self) -> Result<String, String>;
    /// Keeps what can be kept of a failed run; returns where it went.
    fn on_failure(&mut self) -> Option<String>;
    /// Saves the state as a checkpoint; returns where it went.
    fn save_checkpoint(&mut self) -> Result<String, String> {
        Err("this run cannot be checkpointed".into())
    }
    /// The current state, with the run-control fields at rest.
    fn capture(&self) -> Snapshot;
}

/// The latest published snapshot.
#[derive(Default)]
struct Latest {
    snapshot: Mutex<Option<Arc<Snapshot>>>,
    published: Condvar,
    /// The checkpoint an [`Command::Interrupt`] wrote, or why it could not.
    interrupted: Mutex<Option<Result<String, String>>>,
}

impl Latest {
    fn publish(&self, snapshot: Snapshot) {
        let mut slot = self.snapshot.lock().unwrap_or_else(|e| e.into_inner());
        *slot = Some(Arc::new(snapshot));
        self.published.notify_all();
    }

    fn get(&self) -> Option<Arc<Snapshot>> {
        self.snapshot
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

/// A run stepping in its own thread. Dropping it asks the thread to stop
/// without waiting for it; [`LiveRun::finish`] waits.
pub struct LiveRun {
    commands: Sender<Command>,
    latest: Arc<Latest>,
    thread: Option<JoinHandle<()>>,
}

impl LiveRun {
    /// Builds the solver for `scene`, prepares the output folder and starts
    /// stepping. Every error happens here, before anything runs.
    pub fn start(scene: &Scene, options: &LiveOptions) -> Result<LiveRun, RunError> {
        LiveRun::start_settling(scene, options, &mut |_| {})
    }

    /// As [`LiveRun::start`], calling `settling` after every step of the
    /// scene's settling before t = 0 (to show how far it has got).
    pub fn start_settling(
        scene: &Scene,
        options: &LiveOptions,
        settling: &mut dyn FnMut(&crate::solver::Solver),
    ) -> Result<LiveRun, RunError> {
        let model = SolverModel::new(scene, options, settling)?;
        LiveRun::spawn(model, options.threads, options.start_paused)
            .map_err(|e| RunError::Options(format!("cannot start the solver thread: {e}")))
    }

    /// Loads a checkpoint (from `mps run` or saved by a live run) and starts
    /// stepping from it, writing into `options.out`.
    pub fn start_from_checkpoint(
        checkpoint: &std::path::Path,
        options: &LiveOptions,
    ) -> Result<LiveRun, RunError> {
        LiveRun::start_restored(crate::checkpoint::load(checkpoint)?, options)
    }

    /// As [`LiveRun::start_from_checkpoint`], for a checkpoint already loaded.
    pub fn start_restored(
        restored: crate::checkpoint::Restored,
        options: &LiveOptions,
    ) -> Result<LiveRun, RunError> {
        let model = SolverModel::from_restored(restored, options)?;
        LiveRun::spawn(model, options.threads, options.start_paused)
            .map_err(|e| RunError::Options(format!("cannot start the solver thread: {e}")))
    }

    /// Starts stepping `model` in a new thread with a pool of `threads`
    /// workers (default: one per core).
    pub fn spawn(
        model: impl Model,
        threads: Option<usize>,
        start_paused: bool,
    ) -> std::io::Result<LiveRun> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.unwrap_or(0))
            .thread_name(|i| format!("{SOLVER_THREAD_PREFIX}-{i}"))
            .build()
            .map_err(std::io::Error::other)?;
        let (commands, inbox) = mpsc::channel();
        let latest = Arc::new(Latest::default());
        let slot = Arc::clone(&latest);
        let thread = std::thread::Builder::new()
            .name(SOLVER_THREAD_PREFIX.to_string())
            .spawn(move || {
                pool.install(|| worker::Worker::new(model, inbox, slot, start_paused).run())
            })?;
        Ok(LiveRun {
            commands,
            latest,
            thread: Some(thread),
        })
    }

    /// Queues a command; false if the solver thread has stopped.
    pub fn send(&self, command: Command) -> bool {
        self.commands.send(command).is_ok()
    }

    /// The newest snapshot, if any was published yet.
    pub fn latest(&self) -> Option<Arc<Snapshot>> {
        self.latest.get()
    }

    /// The newest snapshot if it is newer than `generation` (the first one
    /// published has generation 1).
    pub fn newer_than(&self, generation: u64) -> Option<Arc<Snapshot>> {
        self.latest.get().filter(|s| s.generation > generation)
    }

    /// Waits up to `timeout` for a snapshot satisfying `accept` (for tests
    /// and scripts; the interface polls [`LiveRun::newer_than`] instead).
    pub fn wait_for(
        &self,
        timeout: Duration,
        accept: impl Fn(&Snapshot) -> bool,
    ) -> Option<Arc<Snapshot>> {
        let deadline = Instant::now() + timeout;
        let mut slot = self
            .latest
            .snapshot
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        loop {
            if let Some(s) = slot.as_ref().filter(|s| accept(s)) {
                return Some(Arc::clone(s));
            }
            let left = deadline.checked_duration_since(Instant::now())?;
            slot = self
                .latest
                .published
                .wait_timeout(slot, left)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
    }

    /// Asks the thread to save a checkpoint and quit, and waits up to
    /// `timeout` for it (it finishes the step under way first): what the
    /// checkpoint is (as the `w` key's message says it), or why there is
    /// none.
    pub fn interrupt(self, timeout: Duration) -> Result<String, String> {
        self.send(Command::Interrupt);
        let latest = Arc::clone(&self.latest);
        if !self.finish(timeout) {
            return Err(format!(
                "the solver did not stop within {timeout:?}; no checkpoint"
            ));
        }
        let outcome = latest
            .interrupted
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        outcome.unwrap_or_else(|| Err("the solver stopped before saving a checkpoint".into()))
    }

    /// Asks the thread to quit and waits up to `timeout` for it (it finishes
    /// the step under way first); true if it ended in time.
    pub fn finish(mut self, timeout: Duration) -> bool {
        self.send(Command::Quit);
        let Some(thread) = self.thread.take() else {
            return true;
        };
        let deadline = Instant::now() + timeout;
        while !thread.is_finished() {
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        thread.join().is_ok()
    }
}

impl Drop for LiveRun {
    fn drop(&mut self) {
        let _ = self.commands.send(Command::Quit);
    }
}
