//! `mps run` end to end: the output folder holds a diagnostics CSV, VTK
//! frames that read back with every particle and field, and a .pvd listing
//! every frame; a diverging run exits with code 3 and keeps its frames plus
//! the last state; the same input and thread count give identical output;
//! options it cannot honour are refused with code 2 before anything is
//! written.

use mps::output::csv::CsvTable;
use mps::output::pvd::PvdCollection;
use mps::output::vtk::read_vtu;
use std::path::Path;
use std::process::{Command, Output};

fn mps(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mps"))
        .args(args)
        .output()
        .expect("the mps binary runs")
}

/// Runs `mps` and fails the test, with its stderr, unless it succeeds.
fn run_ok(args: &[&str]) {
    let result = mps(args);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
}

fn run_still_water(out: &Path, threads: &str) -> Output {
    mps(&[
        "run",
        "cases/still_water.toml",
        "--until",
        "0.02",
        "--vtk-every",
        "0.005",
        "--threads",
        threads,
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn run_writes_frames_that_read_back_and_a_complete_pvd() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let result = run_still_water(&out, "2");
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );

    let pvd = PvdCollection::load(&out.join("run.pvd")).unwrap();
    let mut frames: Vec<_> = std::fs::read_dir(out.join("frames"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    frames.sort();
    // t = 0, 0.005, 0.010, 0.015, 0.020.
    assert_eq!(frames.len(), 5, "{frames:?}");
    let listed: Vec<_> = pvd
        .entries()
        .iter()
        .map(|(_, f)| f.trim_start_matches("frames/").to_string())
        .collect();
    assert_eq!(listed, frames, "the .pvd lists every frame, in order");
    assert!(
        pvd.entries().windows(2).all(|w| w[0].0 < w[1].0),
        "times increase"
    );

    let scene = mps::scene::Scene::load(Path::new("cases/still_water.toml")).unwrap();
    let particles = scene.build_particles().unwrap().len();
    for f in &frames {
        let frame = read_vtu(&out.join("frames").join(f)).unwrap();
        assert_eq!(frame.len(), particles);
        assert_eq!(frame.scalar("pressure").unwrap().len(), particles);
        assert_eq!(frame.vector("velocity").unwrap().len(), particles);
        assert_eq!(frame.int("kind").unwrap().len(), particles);
        let ids = frame.uint("id").unwrap();
        assert!(ids.iter().enumerate().all(|(i, &id)| id as usize == i));
    }

    let csv = CsvTable::load(&out.join("diagnostics.csv")).unwrap();
    let columns = csv.columns();
    for name in mps::run::Recorder::COLUMNS {
        assert!(columns.iter().any(|c| c == name), "missing column {name}");
    }
    for probe in ["p_bottom", "p_mid", "eta", "liquid_x", "liquid_v"] {
        assert!(
            columns.iter().any(|c| c == probe),
            "missing probe column {probe}"
        );
    }
    let time = columns.iter().position(|c| c == "time").unwrap();
    assert!(
        (csv.row(csv.rows() - 1)[time] - 0.02).abs() < 1e-12,
        "ends on --until"
    );
}

#[test]
fn same_input_and_threads_give_identical_output() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    assert!(run_still_water(&a, "2").status.success());
    assert!(run_still_water(&b, "2").status.success());
    for f in std::fs::read_dir(a.join("frames")).unwrap() {
        let name = f.unwrap().file_name();
        let fa = std::fs::read(a.join("frames").join(&name)).unwrap();
        let fb = std::fs::read(b.join("frames").join(&name)).unwrap();
        assert!(fa == fb, "frame {name:?} differs between identical runs");
    }
    let (ca, cb) = (
        CsvTable::load(&a.join("diagnostics.csv")).unwrap(),
        CsvTable::load(&b.join("diagnostics.csv")).unwrap(),
    );
    let wall = ca.columns().iter().position(|c| c == "wall_s").unwrap();
    assert_eq!(ca.rows(), cb.rows());
    for r in 0..ca.rows() {
        for (k, (x, y)) in ca.row(r).iter().zip(cb.row(r)).enumerate() {
            if k != wall {
                assert_eq!(x.to_bits(), y.to_bits(), "row {r} column {k}");
            }
        }
    }
}

#[test]
fn diverging_run_exits_3_and_keeps_its_frames() {
    let dir = tempfile::tempdir().unwrap();
    // A block of water with no walls falls out of its domain.
    let scene = dir.path().join("falling.toml");
    std::fs::write(
        &scene,
        "[domain]\nmin = [0.0, 0.0]\nmax = [0.1, 0.1]\n[particles]\nspacing = 0.01\n\
         [[fluid]]\nshape = \"rectangle\"\nmin = [0.02, 0.02]\nmax = [0.08, 0.08]\n\
         [output]\nend_time = 1.0\nvtk_interval = 0.02\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let result = mps(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(stderr.contains("left the domain"), "{stderr}");
    assert!(out.join("frames/diverged.vtu").exists());
    assert!(out.join("frames/frame_000000.vtu").exists());
    let pvd = PvdCollection::load(&out.join("run.pvd")).unwrap();
    assert_eq!(pvd.entries().last().unwrap().1, "frames/diverged.vtu");
    // Nothing half-written: no temporary files left in the folder.
    for entry in std::fs::read_dir(out.join("frames")).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        assert!(name.ends_with(".vtu"), "stray file {name}");
    }
}

#[test]
fn existing_output_is_not_overwritten_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert!(run_still_water(&out, "1").status.success());
    let second = run_still_water(&out, "1");
    assert_eq!(second.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&second.stderr).contains("--force"));
}

#[test]
fn force_replaces_the_earlier_runs_files_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // A user's own files beside a run's: surveys in `profiles` (one named
    // as a profile is), notes in `frames` and in the folder itself, a .vtu
    // of their own.
    std::fs::create_dir_all(out.join("profiles")).unwrap();
    std::fs::create_dir_all(out.join("frames")).unwrap();
    let kept = [
        "profiles/survey_2024.txt",
        "profiles/survey_2024.csv",
        "profiles/Survey-1.csv",
        "frames/notes.txt",
        "frames/mesh.vtu",
        "frames/frame_final.vtu",
        "notes.md",
    ];
    for name in kept {
        std::fs::write(out.join(name), name).unwrap();
    }
    // They are not an earlier run: the first run goes ahead without --force.
    assert!(run_still_water(&out, "1").status.success());
    // An earlier run's files, some this run would not write again.
    let earlier = [
        "profiles/crest_000.csv",
        "frames/diverged.vtu",
        "frames/dump_00000120.vtu",
        "frames/frame_000099.vtu",
        "frames/.frame_000004.vtu.tmp.4242.7",
    ];
    for name in earlier {
        let text = if name.starts_with("profiles/") {
            "# velocity profile crest at x = 0.1 m (liquid within 0.005 m), requested t = 0 s\n"
        } else {
            "earlier"
        };
        std::fs::write(out.join(name), text).unwrap();
    }
    let refused = run_still_water(&out, "1");
    assert_eq!(refused.status.code(), Some(2));
    let mut args: Vec<&str> = vec![
        "run",
        "cases/still_water.toml",
        "--until",
        "0.01",
        "--vtk-every",
        "0.005",
    ];
    let out_text = out.to_str().unwrap();
    args.extend(["--out", out_text, "--force"]);
    run_ok(&args);
    for name in kept {
        assert_eq!(
            std::fs::read_to_string(out.join(name)).ok().as_deref(),
            Some(name),
            "{name} was touched"
        );
    }
    for name in earlier {
        assert!(!out.join(name).exists(), "{name} was left");
    }
    // The new run's own: three frames (0, 0.005, 0.01 s) and its table.
    let frames: Vec<String> = (0..3).map(|k| format!("frames/frame_{k:06}.vtu")).collect();
    for f in frames
        .iter()
        .map(String::as_str)
        .chain(["diagnostics.csv", "run.pvd"])
    {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(!out.join("frames/frame_000003.vtu").exists());
    let stray: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with(".replaced-"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
}

#[test]
fn a_velocity_profile_is_written_once_at_each_requested_time() {
    // The still-water case with a profile through the middle of the tank at
    // three times; the water is at rest, so every bin is near zero velocity
    // and the bins span the depth.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("cases/still_water.toml").unwrap()
        + "\n[[profile]]\nname = \"mid\"\nx = 0.15\ntimes = [0.0, 0.0101, 0.02]\n";
    let scene = dir.path().join("profiled.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("out");
    run_ok(&[
        "run",
        scene.to_str().unwrap(),
        "--until",
        "0.03",
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut files: Vec<_> = std::fs::read_dir(out.join("profiles"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert_eq!(files, ["mid_000.csv", "mid_001.csv", "mid_002.csv"]);
    let text = std::fs::read_to_string(out.join("profiles/mid_001.csv")).unwrap();
    let mut lines = text.lines();
    let comment = lines.next().unwrap();
    assert!(comment.contains("requested t = 0.0101 s"), "{comment}");
    // Sampled at the first step at or after the requested time.
    let at: f64 = comment
        .split("sampled at t = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    assert!((0.0101..0.0101 + 0.0006).contains(&at), "{at}");
    assert_eq!(lines.next(), Some("y_m,u_m_s,v_m_s,particles"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // 0.15 m of water at l0 = 5 mm: one bin per particle row.
    assert_eq!(rows.len(), 30);
    for r in &rows {
        assert!(r[1].abs() < 0.05 && r[2].abs() < 0.05, "{r:?}");
        assert!(r[3] >= 1.0);
    }
    assert!(rows[0][0] < 0.01 && rows[29][0] > 0.14);
}

/// Still water with its output interval and `[liquid]` table of a test's
/// choosing.
fn still_water_with(dir: &Path, name: &str, interval: &str, liquid: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string("cases/still_water.toml").unwrap();
    assert!(text.contains("\ninterval = 0.01\n"), "the case's interval");
    let text = text.replace("\ninterval = 0.01\n", &format!("\ninterval = {interval}\n"));
    let text = format!("{text}\n[liquid]\n{liquid}\n");
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn an_interval_below_the_clock_resolution_writes_a_row_per_step() {
    // 1e-300 s added to t = 0.001 s does not move it: the schedule must
    // still move on (it spun for ever), writing a row at every step.
    let dir = tempfile::tempdir().unwrap();
    let scene = still_water_with(dir.path(), "tiny.toml", "1e-300", "");
    let out = dir.path().join("out");
    run_ok(&[
        "run",
        scene.to_str().unwrap(),
        "--until",
        "0.005",
        "--vtk-every",
        "1e-300",
        "--out",
        out.to_str().unwrap(),
    ]);
    let csv = CsvTable::load(&out.join("diagnostics.csv")).unwrap();
    let step = csv.columns().iter().position(|c| c == "step").unwrap();
    let steps: Vec<f64> = (0..csv.rows()).map(|r| csv.row(r)[step]).collect();
    assert!(steps.len() > 5, "{steps:?}");
    for (k, s) in steps.iter().enumerate() {
        assert_eq!(*s, k as f64, "a row per step, from step 0: {steps:?}");
    }
    let pvd = PvdCollection::load(&out.join("run.pvd")).unwrap();
    assert_eq!(pvd.entries().len(), steps.len(), "a frame per step");
}

#[test]
fn options_it_cannot_honour_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a_file");
    std::fs::write(&file, "not a folder").unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    let viscous = still_water_with(dir.path(), "viscous.toml", "0.01", "viscosity = 1e9");
    let viscous = viscous.to_str().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["--until", "1e-300"], "solver.dt_min"),
        (&["--until", "-1"], "--until must be a positive time"),
        (
            &["--vtk-every", "-0.5"],
            "--vtk-every must be a positive time",
        ),
        (&["--threads", "0"], "--threads"),
        (&["--threads", "100000"], "--threads"),
        (
            &["--out", file.to_str().unwrap()],
            "is a file, not a folder",
        ),
        (&["--scene", viscous], "the viscous limit"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["run"];
        match extra {
            ["--scene", path] => args.push(path),
            _ => args.push("cases/still_water.toml"),
        }
        if !extra.contains(&"--out") {
            args.extend(["--out", out]);
        }
        if extra[0] != "--scene" {
            args.extend(extra);
        }
        let result = mps(&args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!Path::new(out).exists(), "{args:?} left {out}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a folder");
    // `mps check` knows the first step too, and names the line and field
    // that set it.
    let check = mps(&["check", viscous]);
    assert_eq!(check.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&check.stderr);
    assert!(stderr.contains("shorter than solver.dt_min"), "{stderr}");
    let text = std::fs::read_to_string(viscous).unwrap();
    let line = 1 + text
        .lines()
        .position(|l| l == "viscosity = 1e9")
        .expect("the viscosity line");
    let at = format!("viscous.toml:{line}:13: liquid.viscosity: the first time step");
    assert!(stderr.contains(&at), "{at} in {stderr}");
}

#[test]
fn a_profile_time_after_the_run_is_named_in_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("cases/still_water.toml").unwrap()
        + "\n[[profile]]\nname = \"mid\"\nx = 0.15\ntimes = [0.0, 5.0]\n";
    let scene = dir.path().join("late.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("out");
    let result = mps(&[
        "run",
        scene.to_str().unwrap(),
        "--until",
        "0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning: profile mid: 5 s after the run's end, 0.01 s"),
        "{stderr}"
    );
    let files = std::fs::read_dir(out.join("profiles")).unwrap().count();
    assert_eq!(files, 1, "the profile at 0 s only");
}
