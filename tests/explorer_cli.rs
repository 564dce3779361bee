//! `mps [CASE]` before the explorer opens: a bad scene is reported with its
//! file, line and column and exit code 2 without a byte written to the
//! terminal; without a terminal the explorer refuses and creates no output;
//! `mps run` and `mps check` still parse as subcommands.

use std::process::{Command, Output, Stdio};

fn mps(args: &[&str], dir: &std::path::Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mps"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .expect("the mps binary runs")
}

#[test]
fn a_bad_scene_is_reported_before_the_terminal_is_touched() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = mps(&["tests/fixtures/bad/negative_spacing.toml"], root);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("tests/fixtures/bad/negative_spacing.toml:8:11: particles.spacing"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty(), "no escape sequences on stdout");
}

#[test]
fn the_default_scene_is_the_breaking_wave_and_opens_away_from_the_repository() {
    // A folder without cases/: the copy built into the binary is laid out
    // and checked, so what stops the explorer is the missing terminal, not
    // a missing file; nothing is written.
    let dir = tempfile::tempdir().unwrap();
    let out = mps(&[], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("opening the copy built into mps"),
        "{stderr}"
    );
    assert!(stderr.contains("the explorer needs a terminal"), "{stderr}");
    // The scene it names is the breaking wave's.
    assert!(stderr.contains("cases/breaking_wave.toml"), "{stderr}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn a_bad_checkpoint_is_reported_before_the_terminal_is_touched() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("checkpoint");
    std::fs::write(&path, b"not a checkpoint at all").unwrap();
    let out = mps(&["--load", path.to_str().unwrap()], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("{}: not an mps checkpoint", path.display())),
        "{stderr}"
    );
    assert!(out.stdout.is_empty(), "no escape sequences on stdout");
    assert!(!dir.path().join("out").exists(), "nothing written");
}

#[test]
fn without_a_terminal_the_explorer_refuses_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let case = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/still_water.toml");
    let out = mps(&[case.to_str().unwrap()], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("needs a terminal"), "{stderr}");
    assert!(out.stdout.is_empty());
    assert!(
        !dir.path().join("out").exists(),
        "no output folder was made"
    );
}

#[test]
fn subcommands_still_parse() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let check = mps(&["check", "cases/still_water.toml"], root);
    assert!(check.status.success());
    assert!(String::from_utf8_lossy(&check.stdout).contains("scene      still water"));
    let run = mps(&["run", "tests/fixtures/bad/negative_spacing.toml"], root);
    assert_eq!(run.status.code(), Some(2));
}

#[test]
fn a_scene_whose_first_step_is_below_dt_min_is_reported_before_the_terminal_is_touched() {
    let dir = tempfile::tempdir().unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("cases/still_water.toml")).unwrap();
    // Its first step, 0.2 l0^2 / nu, would be 5e-12 s, under dt_min.
    let scene = dir.path().join("viscous.toml");
    std::fs::write(&scene, format!("{text}\n[liquid]\nviscosity = 1e9\n")).unwrap();
    let out = mps(&[scene.to_str().unwrap()], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("shorter than solver.dt_min"), "{stderr}");
    assert!(out.stdout.is_empty(), "no escape sequences on stdout");
    assert!(!dir.path().join("out").exists());
}
