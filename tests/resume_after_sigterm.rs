//! `mps run` killed with SIGTERM mid-way stops after the current step with a
//! checkpoint, exit code 4 and a message saying how to resume; `mps run
//! --resume DIR` then finishes it, and the output equals that of a run never
//! interrupted (same thread count): the final frame and every frame file bit
//! for bit, the .pvd listing each frame once in time order, and every CSV
//! column bit for bit except `wall_s`, which is wall time and cannot repeat;
//! for it the test checks that it continues from the checkpoint instead of
//! restarting at 0.

mod common;

use common::resume::{assert_same_output, wall_column, write_tiny_scene};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn mps() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mps"))
}

fn expect_success(output: Output) {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Lines in `path`, 0 if it does not exist yet.
fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

#[test]
fn a_run_stopped_by_sigterm_resumes_to_the_output_of_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_tiny_scene(dir.path());
    let scene = scene.to_str().unwrap();
    let straight = dir.path().join("straight");
    let cut = dir.path().join("cut");

    let args = ["run", scene, "--threads", "2", "--out"];
    expect_success(
        mps()
            .args(args)
            .arg(&straight)
            .output()
            .expect("the mps binary runs"),
    );

    let mut child = mps()
        .args(args)
        .arg(&cut)
        .args(["--checkpoint-every", "0.05"])
        .stderr(Stdio::piped())
        .spawn()
        .expect("the mps binary starts");
    // The CSV is written only after the signal handlers are installed, so
    // once it has a few rows SIGTERM asks for a checkpoint instead of killing.
    let csv = cut.join("diagnostics.csv");
    let started = Instant::now();
    while lines(&csv) < 8 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be interrupted"
        );
        assert!(started.elapsed() < Duration::from_secs(60), "no CSV rows");
        std::thread::sleep(Duration::from_millis(2));
    }
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(kill.success());
    let stopped = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&stopped.stderr);
    assert_eq!(stopped.status.code(), Some(4), "{stderr}");
    assert!(stderr.contains("interrupted at t = "), "{stderr}");
    let resume_hint = format!("resume with: mps run --resume {}", cut.display());
    assert!(stderr.contains(&resume_hint), "{stderr}");
    assert!(cut.join("checkpoint").is_file());
    let rows_at_stop = lines(&csv) - 1;
    assert!(
        rows_at_stop < lines(&straight.join("diagnostics.csv")) - 1,
        "the run stopped mid-way ({rows_at_stop} rows)"
    );
    let wall_at_stop = *wall_column(&cut).last().unwrap();

    expect_success(
        mps()
            .args(["run", "--resume"])
            .arg(&cut)
            .args(["--threads", "2"])
            .output()
            .expect("the mps binary runs"),
    );
    let frames = assert_same_output(&straight, &cut);
    assert_eq!(frames, 20, "t = 0, 0.02, …, 0.36 and the end 0.37");

    let wall = wall_column(&cut);
    assert!(
        wall.windows(2).all(|w| w[0] <= w[1]),
        "wall_s never goes back: {wall:?}"
    );
    assert!(wall[rows_at_stop] >= wall_at_stop);
}

#[test]
fn a_run_stopped_while_its_layout_settles_exits_4_and_writes_nothing() {
    use std::io::{BufRead, BufReader};
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("cases/still_water.toml").unwrap();
    // Longer than any test waits (the longest settling a scene may ask
    // for, some 10^5 steps): the signal must end it, not the clock.
    let text = text.replace("[particles]\n", "[particles]\nsettle_time = 100.0\n");
    let scene = dir.path().join("settling.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("out");
    let mut child = mps()
        .args(["run", scene.to_str().unwrap(), "--out"])
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .expect("the mps binary starts");
    // The announcement comes after the signal handlers are installed.
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut first = String::new();
    stderr.read_line(&mut first).unwrap();
    assert!(first.contains("settling the layout"), "{first}");
    std::thread::sleep(Duration::from_millis(300));
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(kill.success());
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stderr, &mut rest).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(4), "{rest}");
    assert!(rest.contains("interrupted while settling"), "{rest}");
    assert!(!rest.contains("resume with"), "{rest}");
    assert!(!out.exists(), "nothing is written before t = 0");
}
