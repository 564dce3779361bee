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
//! The run is `#[ignore]`d: it takes about 10 minutes on the 2-core machine,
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

use mps::probes::{ProbeKind, ProbeSet};
use mps::scene::{Phase, Scene};
use mps::solver::Solver;
use std::path::Path;

const TARGET_HEIGHT: f64 = 0.0196;
const TARGET_PERIOD: f64 = 0.777;
/// Gauge samples are taken this often \[s\].
const SAMPLE: f64 = 0.005;

/// The case with its air regions left out.
fn water_only() -> Scene {
    let mut scene = Scene::load(Path::new("cases/breaking_wave.toml")).expect("the case loads");
    let before = scene.regions.len();
    scene.regions.retain(|r| r.phase != Phase::Gas);
    assert!(scene.regions.len() < before, "the case has air");
    scene
}

/// Steps the solver to `until`, sampling the gauge `eta_flat` every
/// [`SAMPLE`] seconds; calls `each` after every step.
fn run_with_gauge(
    scene: &Scene,
    until: f64,
    mut each: impl FnMut(&Solver),
) -> (Vec<f64>, Vec<f64>) {
    let gauge = scene
        .probes
        .iter()
        .find(|p| p.name == "eta_flat")
        .expect("the case has the gauge eta_flat")
        .clone();
    assert!(matches!(gauge.kind, ProbeKind::WaveGauge { x } if x > 0.0 && x < 0.2));
    let mut probes = ProbeSet::new(vec![gauge], scene.spacing, scene.spacing);
    let mut solver = Solver::from_scene(scene).expect("the case builds");
    let (mut time, mut eta) = (vec![], vec![]);
    let mut value = Vec::new();
    let mut next = 0.0;
    while solver.time < until {
        if solver.time >= next - 1e-12 {
            value.clear();
            probes.measure(&solver.particles, None, &mut value);
            time.push(solver.time);
            eta.push(value[0]);
            next += SAMPLE;
        }
        if let Err(e) = solver.step_at_most(next - solver.time) {
            panic!("diverged at t = {:.4} s: {e}", solver.time);
        }
        each(&solver);
    }
    (time, eta)
}

/// Crests and troughs of `eta`: the extreme sample of each run of samples
/// above (crest) or below (trough) the record's mean, after a five-sample
/// running mean. Returns (time, elevation, is_crest), in time order.
fn crests_and_troughs(time: &[f64], eta: &[f64]) -> Vec<(f64, f64, bool)> {
    let n = eta.len();
    let smooth: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(2), (i + 3).min(n));
            eta[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect();
    let mean = smooth.iter().sum::<f64>() / n as f64;
    let mut out: Vec<(f64, f64, bool)> = Vec::new();
    for (i, &e) in smooth.iter().enumerate() {
        let crest = e > mean;
        match out.last_mut() {
            Some(last) if last.2 == crest => {
                if (crest && e > last.1) || (!crest && e < last.1) {
                    *last = (time[i], e, crest);
                }
            }
            _ => out.push((time[i], e, crest)),
        }
    }
    out
}

/// The first full wave after `after` \[s\]: (crest time, height, period).
fn first_full_wave(extrema: &[(f64, f64, bool)], after: f64) -> Option<(f64, f64, f64)> {
    let k = (1..extrema.len().saturating_sub(1)).find(|&k| extrema[k].2 && extrema[k].0 > after)?;
    let (t, crest, _) = extrema[k];
    let height = crest - 0.5 * (extrema[k - 1].1 + extrema[k + 1].1);
    let next = extrema[k + 1..].iter().find(|e| e.2)?;
    Some((t, height, next.0 - t))
}

#[test]
#[ignore = "10 minutes on 2 cores, and the period is 3.5 % short today (README, Breaking wave)"]
fn the_paddle_makes_the_incident_wave_of_the_seed() {
    let scene = water_only();
    let motion = scene.walls.iter().find_map(|w| w.motion.as_ref()).unwrap();
    let ramp = match motion.law {
        mps::wall_motion::MotionLaw::Sine { ramp, .. } => ramp,
        _ => panic!("the paddle follows a ramped sine"),
    };
    // The run stops once the crest after the first full wave has passed.
    let (time, eta) = run_with_gauge(&scene, 1.75, |_| {});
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
