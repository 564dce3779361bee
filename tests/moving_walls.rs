//! A wall with a prescribed motion (the wave paddle) moves exactly as its law
//! says, whether the law is a sine or a time series from a file, keeps the
//! water on its side, and drives the water with it.

use mps::particles::{Kind, Vec2};
use mps::scene::Scene;
use mps::solver::Solver;
use std::path::Path;

mod common;

/// The shared paddle flume at l0 = 5 mm (common::paddle_flume), its step
/// set by the Courant condition rather than the default cap of 0.5 ms; the
/// scene is read as if it were a file in `dir`.
fn flume_in(dir: &Path, motion: &str) -> Scene {
    let text = common::paddle_flume(0.005, Some(0.002), motion);
    Scene::parse(&text, &dir.join("flume.toml")).expect("the flume scene loads")
}

fn flume(motion: &str) -> Scene {
    flume_in(Path::new("."), motion)
}

const SINE: &str = "type = \"sine\"\namplitude = 0.01\nperiod = 0.5\nramp_periods = 1.0";

/// Ids of the paddle's particles: the boundary particles left of x = 0.
fn paddle(solver: &Solver) -> Vec<u32> {
    let p = &solver.particles;
    (0..p.len())
        .filter(|&i| p.kind[i].is_boundary() && p.position[i].x < 0.0 && p.position[i].y > 0.0)
        .map(|i| p.id[i])
        .collect()
}

/// The ramped sine of `SINE` and its rate.
fn sine(t: f64) -> (f64, f64) {
    let (a, w, tr) = (0.01, 2.0 * std::f64::consts::PI / 0.5, 0.5);
    let (rho, rho_rate) = if t < tr {
        let k = std::f64::consts::PI / tr;
        (0.5 * (1.0 - (k * t).cos()), 0.5 * k * (k * t).sin())
    } else {
        (1.0, 0.0)
    };
    (
        a * rho * (w * t).sin(),
        a * (rho_rate * (w * t).sin() + rho * w * (w * t).cos()),
    )
}

#[test]
fn a_sine_paddle_moves_exactly_as_its_law_and_the_rest_of_the_walls_stay() {
    let scene = flume(SINE);
    let mut solver = Solver::from_scene(&scene).unwrap();
    let members = paddle(&solver);
    assert!(members.len() > 40, "{} paddle particles", members.len());
    let p = &solver.particles;
    let rest: Vec<Vec2> = members.iter().map(|&id| p.position[id as usize]).collect();
    let bed: Vec<(u32, Vec2)> = (0..p.len())
        .filter(|&i| p.kind[i].is_boundary() && !members.contains(&p.id[i]))
        .map(|i| (p.id[i], p.position[i]))
        .collect();
    let mut max_offset = 0.0f64;
    while solver.time < 0.6 {
        solver.step().unwrap();
        let at = solver.particles.index_by_id();
        let (d, rate) = sine(solver.time);
        max_offset = max_offset.max(d.abs());
        for (&id, r0) in members.iter().zip(&rest) {
            let i = at[id as usize];
            let r = solver.particles.position[i];
            assert!(
                (r - (r0 + Vec2::new(d, 0.0))).norm() < 1e-12,
                "t = {}",
                solver.time
            );
            assert!((solver.particles.velocity[i] - Vec2::new(rate, 0.0)).norm() < 1e-12);
        }
        for &(id, r) in &bed {
            assert_eq!(solver.particles.position[at[id as usize]], r);
        }
        // No water behind the paddle face (its first layer is l0/2 behind it).
        let face = d;
        let p = &solver.particles;
        let behind = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Liquid && p.position[i].x < face - 0.5 * 0.005)
            .count();
        assert_eq!(behind, 0, "water behind the paddle at t = {}", solver.time);
    }
    assert!(max_offset > 0.009, "the paddle reached {max_offset} m");
}

#[test]
fn a_paddle_pushes_the_water_and_makes_a_wave() {
    let mut solver = Solver::from_scene(&flume(SINE)).unwrap();
    // The first forward stroke peaks at t = 0.5 s (ramp end): the water in
    // front of the paddle rises above its still level of 0.06 m.
    let mut highest = 0.0f64;
    while solver.time < 0.45 {
        solver.step().unwrap();
        let p = &solver.particles;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Liquid && p.position[i].x < 0.03 {
                highest = highest.max(p.position[i].y);
            }
        }
    }
    // Particles of the top row sit at 0.0575 m in still water.
    assert!(
        highest > 0.0575 + 0.003,
        "highest water by the paddle {highest} m"
    );
}

#[test]
fn a_paddle_driven_by_a_time_series_follows_it() {
    // The same sine sampled every 5 ms in a file: the wall follows the
    // piecewise-linear interpolation, within its error of the sine.
    let mut rows = String::from("time_s,displacement_m\n");
    for k in 0..=200 {
        let t = k as f64 * 0.005;
        rows.push_str(&format!("{t},{}\n", sine(t).0));
    }
    // The path is relative to the scene file's folder.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("paddle.csv"), rows).unwrap();
    let scene = flume_in(dir.path(), "type = \"file\"\npath = \"paddle.csv\"");
    let mut solver = Solver::from_scene(&scene).unwrap();
    let members = paddle(&solver);
    let rest = solver.particles.position[members[0] as usize];
    let mut worst = 0.0f64;
    while solver.time < 0.6 {
        solver.step().unwrap();
        let at = solver.particles.index_by_id();
        let d = solver.particles.position[at[members[0] as usize]].x - rest.x;
        worst = worst.max((d - sine(solver.time).0).abs());
    }
    // Linear interpolation of a 0.01 m sine sampled every 5 ms is off by
    // at most A ω² h² / 8 = 4.9e-6 m.
    assert!(worst < 6e-6, "{worst}");
}

#[test]
fn a_run_with_a_motion_file_resumes_from_another_folder() {
    // The scene names its motion file beside itself; the run starts in the
    // scene's folder with a relative path, and resumes from elsewhere.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("paddle.csv"), "0.0,0.0\n1.0,0.01\n").unwrap();
    let scene = common::paddle_flume(0.01, None, "type = \"file\"\npath = \"paddle.csv\"");
    std::fs::write(dir.path().join("flume.toml"), scene).unwrap();
    let mps = || std::process::Command::new(env!("CARGO_BIN_EXE_mps"));
    let first = mps()
        .current_dir(dir.path())
        .args([
            "run",
            "flume.toml",
            "--until",
            "0.004",
            "--checkpoint-every",
            "0.002",
        ])
        .args(["--threads", "1", "--out", "run"])
        .output()
        .unwrap();
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let elsewhere = tempfile::tempdir().unwrap();
    let resumed = mps()
        .current_dir(elsewhere.path())
        .arg("run")
        .arg("--resume")
        .arg(dir.path().join("run"))
        .args(["--until", "0.008", "--threads", "1"])
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
}
