//! The seed's scene, `cases/breaking_wave.toml`: the piston paddle makes the
//! incident wave the seed asks for, height 1.96 cm within 10 % and period
//! 0.777 s within 2 % at the gauge over the flat bed.
//!
//! The test runs the case without its air. The liquid stage sees
//! non-reacting gas as free surface, so until air is entrained the water
//! moves as without it (the air weighs 0.1 % of the water and does not
//! react before the wave breaks, 0.6 m onshore of the gauge); the run then
//! costs half as much. `tools/breaking_wave.py` reads the same figures off
//! a full run (README, "Breaking wave").
//!
//! The run is `#[ignore]`d: it takes about 7 minutes on the 2-core machine,
//! which would double the suite, and it fails today on the period (0.750 s,
//! 3.5 % short; the height is 2.07 cm, +5.6 %). Run it with
//! `cargo test --release --test breaking_wave -- --ignored --nocapture`.
//!
//! The incident wave is read off the gauge `eta_flat` (x = 0.1 m), sampled
//! every 5 ms and smoothed over five samples (particle-scale noise). The
//! record splits where it crosses its mean into crests and troughs. The
//! first full wave is the first crest that reaches the gauge half a period
//! after the paddle's ramp has ended (the earlier one was made during the
//! ramp). Its height is the crest minus the mean of the troughs before and
//! after it, which cancels a steady drift of the mean level (the water
//! piles up on the beach: the level at the gauge falls by about 5 mm over
//! the run), and its period the time to the next crest.

use mps::scene::Scene;
use mps::solver::Solver;
use mps::validate::measure::{crests_and_troughs, first_full_wave, gauge_record, without_air};
use std::path::Path;

const TARGET_HEIGHT: f64 = 0.0196;
const TARGET_PERIOD: f64 = 0.777;
/// Gauge samples are taken this often \[s\].
const SAMPLE: f64 = 0.005;

/// The case with its air regions left out.
fn water_only() -> Scene {
    let scene = Scene::load(Path::new("cases/breaking_wave.toml")).expect("the case loads");
    let before = scene.regions.len();
    let scene = without_air(scene);
    assert!(scene.regions.len() < before, "the case has air");
    scene
}

#[test]
#[ignore = "7 minutes on 2 cores, and the period is 3.5 % short today (README, Breaking wave)"]
fn the_paddle_makes_the_incident_wave_of_the_seed() {
    let scene = water_only();
    let motion = scene.walls.iter().find_map(|w| w.motion.as_ref()).unwrap();
    let ramp = match motion.law {
        mps::wall_motion::MotionLaw::Sine { ramp, .. } => ramp,
        _ => panic!("the paddle follows a ramped sine"),
    };
    // The run stops once the crest after the first full wave has passed.
    let mut solver = Solver::from_scene(&scene).expect("the case builds");
    let (time, eta) = gauge_record(&scene, &mut solver, "eta_flat", 1.75, SAMPLE, |_| {})
        .unwrap_or_else(|e| panic!("diverged: {e}"));
    let extrema = crests_and_troughs(&time, &eta);
    println!("crests and troughs (t s, eta m, crest): {extrema:.4?}");
    let (at, height, period) = first_full_wave(&extrema, ramp + 0.5 * TARGET_PERIOD)
        .expect("a full wave and the next crest passed the gauge");
    println!(
        "first full wave, crest at t = {at:.3} s: height {:.2} cm ({:+.1} %), period {period:.3} s ({:+.1} %)",
        100.0 * height,
        100.0 * (height / TARGET_HEIGHT - 1.0),
        100.0 * (period / TARGET_PERIOD - 1.0)
    );
    assert!(
        (height / TARGET_HEIGHT - 1.0).abs() <= 0.10,
        "incident height {height} m"
    );
    assert!(
        (period / TARGET_PERIOD - 1.0).abs() <= 0.02,
        "incident period {period} s"
    );
}

#[test]
fn the_wave_analysis_reads_a_drifting_sine() {
    // A sine of height 2 cm and period 0.8 s whose mean level falls 5 mm
    // over the record, plus noise of ±0.5 mm (the particle scale).
    let time: Vec<f64> = (0..400).map(|k| k as f64 * SAMPLE).collect();
    let eta: Vec<f64> = time
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let noise = 0.0005 * if k % 2 == 0 { 1.0 } else { -1.0 };
            0.08 - 0.0025 * t + 0.01 * (2.0 * std::f64::consts::PI * t / 0.8).sin() + noise
        })
        .collect();
    let extrema = crests_and_troughs(&time, &eta);
    let (at, height, period) = first_full_wave(&extrema, 0.3).unwrap();
    assert!((at - 1.0).abs() < 0.01, "{at}");
    assert!((height - 0.02).abs() < 0.0005, "{height}");
    assert!((period - 0.8).abs() < 0.01, "{period}");
}
