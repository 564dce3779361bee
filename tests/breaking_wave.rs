//! The seed's scene, `cases/breaking_wave.toml`: the piston paddle makes the
//! incident wave the seed asks for, height 1.96 cm within 10 % and period
//! 0.777 s within 2 % at the gauge over the flat bed.
//!
//! The test runs the case without its air. The liquid stage sees
//! non-reacting gas as free surface, so until air is entrained the water
//! moves nearly as without it (the air weighs 0.1 % of the water and
//! hardly reacts before the wave breaks, 0.6 m onshore of the gauge: 0.24
//! reacting particles on average over 1.0-1.5 s); the run then costs half
//! as much. `tools/breaking_wave.py` reads the same figures off
//! a full run (README, "Breaking wave").
//!
//! The run is `#[ignore]`d: it takes about 5 minutes on the 2-core machine,
//! which would nearly double the suite. Run it with `cargo test --release
//! --test breaking_wave -- --ignored the_paddle --nocapture` (README,
//! "Incident wave", for today's figures). The second test runs the full
//! case with its air (about 9 minutes; `-- --ignored the_plunging`).
//!
//! The incident wave is read off the gauge `eta_flat` (x = 0.1 m, a disc
//! of 3 l0, `src/probes/wave_gauge.rs`), sampled every 5 ms, by
//! [`incident_wave`]: the full waves are the crests that reach the gauge
//! half a period after the paddle's ramp has ended (the earlier one was
//! made during the ramp) with a whole trough on either side. Their height
//! is the mean over them of crest minus the mean of the troughs before and
//! after, which cancels a steady drift of the mean level (the water piles
//! up on the beach: the level at the gauge falls by about 5 mm over the
//! run). Their period is the record's peak period: that of the periodic
//! wave (a fundamental and two harmonics, with a drifting mean level) that
//! fits the record after the ramp best. One wave's reading scattered
//! between realizations of the run as widely as the bounds; the first two
//! waves scatter half as much in height, and the whole record a third as
//! much in period (README).

use mps::output::csv::CsvTable;
use mps::particles::Kind;
use mps::scene::Scene;
use mps::solver::Solver;
use mps::validate::measure::{after_the_ramp, gauge_record, without_air};
use mps::validate::wave_record::{full_waves, incident_wave, peak_period};
use std::collections::BTreeSet;
use std::path::Path;

const TARGET_HEIGHT: f64 = 0.0196;
const TARGET_PERIOD: f64 = 0.777;
/// Gauge samples are taken this often \[s\].
const SAMPLE: f64 = 0.005;
/// The record: the crests of the first two full waves pass at about 0.87 s
/// and 1.68 s; the trough after the second is whole once the record rises
/// back through its mean, at about 2.25 s.
const RECORD: f64 = 2.4;
/// The full waves the record must hold.
const WAVES: usize = 2;

/// The case with its air regions left out.
fn water_only() -> Scene {
    let scene = Scene::load(Path::new("cases/breaking_wave.toml")).expect("the case loads");
    let before = scene.regions.len();
    let scene = without_air(scene);
    assert!(scene.regions.len() < before, "the case has air");
    scene
}

#[test]
#[ignore = "5 minutes on 2 cores (README, Incident wave)"]
fn the_paddle_makes_the_incident_wave_of_the_seed() {
    let scene = water_only();
    let mut solver = Solver::start(&scene).expect("the case builds and settles");
    let (time, eta) = gauge_record(&scene, &mut solver, "eta_flat", RECORD, SAMPLE, |_| {})
        .unwrap_or_else(|e| panic!("diverged: {e}"));
    let incident = incident_wave(&time, &eta, after_the_ramp(&scene))
        .expect("a full wave and its period passed the gauge");
    for wave in &incident.waves {
        println!(
            "full wave, crest at t = {:.3} s: height {:.2} cm, zero-up-crossing period {}",
            wave.crest_time,
            100.0 * wave.height,
            wave.period.map_or("-".into(), |p| format!("{p:.3} s"))
        );
    }
    let (height, period) = (incident.height, incident.period.expect("a peak period"));
    println!(
        "incident wave over {} full waves: height {:.2} cm ({:+.1} %), \
         peak period {period:.4} s ({:+.2} %)",
        incident.waves.len(),
        100.0 * height,
        100.0 * (height / TARGET_HEIGHT - 1.0),
        100.0 * (period / TARGET_PERIOD - 1.0)
    );
    assert_eq!(incident.waves.len(), WAVES, "full waves in the record");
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
    let wave = full_waves(&time, &eta, 0.3)[0];
    assert!((wave.crest_time - 1.0).abs() < 0.01, "{wave:?}");
    assert!((wave.height - 0.02).abs() < 0.0005, "{wave:?}");
    let period = wave.period.unwrap();
    assert!((period - 0.8).abs() < 0.005, "{period}");
}

#[test]
fn the_wave_analysis_times_a_steep_front_at_its_crossings() {
    // A wave whose front rises in a third of the period and whose back falls
    // in two thirds (as the record at the gauge shows), its crests jittered
    // by a millimetre: the crest-to-crest time moves, the up-crossings do not.
    let (period, height) = (0.8, 0.02);
    let time: Vec<f64> = (0..500).map(|k| k as f64 * SAMPLE).collect();
    let eta: Vec<f64> = time
        .iter()
        .map(|&t| {
            let crest = (t / period).fract() > 0.25 && (t / period).fract() < 0.45;
            let jitter = if crest && (t / period) as usize % 2 == 1 {
                0.001
            } else {
                0.0
            };
            steep_wave(period, height, t) + jitter * (t * 40.0).sin()
        })
        .collect();
    let wave = full_waves(&time, &eta, 0.5)[0];
    let period_read = wave.period.unwrap();
    assert!((period_read - period).abs() < 0.005, "{wave:?}");
    assert!((wave.height - height).abs() < 0.0015, "{wave:?}");
    // A record that ends before the crest after the next has passed: the
    // height, but no period.
    let short = full_waves(&time[..400], &eta[..400], 0.5)[0];
    assert_eq!(short.height, wave.height);
    assert!(short.period.is_none(), "{short:?}");
}

/// The steep-fronted wave of [`the_wave_analysis_times_a_steep_front_at_its_crossings`]
/// without its jitter: the front rises in a third of the period.
fn steep_wave(period: f64, height: f64, t: f64) -> f64 {
    let phase = (t / period).fract();
    let rise = 1.0 / 3.0;
    let shape = if phase < rise {
        -(std::f64::consts::PI * phase / rise).cos()
    } else {
        (std::f64::consts::PI * (phase - rise) / (1.0 - rise)).cos()
    };
    0.08 + 0.5 * height * shape
}

#[test]
fn the_peak_period_is_the_period_of_a_steep_drifting_rough_wave() {
    // Not a sine: its harmonics must not pull the fit of the fundamental
    // off over a record of a few periods, nor must the mean level's fall or
    // a roughness of ±0.5 mm that repeats every three samples.
    let (period, height) = (0.8, 0.02);
    let time: Vec<f64> = (0..1000).map(|k| k as f64 * SAMPLE).collect();
    let eta: Vec<f64> = time
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let rough = 0.0005 * [1.0, -1.0, 0.0][k % 3];
            steep_wave(period, height, t) - 0.0025 * t + rough
        })
        .collect();
    // Over 2.4 periods, as the test's record after the ramp.
    let read = peak_period(&time[..480], &eta[..480], 0.5, 0.75).unwrap();
    assert!((read / period - 1.0).abs() < 1e-3, "{read}");
    // A guess that leaves the period (and twice it, which fits as well) out
    // of its range, 0.85-1.51 s, finds no peak there; a record shorter than
    // two guessed periods is too short to read.
    assert!(peak_period(&time, &eta, 0.5, 0.75).is_some());
    assert_eq!(peak_period(&time, &eta, 0.5, 1.13), None);
    assert_eq!(peak_period(&time[..400], &eta[..400], 0.5, 0.8), None);
}

#[test]
fn the_incident_wave_averages_the_full_waves_of_the_record() {
    // A wave whose height grows from 1.8 cm by 0.25 cm a period, period
    // 0.8 s, from a crest at t = 0; the record's first run is cut by its
    // start, and it ends while the crest after the third trough rises, so
    // the crests at 0.8 and 1.6 s are the full waves.
    let period = 0.8;
    let time: Vec<f64> = (0..460).map(|k| k as f64 * SAMPLE).collect();
    let height = |t: f64| 0.018 + 0.0025 * t / period;
    let eta: Vec<f64> = time
        .iter()
        .map(|&t| 0.08 + 0.5 * height(t) * (std::f64::consts::TAU * t / period).cos())
        .collect();
    let incident = incident_wave(&time, &eta, 0.1).unwrap();
    let crests: Vec<f64> = incident.waves.iter().map(|w| w.crest_time).collect();
    assert_eq!(crests.len(), 2, "{incident:?}");
    assert!((crests[0] - 0.8).abs() < 0.01 && (crests[1] - 1.6).abs() < 0.01);
    // Each wave reads its height at its crest (2.05 and 2.30 cm, less a
    // little of the five-sample smoothing), the incident wave their mean.
    let expected = 0.5 * (height(0.8) + height(1.6));
    let mean = 0.5 * (incident.waves[0].height + incident.waves[1].height);
    assert_eq!(incident.height, mean);
    assert!(
        (incident.height / expected - 1.0).abs() < 0.01,
        "{incident:?}"
    );
    let read = incident.period.unwrap();
    assert!((read / period - 1.0).abs() < 2e-3, "{read}");
}

/// Before the wave overturns (the first overhang of its front face was at
/// t = 1.98 s when the window was set, `tools/breaking_wave.py`; 1.92 s
/// since the settled start of 2026-12-23; the seed's plunge is at 1.89 s).
/// The windows were left as set, not moved after the verdicts.
const SHOALING: (f64, f64) = (1.0, 1.95);
/// Just after the jet has landed (at about 2.00–2.02 s when set, about
/// 1.98 s since the settled start; the seed's 1.98 s): the
/// gas that is reacting (liquid surrounds it) at any step of this window is
/// the air the jet entrained, and the liquid within [`AROUND`] of it then
/// is the water it was entrained into.
const ENTRAINED: (f64, f64) = (2.03, 2.08);
/// The reach of "around" the entrained air, in l0.
const AROUND: f64 = 3.0;
/// The case's bed: flat to the toe of the slope \[m\], then rising 1 in 10.
const TOE: f64 = 0.2;
const SLOPE: f64 = 0.1;

/// The seed's entrained air rises between 2.07 and 2.16 s (method.md §6;
/// its jet lands at 1.98 s, as this scene's does). The rise over that window
/// is printed beside the test's own measure, from the mean of the track's
/// samples up to the first of these times to the mean of those from the
/// second on (three samples each, 10 ms apart).
const SEED_RISE: ((f64, f64), (f64, f64)) = ((2.08, 2.10), (2.14, 2.16));

/// The full case, air and all, as `mps run` runs it. The plunging jet
/// entrains air: the count of reacting gas in `diagnostics.csv` rises after
/// the jet lands. The entrained air then rises through the water: followed
/// by their ids to the end of the run, the particles that were reacting
/// just after the landing gain at least l0 in height above the bed on the
/// water they were entrained into. Measured against that water, not the
/// bed: the bore carries both up the 1/10 slope and thins as it runs up, so
/// a height above the bed falls with the water around it while the air
/// rises through it (both figures are printed, and the rise over the seed's
/// window, [`SEED_RISE`]; README, "Breaking wave").
#[test]
#[ignore = "9 minutes on 2 cores (README, Breaking wave)"]
fn the_plunging_jet_entrains_air_that_then_rises() {
    let scene = Scene::load(Path::new("cases/breaking_wave.toml")).expect("the case loads");
    let l0 = scene.spacing;
    let out = tempfile::tempdir().unwrap();
    let options = mps::run::RunOptions {
        until: scene.output.end_time,
        out: out.path().to_path_buf(),
        vtk_every: None,
        vtk_format: mps::output::vtk::VtkFormat::Binary,
        overwrite: false,
    };
    let (mut air, mut water): (BTreeSet<u32>, BTreeSet<u32>) = Default::default();
    let mut track: Vec<Tracked> = Vec::new();
    let mut follow = |solver: &Solver| {
        let t = solver.time;
        let p = &solver.particles;
        if t >= ENTRAINED.0 && t < ENTRAINED.1 {
            let reacting: Vec<usize> = (0..p.len()).filter(|&i| solver.is_reacting(i)).collect();
            let reach = AROUND * l0;
            air.extend(reacting.iter().map(|&i| p.id[i]));
            water.extend(
                (0..p.len())
                    .filter(|&j| {
                        p.kind[j] == Kind::Liquid
                            && reacting
                                .iter()
                                .any(|&i| (p.position[j] - p.position[i]).norm() < reach)
                    })
                    .map(|j| p.id[j]),
            );
        }
        let due = ENTRAINED.1 + 0.01 * track.len() as f64;
        if t < due - 1e-9 || air.is_empty() {
            return;
        }
        let index = p.index_by_id();
        let mean = |ids: &BTreeSet<u32>, f: &dyn Fn(usize) -> f64| {
            ids.iter().map(|&id| f(index[id as usize])).sum::<f64>() / ids.len() as f64
        };
        let above_bed = |i: usize| {
            let r = p.position[i];
            r.y - SLOPE * (r.x - TOE).max(0.0)
        };
        track.push(Tracked {
            time: t,
            elevation: mean(&air, &|i| p.position[i].y),
            above_bed: mean(&air, &above_bed),
            water_above_bed: mean(&water, &above_bed),
            reacting: mean(&air, &|i| f64::from(u8::from(solver.is_reacting(i)))),
        });
    };
    mps::run::run(&scene, &options, &mut follow).unwrap_or_else(|e| panic!("the run: {e}"));
    let csv = CsvTable::load(&out.path().join("diagnostics.csv")).expect("the diagnostics");
    let column = |name: &str| csv.columns().iter().position(|h| h == name).unwrap();
    let (t, n) = (column("time"), column("n_reacting"));
    let rows: Vec<&[f64]> = (0..csv.rows()).map(|i| csv.row(i)).collect();
    let last = rows.last().unwrap()[t];
    assert!(last >= scene.output.end_time - 1e-9, "ended at {last} s");
    let mean_count = |(a, b): (f64, f64)| {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| r[t] >= a && r[t] < b)
            .map(|r| r[n])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (before, after) = (mean_count(SHOALING), mean_count(ENTRAINED));
    println!(
        "reacting gas: {before:.2} particles on average over {SHOALING:?} s, {after:.2} over \
         {ENTRAINED:?} s; {} particles entrained into {} of water",
        air.len(),
        water.len()
    );
    println!(
        "t s; the entrained air's mean elevation, height above the bed, that of its water, \
         the difference [mm]; share reacting:"
    );
    for k in &track {
        println!(
            "  {:.3} {:.2} {:.2} {:.2} {:+.2} {:.2}",
            k.time,
            1e3 * k.elevation,
            1e3 * k.above_bed,
            1e3 * k.water_above_bed,
            1e3 * k.over_water(),
            k.reacting
        );
    }
    assert!(
        after >= 3.0 && after >= 5.0 * before,
        "no air entrained: {before} -> {after}"
    );
    let mean_of = |part: &[Tracked], f: fn(&Tracked) -> f64| {
        part.iter().map(f).sum::<f64>() / part.len() as f64
    };
    let samples = |(a, b): (f64, f64)| -> Vec<Tracked> {
        track
            .iter()
            .filter(|k| k.time > a - 1e-3 && k.time < b + 1e-3)
            .copied()
            .collect()
    };
    let (seed_early, seed_late) = (samples(SEED_RISE.0), samples(SEED_RISE.1));
    println!(
        "over the seed's window, {:?} to {:?} s: {:+.2} mm, then {:+.2} mm over its water",
        SEED_RISE.0,
        SEED_RISE.1,
        1e3 * mean_of(&seed_early, Tracked::over_water),
        1e3 * mean_of(&seed_late, Tracked::over_water)
    );
    // The first and the last 50 ms of the track, for the jitter of a few
    // dozen particles.
    let (early, late) = (&track[..5], &track[track.len() - 5..]);
    let (early_over, late_over) = (
        mean_of(early, Tracked::over_water),
        mean_of(late, Tracked::over_water),
    );
    println!(
        "height above the bed: {:.2} mm, then {:.2} mm; over its water: {:+.2} mm, then {:+.2} mm",
        1e3 * mean_of(early, |k| k.above_bed),
        1e3 * mean_of(late, |k| k.above_bed),
        1e3 * early_over,
        1e3 * late_over
    );
    assert!(
        late_over >= early_over + l0,
        "the entrained air does not rise through its water: {early_over} -> {late_over} m"
    );
}

/// The entrained air at one time: means over its particles.
#[derive(Clone, Copy, Debug, Default)]
struct Tracked {
    time: f64,
    /// Elevation \[m\].
    elevation: f64,
    /// Height above the bed \[m\].
    above_bed: f64,
    /// Height above the bed of the water the air was entrained into \[m\].
    water_above_bed: f64,
    /// Share of the particles reacting.
    reacting: f64,
}

impl Tracked {
    /// How far the air is above its water (a mean of heights above the bed) \[m\].
    fn over_water(&self) -> f64 {
        self.above_bed - self.water_above_bed
    }
}
