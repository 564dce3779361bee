//! The solver thread's loop: apply the queued commands, take a step, publish.

use super::{Command, Latest, Model, RunState, Snapshot};
use crate::solver::settings::TwoPhaseSettings;
use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

/// Snapshots are published at most this often while running: faster than any
/// interface redraws, slow enough that copying the state costs little.
const PUBLISH_EVERY: Duration = Duration::from_millis(30);
/// Samples of the charted diagnostic kept.
const HISTORY_LEN: usize = 240;
/// Wall-clock window over which steps per second are measured.
const RATE_WINDOW: Duration = Duration::from_secs(2);

pub(super) struct Worker<M: Model> {
    model: M,
    inbox: Receiver<Command>,
    latest: Arc<Latest>,
    state: RunState,
    recording: bool,
    message: Option<String>,
    history: VecDeque<f32>,
    next_sample: f64,
    /// (wall time, simulated time, step) at recent publications.
    rate_samples: VecDeque<(Instant, f64, u64)>,
    generation: u64,
    last_publish: Instant,
    /// Something changed that the interface has not been shown yet.
    dirty: bool,
}

enum Flow {
    Continue,
    Quit,
}

/// Runs `f`, turning a panic into an error message.
fn guarded<T>(f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(result) => result,
        Err(payload) => {
            let text = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            Err(format!("the solver panicked: {text}"))
        }
    }
}

impl<M: Model> Worker<M> {
    pub(super) fn new(
        model: M,
        inbox: Receiver<Command>,
        latest: Arc<Latest>,
        start_paused: bool,
    ) -> Self {
        Worker {
            model,
            inbox,
            latest,
            state: if start_paused {
                RunState::Paused
            } else {
                RunState::Running
            },
            recording: false,
            message: None,
            history: VecDeque::with_capacity(HISTORY_LEN),
            next_sample: 0.0,
            rate_samples: VecDeque::new(),
            generation: 0,
            last_publish: Instant::now(),
            dirty: true,
        }
    }

    pub(super) fn run(mut self) {
        self.sample();
        loop {
            loop {
                match self.inbox.try_recv() {
                    Ok(command) => {
                        if let Flow::Quit = self.apply(command) {
                            return;
                        }
                    }
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => return,
                }
            }
            if self.state == RunState::Running {
                self.advance();
                if self.dirty || self.last_publish.elapsed() >= PUBLISH_EVERY {
                    self.publish();
                }
                continue;
            }
            if self.dirty {
                self.publish();
            }
            // Paused, finished or failed: sleep until the interface asks for something.
            match self.inbox.recv() {
                Ok(command) => {
                    if let Flow::Quit = self.apply(command) {
                        return;
                    }
                }
                Err(_) => return,
            }
        }
    }

    fn apply(&mut self, command: Command) -> Flow {
        self.dirty = true;
        if !self.state.is_live()
            && !matches!(
                command,
                Command::Quit | Command::Interrupt | Command::DumpFrame | Command::SaveCheckpoint
            )
        {
            self.message = Some(match &self.state {
                RunState::Failed(_) => {
                    "the run has failed: only v (dump), w (checkpoint) and q (quit) work".into()
                }
                _ => "the end time was reached: only v (dump), w (checkpoint) and q (quit) work"
                    .into(),
            });
            return Flow::Continue;
        }
        match command {
            Command::Quit => return Flow::Quit,
            Command::Interrupt => {
                let outcome = guarded(|| self.model.save_checkpoint());
                *self
                    .latest
                    .interrupted
                    .lock()
                    .unwrap_or_else(|e| e.into_inner()) = Some(outcome);
                return Flow::Quit;
            }
            Command::Pause => self.state = RunState::Paused,
            Command::Resume => {
                self.state = RunState::Running;
                self.rate_samples.clear();
            }
            Command::Step => {
                self.state = RunState::Paused;
                self.advance();
            }
            Command::SetBetaAt(v) => self.set_parameter("beta_at", Some(v), None),
            Command::SetN0A2(v) => self.set_parameter("n0_a2", None, Some(v)),
            Command::DumpFrame => {
                self.message = Some(match guarded(|| self.model.dump_frame()) {
                    Ok(m) => m,
                    Err(e) => format!("frame not written: {e}"),
                })
            }
            Command::SaveCheckpoint => {
                self.message = Some(match guarded(|| self.model.save_checkpoint()) {
                    Ok(m) => m,
                    Err(e) => format!("checkpoint not written: {e}"),
                })
            }
            Command::SetRecording(on) => {
                self.recording = on;
                self.message = Some(if on {
                    "recording frames every output interval".into()
                } else {
                    "recording stopped".into()
                });
            }
        }
        Flow::Continue
    }

    fn set_parameter(&mut self, name: &str, beta_at: Option<f64>, n0_a2: Option<f64>) {
        let (current_beta_at, current_n0_a2) = self.model.parameters();
        let settings = TwoPhaseSettings {
            beta_at: beta_at.unwrap_or(current_beta_at),
            n0_a2: n0_a2.unwrap_or(current_n0_a2),
            ..TwoPhaseSettings::default()
        };
        if let Err((field, why)) = settings.validate() {
            self.message = Some(format!("{field} refused: {why}"));
            return;
        }
        let (time, _) = self.model.progress();
        self.message = Some(
            match guarded(|| self.model.set_parameters(settings.beta_at, settings.n0_a2)) {
                Ok(()) => format!(
                    "{name} = {} from t = {time:.4} s (logged)",
                    beta_at.or(n0_a2).unwrap_or_default()
                ),
                Err(e) => format!("{name} not logged: {e}"),
            },
        );
    }

    /// One step and its bookkeeping; a failure ends the run.
    fn advance(&mut self) {
        if self.model.finished() {
            self.state = RunState::Finished;
            self.dirty = true;
            return;
        }
        let recording = self.recording;
        let result = guarded(|| {
            self.model.step()?;
            self.model.after_step(recording)
        });
        match result {
            Ok(Some(frame)) => {
                self.message = Some(frame);
                self.dirty = true;
            }
            Ok(None) => {}
            Err(error) => {
                let kept = guarded(|| Ok(self.model.on_failure())).ok().flatten();
                self.message = kept;
                self.state = RunState::Failed(error);
                self.dirty = true;
                return;
            }
        }
        self.sample();
        if self.model.finished() {
            self.state = RunState::Finished;
            self.message = Some("the end time was reached".into());
            self.dirty = true;
        }
    }

    fn sample(&mut self) {
        let (time, _) = self.model.progress();
        if time + 1e-12 < self.next_sample {
            return;
        }
        if self.history.len() == HISTORY_LEN {
            self.history.pop_front();
        }
        self.history.push_back(self.model.diagnostic() as f32);
        let interval = self.model.sample_interval();
        while self.next_sample <= time + 1e-12 {
            self.next_sample += interval;
        }
    }

    fn publish(&mut self) {
        let now = Instant::now();
        let (time, step) = self.model.progress();
        let (mut steps_per_second, mut sim_per_wall) = (0.0, 0.0);
        if self.state == RunState::Running {
            self.rate_samples.push_back((now, time, step));
            while self.rate_samples.len() > 2 && now - self.rate_samples[0].0 > RATE_WINDOW {
                self.rate_samples.pop_front();
            }
            let (t0, sim0, step0) = self.rate_samples[0];
            let wall = (now - t0).as_secs_f64();
            if wall > 0.0 {
                steps_per_second = (step - step0) as f64 / wall;
                sim_per_wall = (time - sim0) / wall;
            }
        }
        self.generation += 1;
        let snapshot = Snapshot {
            generation: self.generation,
            state: self.state.clone(),
            recording: self.recording,
            steps_per_second,
            sim_per_wall,
            message: self.message.clone(),
            history: self.history.iter().copied().collect(),
            ..self.model.capture()
        };
        self.latest.publish(snapshot);
        self.last_publish = now;
        self.dirty = false;
    }
}
