//! A live run steered by commands: pausing stops the steps, one step is one
//! step, a change of β_at or n0^a2 is refused out of bounds and otherwise
//! logged in the diagnostics CSV at the time it takes effect, a dump writes a
//! readable frame listed in the .pvd, a saved checkpoint opens as a new live
//! run at the same state, and a panicking model is reported as a failed run
//! instead of killing the process.

use mps::live::{Command, LiveOptions, LiveRun, Model, RunState, Snapshot};
use mps::output::csv::CsvTable;
use mps::output::pvd::PvdCollection;
use mps::output::vtk::{VtkFormat, read_vtu};
use mps::scene::Scene;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

/// Generous: the machine is shared; nothing here measures speed.
const WAIT: Duration = Duration::from_secs(60);

fn start(out: &Path) -> LiveRun {
    let scene = Scene::load(Path::new("cases/still_water.toml")).unwrap();
    let options = LiveOptions {
        out: out.to_path_buf(),
        overwrite: false,
        threads: Some(1),
        vtk_format: VtkFormat::Binary,
        start_paused: true,
        stop: None,
    };
    LiveRun::start(&scene, &options).unwrap()
}

fn wait(run: &LiveRun, what: &str, accept: impl Fn(&Snapshot) -> bool) -> Arc<Snapshot> {
    run.wait_for(WAIT, accept)
        .unwrap_or_else(|| panic!("no snapshot {what} within {WAIT:?}"))
}

#[test]
fn paused_run_steps_once_per_step_command() {
    let dir = tempfile::tempdir().unwrap();
    let run = start(dir.path());
    let first = wait(&run, "at start", |_| true);
    assert_eq!(first.state, RunState::Paused);
    assert_eq!(first.step, 0);
    run.send(Command::Step);
    let one = wait(&run, "after one step", |s| s.step > 0);
    assert_eq!(one.step, 1);
    assert_eq!(one.state, RunState::Paused);
    assert!(one.dt > 0.0 && one.cg_liquid.is_some_and(|n| n > 0));
    assert_eq!(one.cg_gas, None, "there is no gas stage yet");
    run.send(Command::Step);
    run.send(Command::Step);
    let three = wait(&run, "after three steps", |s| s.step >= 3);
    assert_eq!(three.step, 3);
    assert!(run.finish(WAIT));
}

#[test]
fn resume_runs_and_pause_stops() {
    let dir = tempfile::tempdir().unwrap();
    let run = start(dir.path());
    run.send(Command::Resume);
    wait(&run, "running a few steps", |s| s.step >= 5);
    run.send(Command::Pause);
    let paused = wait(&run, "paused", |s| s.state == RunState::Paused);
    std::thread::sleep(Duration::from_millis(300));
    let later = run.latest().unwrap();
    assert_eq!(later.step, paused.step, "no step is taken while paused");
    assert!(run.finish(WAIT));
}

#[test]
fn parameter_changes_are_bounded_and_logged_where_they_take_effect() {
    let dir = tempfile::tempdir().unwrap();
    let run = start(dir.path());
    run.send(Command::Step);
    run.send(Command::Step);
    let before = wait(&run, "two steps", |s| s.step == 2);
    run.send(Command::SetBetaAt(0.5));
    let changed = wait(&run, "beta_at changed", |s| s.beta_at == 0.5);
    assert_eq!(changed.step, 2, "applied between steps, not by taking one");
    run.send(Command::SetBetaAt(0.0));
    run.send(Command::SetBetaAt(1.5));
    run.send(Command::SetN0A2(0.5));
    run.send(Command::SetN0A2(12.0));
    let last = wait(&run, "n0_a2 changed", |s| s.n0_a2 == 12.0);
    assert_eq!(last.beta_at, 0.5, "out-of-range beta_at values are refused");
    run.send(Command::SetN0A2(0.5));
    let refused = wait(&run, "a refusal", |s| {
        s.message.as_deref().is_some_and(|m| m.contains("refused"))
    });
    assert_eq!(refused.n0_a2, 12.0);
    run.send(Command::Step);
    wait(&run, "the next step", |s| s.step == 3);
    assert!(run.finish(WAIT));

    let csv = CsvTable::load(&dir.path().join("diagnostics.csv")).unwrap();
    let col = |name: &str| csv.columns().iter().position(|c| c == name).unwrap();
    let (time, step, beta, n0) = (col("time"), col("step"), col("beta_at"), col("n0_a2"));
    let rows: Vec<&[f64]> = (0..csv.rows()).map(|i| csv.row(i)).collect();
    let beta_row = rows
        .iter()
        .find(|r| r[beta] == 0.5)
        .expect("a row logs beta_at = 0.5");
    assert_eq!(beta_row[step], 2.0);
    assert_eq!(beta_row[time], before.time);
    assert_eq!(beta_row[n0], 10.0, "n0_a2 unchanged at that point");
    let n0_row = rows
        .iter()
        .find(|r| r[n0] == 12.0)
        .expect("n0_a2 = 12 logged");
    assert_eq!(n0_row[step], 2.0);
    assert!(
        rows.iter().all(|r| r[beta] == 0.85 || r[beta] == 0.5),
        "refused values never reach the CSV"
    );
}

#[test]
fn dump_writes_a_frame_listed_in_the_pvd() {
    let dir = tempfile::tempdir().unwrap();
    let run = start(dir.path());
    run.send(Command::Step);
    run.send(Command::DumpFrame);
    let dumped = wait(&run, "a dump message", |s| {
        s.message.as_deref().is_some_and(|m| m.contains("wrote"))
    });
    assert!(run.finish(WAIT));
    let frame = read_vtu(&dir.path().join("frames/dump_00000001.vtu")).unwrap();
    assert_eq!(frame.positions.len(), dumped.positions.len());
    let pvd = PvdCollection::load(&dir.path().join("run.pvd")).unwrap();
    assert_eq!(pvd.entries().len(), 1);
    assert_eq!(pvd.entries()[0].0, dumped.time);
    assert_eq!(pvd.entries()[0].1, "frames/dump_00000001.vtu");
}

#[test]
fn a_saved_checkpoint_opens_as_a_live_run_at_the_same_state() {
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("first");
    let run = start(&first);
    for _ in 0..3 {
        run.send(Command::Step);
    }
    run.send(Command::SaveCheckpoint);
    let saved = wait(&run, "a checkpoint message", |s| {
        s.message
            .as_deref()
            .is_some_and(|m| m.contains("checkpoint at"))
    });
    assert_eq!(saved.step, 3);
    assert!(run.finish(WAIT));

    let path = first.join(mps::checkpoint::FILE_NAME);
    let restored = mps::checkpoint::load(&path).unwrap();
    assert_eq!(
        (restored.solver.time, restored.solver.step),
        (saved.time, 3)
    );
    assert!(
        restored.progress.is_none(),
        "a live run has no headless schedule"
    );

    let second = dir.path().join("second");
    let options = LiveOptions {
        out: second.clone(),
        overwrite: false,
        threads: Some(1),
        vtk_format: VtkFormat::Binary,
        start_paused: true,
        stop: None,
    };
    let reopened = LiveRun::start_from_checkpoint(&path, &options).unwrap();
    let snapshot = wait(&reopened, "the first snapshot", |_| true);
    assert_eq!((snapshot.time, snapshot.step), (saved.time, saved.step));
    assert_eq!(snapshot.positions, saved.positions);
    reopened.send(Command::Step);
    wait(&reopened, "one more step", |s| s.step == 4);
    assert!(reopened.finish(WAIT));
    // The new folder starts its diagnostics at the checkpoint.
    let csv = CsvTable::load(&second.join("diagnostics.csv")).unwrap();
    let time = csv.columns().iter().position(|c| c == "time").unwrap();
    assert_eq!(csv.row(0)[time], saved.time);
}

/// A model whose third step panics.
struct Fragile {
    steps: u64,
}

impl Model for Fragile {
    fn step(&mut self) -> Result<(), String> {
        self.steps += 1;
        if self.steps == 3 {
            panic!("boom at step three");
        }
        Ok(())
    }
    fn finished(&self) -> bool {
        false
    }
    fn progress(&self) -> (f64, u64) {
        (self.steps as f64 * 0.1, self.steps)
    }
    fn sample_interval(&self) -> f64 {
        0.1
    }
    fn diagnostic(&self) -> f64 {
        0.0
    }
    fn parameters(&self) -> (f64, f64) {
        (0.85, 10.0)
    }
    fn set_parameters(&mut self, _: f64, _: f64) -> Result<(), String> {
        Ok(())
    }
    fn after_step(&mut self, _: bool) -> Result<Option<String>, String> {
        Ok(None)
    }
    fn dump_frame(&mut self) -> Result<String, String> {
        Ok("dumped".into())
    }
    fn on_failure(&mut self) -> Option<String> {
        None
    }
    fn capture(&self) -> Snapshot {
        let scene = Scene::load(Path::new("cases/still_water.toml")).unwrap();
        let solver = mps::solver::Solver::from_scene(&scene).unwrap();
        Snapshot {
            step: self.steps,
            ..Snapshot::capture(&solver, "fragile")
        }
    }
}

#[test]
fn a_panicking_step_is_reported_as_a_failed_run() {
    let run = LiveRun::spawn(Fragile { steps: 0 }, Some(1), false).unwrap();
    let failed = wait(&run, "failed", |s| matches!(s.state, RunState::Failed(_)));
    let RunState::Failed(why) = &failed.state else {
        unreachable!()
    };
    assert!(why.contains("boom at step three"), "{why}");
    run.send(Command::Resume);
    wait(&run, "the refusal", |s| {
        s.message.as_deref().is_some_and(|m| m.contains("failed"))
    });
    assert!(run.finish(WAIT), "the thread still quits after a panic");
}

#[test]
fn recording_writes_numbered_frames_every_output_interval() {
    let dir = tempfile::tempdir().unwrap();
    let run = start(dir.path());
    run.send(Command::SetRecording(true));
    run.send(Command::Resume);
    // still_water.toml has no vtk_interval: frames come every output.interval (0.01 s).
    let recorded = wait(&run, "a recorded frame", |s| {
        s.recording && s.message.as_deref().is_some_and(|m| m.contains("recorded"))
    });
    run.send(Command::SetRecording(false));
    run.send(Command::Pause);
    let stopped = wait(&run, "recording stopped", |s| {
        !s.recording && s.state == RunState::Paused
    });
    assert!(run.finish(WAIT));
    assert!(recorded.time >= 0.01 - 1e-9, "t = {}", recorded.time);
    let frame = read_vtu(&dir.path().join("frames/frame_000000.vtu")).unwrap();
    assert_eq!(frame.positions.len(), recorded.positions.len());
    let pvd = PvdCollection::load(&dir.path().join("run.pvd")).unwrap();
    assert!(!pvd.entries().is_empty());
    assert!(pvd.entries().iter().all(|(t, _)| *t <= stopped.time));
}

#[test]
fn an_interrupted_live_run_saves_a_checkpoint_and_stops() {
    // What a signal to the explorer does: the step under way finishes, the
    // state goes to OUT/checkpoint, and the thread ends.
    let dir = tempfile::tempdir().unwrap();
    let run = start(dir.path());
    for _ in 0..2 {
        run.send(Command::Step);
    }
    let stepped = wait(&run, "after two steps", |s| s.step == 2);
    let saved = run.interrupt(WAIT).expect("a checkpoint");
    let path = dir.path().join(mps::checkpoint::FILE_NAME);
    assert!(saved.contains(&path.display().to_string()), "{saved}");
    let restored = mps::checkpoint::load(&path).unwrap();
    assert_eq!(
        (restored.solver.time, restored.solver.step),
        (stepped.time, 2)
    );
}

#[test]
fn a_stop_during_the_settling_ends_the_start_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("cases/still_water.toml").unwrap();
    let text = text.replace("[particles]\n", "[particles]\nsettle_time = 1.0\n");
    let scene = Scene::parse(&text, Path::new("settling.toml")).unwrap();
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let out = dir.path().join("out");
    let options = LiveOptions {
        out: out.clone(),
        overwrite: false,
        threads: Some(1),
        vtk_format: VtkFormat::Binary,
        start_paused: true,
        stop: Some(Arc::clone(&stop)),
    };
    // The signal arrives after the tenth settling step.
    let mut steps = 0;
    let started = LiveRun::start_settling(&scene, &options, &mut |s| {
        steps += 1;
        assert!(s.time < 0.0, "settling steps run before t = 0");
        if steps == 10 {
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    });
    match started {
        Err(mps::run::RunError::InterruptedSettling { time }) => assert!(time < 0.0),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("the run started"),
    }
    assert_eq!(steps, 10);
    assert!(!out.exists(), "the output folder was made");
}
