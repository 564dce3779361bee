//! In-process checkpoint and resume, at 2 threads throughout:
//! - a run stopped through its stop flag and resumed writes the same output
//!   as a straight run (all CSV columns but `wall_s`, the .pvd, every frame);
//! - so does a run killed without a final checkpoint: resuming from an older
//!   periodic checkpoint drops the rows, .pvd entries and frames written after
//!   it and writes them again, identically;
//! - `checkpoint::save` / `load` (the explorer's API) restore a solver whose
//!   next steps are bit-identical to the original's, with changed settings kept;
//! - a finished run with a checkpoint can be extended with a later end time.

mod common;

use common::resume::{assert_same_output, write_tiny_scene};
use common::with_threads;
use mps::checkpoint;
use mps::output::vtk::VtkFormat;
use mps::run::{Checkpointing, RunError, RunOptions, resume, run, run_checkpointed};
use mps::scene::Scene;
use mps::solver::Solver;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The bits of everything a step carries forward: positions, velocities,
/// pressures, number density and, with gas, the gas-stage pressure.
fn state_bits(s: &Solver) -> Vec<u64> {
    let p = &s.particles;
    let gas: &[f64] = s.gas.as_ref().map_or(&[], |g| &g.pressure);
    p.position
        .iter()
        .chain(&p.velocity)
        .flat_map(|v| [v.x.to_bits(), v.y.to_bits()])
        .chain(p.pressure.iter().map(|v| v.to_bits()))
        .chain(s.number_density.iter().map(|v| v.to_bits()))
        .chain(gas.iter().map(|v| v.to_bits()))
        .collect()
}

fn options(scene: &Scene, out: &Path) -> RunOptions {
    RunOptions {
        until: scene.output.end_time,
        out: out.to_path_buf(),
        vtk_every: scene.output.vtk_interval,
        vtk_format: VtkFormat::Binary,
        overwrite: false,
    }
}

fn straight_run(scene: &Scene, out: &Path) {
    with_threads(2, || run(scene, &options(scene, out), &mut |_| {})).unwrap();
}

/// Runs with periodic checkpoints; `on_step` may raise the stop flag.
fn stoppable_run(
    scene: &Scene,
    out: &Path,
    every: Option<f64>,
    on_step: &mut (dyn FnMut(&Solver, &AtomicBool) + Send),
) -> Result<mps::run::RunSummary, RunError> {
    let stop = Arc::new(AtomicBool::new(false));
    let checkpointing = Checkpointing {
        every,
        stop: Some(Arc::clone(&stop)),
    };
    with_threads(2, || {
        run_checkpointed(scene, &options(scene, out), &checkpointing, &mut |s| {
            on_step(s, &stop)
        })
    })
}

fn resume_to_end(dir: &Path) -> mps::run::RunSummary {
    with_threads(2, || {
        resume(dir, None, &Checkpointing::default(), &mut |_| {})
    })
    .unwrap()
}

#[test]
fn a_stopped_run_resumes_to_the_straight_output() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::load(&write_tiny_scene(dir.path())).unwrap();
    let (straight, cut) = (dir.path().join("straight"), dir.path().join("cut"));
    straight_run(&scene, &straight);

    let result = stoppable_run(&scene, &cut, None, &mut |s, stop| {
        if s.time > 0.13 {
            stop.store(true, Ordering::Relaxed);
        }
    });
    let Err(RunError::Interrupted {
        checkpoint, time, ..
    }) = result
    else {
        panic!("expected an interruption, got {result:?}");
    };
    assert_eq!(checkpoint, cut.join("checkpoint"));
    assert!(
        time > 0.13 && time < 0.14,
        "stopped after the step in progress"
    );

    let summary = resume_to_end(&cut);
    assert_eq!(summary.time, scene.output.end_time);
    assert_same_output(&straight, &cut);
}

#[test]
fn a_run_killed_after_a_periodic_checkpoint_resumes_without_duplicates() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::load(&write_tiny_scene(dir.path())).unwrap();
    let (straight, cut) = (dir.path().join("straight"), dir.path().join("cut"));
    straight_run(&scene, &straight);

    // Keep the checkpoint written at t ≈ 0.05, let the run go on to 0.2 and
    // then put the old checkpoint back: as if the run had been killed (SIGKILL,
    // power loss) at 0.2 with only the periodic checkpoint on disk.
    let saved = dir.path().join("checkpoint_at_0.05");
    let result = stoppable_run(&scene, &cut, Some(0.05), &mut |s, stop| {
        if s.time > 0.06 && !saved.exists() {
            std::fs::copy(cut.join("checkpoint"), &saved).unwrap();
        }
        if s.time > 0.2 {
            stop.store(true, Ordering::Relaxed);
        }
    });
    assert!(matches!(result, Err(RunError::Interrupted { .. })));
    std::fs::rename(&saved, cut.join("checkpoint")).unwrap();
    let old = checkpoint::load(&cut.join("checkpoint")).unwrap();
    let progress = old.progress.unwrap();
    let rows_on_disk = std::fs::read_to_string(cut.join("diagnostics.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert!(
        (progress.csv_rows as usize) < rows_on_disk && progress.frames < 10,
        "rows and frames after the checkpoint exist before the resume"
    );

    resume_to_end(&cut);
    assert_same_output(&straight, &cut);
}

#[test]
fn a_loaded_checkpoint_steps_exactly_like_the_saved_solver() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::load(&write_tiny_scene(dir.path())).unwrap();
    with_threads(2, || {
        let mut original = Solver::from_scene(&scene).unwrap();
        for _ in 0..30 {
            original.step().unwrap();
        }
        // Settings changed at run time (as the explorer does) must survive.
        original.two_phase.beta_at = 0.9;
        original.settings.courant = 0.15;
        let path = dir.path().join("explorer.checkpoint");
        checkpoint::save(&path, &original, &scene, None).unwrap();
        let restored = checkpoint::load(&path).unwrap();
        assert!(restored.progress.is_none());
        assert_eq!(restored.scene, scene);
        let mut copy = restored.solver;
        assert_eq!(copy.settings, original.settings);
        assert_eq!(copy.two_phase, original.two_phase);
        assert_eq!((copy.time, copy.step), (original.time, original.step));
        assert_eq!(copy.last_report, original.last_report);
        for _ in 0..30 {
            let (a, b) = (original.step().unwrap(), copy.step().unwrap());
            assert_eq!(a.dt.to_bits(), b.dt.to_bits());
            assert_eq!(a.cg_iterations, b.cg_iterations);
        }
        assert!(
            state_bits(&original) == state_bits(&copy),
            "states differ after 30 steps"
        );
    });
}

#[test]
fn a_finished_run_extends_to_a_later_end_time() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::load(&write_tiny_scene(dir.path())).unwrap();
    let out = dir.path().join("run");
    let mut short = options(&scene, &out);
    short.until = 0.1;
    let checkpointing = Checkpointing {
        every: Some(1.0),
        stop: None,
    };
    with_threads(2, || {
        run_checkpointed(&scene, &short, &checkpointing, &mut |_| {})
    })
    .unwrap();
    let rows_before = mps::output::csv::CsvTable::load(&out.join("diagnostics.csv"))
        .unwrap()
        .rows();
    let summary = with_threads(2, || {
        resume(&out, Some(0.15), &Checkpointing::default(), &mut |_| {})
    })
    .unwrap();
    assert_eq!(summary.time, 0.15);
    let csv = mps::output::csv::CsvTable::load(&out.join("diagnostics.csv")).unwrap();
    assert_eq!(csv.rows(), rows_before + 5, "rows at 0.11 … 0.15");
    let times: Vec<f64> = (0..csv.rows()).map(|r| csv.row(r)[1]).collect();
    assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
}

/// Steps `scene` `warmup` times, saves a checkpoint, loads it, lets
/// `inspect(saved, loaded)` check the two, and checks that both solvers then
/// take 20 identical steps.
fn checkpoint_steps_exactly(
    scene: &Scene,
    warmup: usize,
    inspect: impl Fn(&Solver, &Solver) + Sync,
) {
    let dir = tempfile::tempdir().unwrap();
    with_threads(2, || {
        let mut original = Solver::from_scene(scene).unwrap();
        for _ in 0..warmup {
            original.step().unwrap();
        }
        let path = dir.path().join("state.checkpoint");
        checkpoint::save(&path, &original, scene, None).unwrap();
        let mut copy = checkpoint::load(&path).unwrap().solver;
        inspect(&original, &copy);
        for _ in 0..20 {
            let (a, b) = (original.step().unwrap(), copy.step().unwrap());
            assert_eq!(a, b);
        }
        assert!(
            state_bits(&original) == state_bits(&copy),
            "states differ after 20 steps"
        );
    });
}

#[test]
fn a_two_phase_checkpoint_steps_exactly_like_the_saved_solver() {
    // The gas stage carries its pressure from step to step (warm start and
    // the linearisation of eq. 12): a checkpoint must restore it.
    let scene = Scene::load(Path::new("cases/two_layer_at_rest.toml")).unwrap();
    checkpoint_steps_exactly(&scene, 20, |original, copy| {
        let (a, b) = (original.gas.as_ref().unwrap(), copy.gas.as_ref().unwrap());
        assert_eq!(a.settings, b.settings);
        assert_eq!(a.pressure, b.pressure);
        assert_eq!(a.reacting, b.reacting);
    });
}

#[test]
fn a_checkpoint_with_a_reacting_hold_steps_exactly_like_the_saved_solver() {
    // The hold reads the previous step's reacting marks: a checkpoint must
    // carry them and the setting.
    let mut scene = Scene::load(Path::new("cases/bubble_at_rest.toml")).unwrap();
    scene.two_phase.reacting_hold = 7.0;
    checkpoint_steps_exactly(&scene, 20, |original, copy| {
        assert_eq!(copy.two_phase.reacting_hold, 7.0);
        let (a, b) = (original.gas.as_ref().unwrap(), copy.gas.as_ref().unwrap());
        assert!(a.reacting.iter().any(|&r| r), "the bubble has reacting gas");
        assert_eq!(a.reacting, b.reacting);
    });
}

#[test]
fn a_sealed_pocket_checkpoint_steps_exactly_like_the_saved_solver() {
    // The next liquid stage reads the pocket's pressure from the last gas
    // stage: a checkpoint must carry it.
    let scene = Scene::load(Path::new("cases/air_pocket.toml")).unwrap();
    checkpoint_steps_exactly(&scene, 40, |original, _| {
        let gas = original.gas.as_ref().unwrap();
        assert!(
            gas.sealed_pressure
                .iter()
                .any(|p| p.is_finite() && *p > 1.0),
            "the pocket should be sealed and pressurised after 40 steps"
        );
    });
}

#[test]
fn a_surface_tension_checkpoint_steps_exactly_like_the_saved_solver() {
    let text = r#"name = "drop"
gravity = [0.0, 0.0]

[domain]
min = [-0.03, -0.03]
max = [0.03, 0.03]

[particles]
spacing = 0.001

[physics]
surface_tension = 0.5

[[fluid]]
shape = "circle"
center = [0.0, 0.0]
radius = 0.008
velocity = [0.01, 0.0]
"#;
    let scene = Scene::parse(text, Path::new("drop.toml")).unwrap();
    checkpoint_steps_exactly(&scene, 20, |_, _| {});
}

#[test]
fn a_moving_paddle_checkpoint_steps_exactly_like_the_saved_solver() {
    // The paddle's law comes back from the stored scene text and its place
    // from the stored particles; a loaded solver that lost either would put
    // the paddle elsewhere.
    let text = common::paddle_flume(
        0.01,
        None,
        "type = \"piston\"\nwave_height = 0.01\nperiod = 0.5\ndepth = 0.06\nramp_periods = 0.2",
    );
    let scene = Scene::parse(&text, Path::new("paddle.toml")).unwrap();
    checkpoint_steps_exactly(&scene, 40, |original, copy| {
        assert!(!copy.moving_walls.is_empty());
        assert_eq!(original.moving_walls, copy.moving_walls);
        let moved = original
            .moving_walls
            .states(original.time)
            .next()
            .unwrap()
            .0;
        assert!(
            moved.x > 1e-4,
            "the paddle should have moved by now: {moved}"
        );
    });
}
