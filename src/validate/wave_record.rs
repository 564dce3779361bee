//! Reading waves off a wave gauge's record: the full waves of a record
//! (crest, height and zero-up-crossing period of each), and the incident
//! wave they make together (their mean height and the record's peak
//! period). The breaking-wave test, `mps validate` and
//! `tools/breaking_wave.py` read the flat-bed gauge this way.
//!
//! The record is first smoothed by a five-sample running mean (the particle
//! scale), then split where it crosses its mean into crests and troughs,
//! each the extreme sample of its run. A crest with a whole trough on both
//! sides is a full wave: the record's first run may be cut by its start,
//! its last by its end, so a whole trough has a crest on either side.

use nalgebra::{SMatrix, SVector};

/// Terms of the wave's Fourier series that [`peak_period`] fits, the
/// fundamental included: a wave steep at its front is far from a sine, and
/// a sine alone fitted to a few of its periods is pulled off its period by
/// the harmonics it leaves out (by 0.5 % for the steep wave of
/// `tests/breaking_wave.rs`).
const HARMONICS: usize = 3;
/// Unknowns of the fit: mean level, its drift, and a cosine and a sine per
/// harmonic.
const TERMS: usize = 2 + 2 * HARMONICS;
/// [`peak_period`] searches within this factor of its guess...
const RANGE: f64 = 4.0 / 3.0;
/// ...in steps of this factor before refining.
const STEP: f64 = 1.001;

/// A wave of a gauge record (see [`full_waves`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wave {
    /// When its crest passed \[s\].
    pub crest_time: f64,
    /// Its crest minus the mean of the troughs before and after it \[m\]:
    /// a steady drift of the mean level cancels.
    pub height: f64,
    /// Its zero-up-crossing period \[s\], from the up-crossing before its
    /// crest to the next one; `None` if the record ends before the crest
    /// after that has passed.
    pub period: Option<f64>,
}

/// The full waves of the gauge record `(time, eta)` whose crests come after
/// `after` \[s\], in time order.
///
/// A wave's period is timed at up-crossings, where the surface moves
/// fastest, not at crests: a surface rough by δ moves the time of a crest
/// of amplitude a by about sqrt(2δ/a)/ω (55 ms for δ = 1 mm, a = 1 cm,
/// T = 0.78 s) but that of a crossing by δ/(aω) (12 ms). Each up-crossing
/// is where the record rises through the level halfway between the trough
/// before it and the crest after it, so a mean level that drifts (water
/// piling up on a beach) moves both crossings of a wave alike.
pub fn full_waves(time: &[f64], eta: &[f64], after: f64) -> Vec<Wave> {
    debug_assert_eq!(time.len(), eta.len());
    let smooth = running_mean(eta, 5);
    let extrema = crests_and_troughs(&smooth);
    let level = |k: usize| smooth[extrema[k].0];
    let up_crossing = |trough: usize| {
        let (from, to) = (extrema[trough].0, extrema[trough + 1].0);
        let mid = 0.5 * (level(trough) + level(trough + 1));
        // The record reaches the crest at `to`, above `mid`.
        let i = (from..to).find(|&i| smooth[i + 1] >= mid).unwrap();
        let f = (mid - smooth[i]) / (smooth[i + 1] - smooth[i]);
        time[i] + f * (time[i + 1] - time[i])
    };
    // Crest k's troughs k - 1 and k + 1 are whole between crests k - 2 and
    // k + 2.
    (2..extrema.len().saturating_sub(2))
        .filter(|&k| extrema[k].1 && time[extrema[k].0] > after)
        .map(|k| Wave {
            crest_time: time[extrema[k].0],
            height: level(k) - 0.5 * (level(k - 1) + level(k + 1)),
            // The crest after the next trough must be whole (a later
            // extremum follows it) for the next up-crossing to be placed.
            period: (k + 3 < extrema.len()).then(|| up_crossing(k + 1) - up_crossing(k - 1)),
        })
        .collect()
}

/// The incident wave of a gauge record: what its full waves make together.
#[derive(Clone, Debug, PartialEq)]
pub struct IncidentWave {
    /// The full waves after the paddle's ramp (see [`full_waves`]).
    pub waves: Vec<Wave>,
    /// Their mean height \[m\].
    pub height: f64,
    /// The record's peak period \[s\] (see [`peak_period`]); `None` if it
    /// has no peak near the waves' zero-up-crossing period or is shorter
    /// than two of those periods after the ramp.
    pub period: Option<f64>,
}

/// The incident wave of the record `(time, eta)` after `after` \[s\]: the
/// mean height of its full waves and the record's peak period, searched
/// about their mean zero-up-crossing period. `None` if no full wave with a
/// period passed.
///
/// One wave's reading moves with the realization (where the steps of a
/// run end moves the rough surface by a particle or so): over runs of one
/// scene that differ only there, the first wave's height scattered over
/// 9.7 % of the target and its period over 3.9 %, as wide as the bounds
/// (README, "Incident wave"). Each extra wave averages the height further,
/// and the peak period uses every sample of the record, not two crossings
/// per wave.
pub fn incident_wave(time: &[f64], eta: &[f64], after: f64) -> Option<IncidentWave> {
    let waves = full_waves(time, eta, after);
    let periods: Vec<f64> = waves.iter().filter_map(|w| w.period).collect();
    if periods.is_empty() {
        return None;
    }
    let crossing_period = periods.iter().sum::<f64>() / periods.len() as f64;
    Some(IncidentWave {
        period: peak_period(time, eta, after, crossing_period),
        height: mean_height(&waves)?,
        waves,
    })
}

/// The mean height of `waves` \[m\]; `None` if there are none.
pub fn mean_height(waves: &[Wave]) -> Option<f64> {
    (!waves.is_empty()).then(|| waves.iter().map(|w| w.height).sum::<f64>() / waves.len() as f64)
}

/// The record's peak period \[s\]: the period of the periodic wave (a
/// fundamental and its first harmonics) that fits the samples after
/// `after` \[s\] best, by least squares, together with a mean level that
/// drifts linearly (water piling up on a beach). For a regular wave it is
/// the wave's period; every sample counts, so the roughness of the surface
/// averages out where the crossings of one wave are only two samples each.
///
/// Searched over periods within a factor `RANGE` of `guess`: the misfit of a
/// record a few periods long has one minimum there. `None` if the best fit
/// lies at either end of that range, or the record has fewer than two
/// periods of samples after `after`.
pub fn peak_period(time: &[f64], eta: &[f64], after: f64, guess: f64) -> Option<f64> {
    let start = time.iter().position(|&t| t > after)?;
    let (time, eta) = (&time[start..], &eta[start..]);
    if time.last()? - time[0] < 2.0 * guess {
        return None;
    }
    // Centred time keeps the normal equations well conditioned.
    let middle = 0.5 * (time[0] + time[time.len() - 1]);
    let misfit = |period: f64| {
        let omega = std::f64::consts::TAU / period;
        let mut normal = SMatrix::<f64, TERMS, TERMS>::zeros();
        let mut right = SVector::<f64, TERMS>::zeros();
        for (&t, &e) in time.iter().zip(eta) {
            let mut basis = SVector::<f64, TERMS>::zeros();
            basis[0] = 1.0;
            basis[1] = t - middle;
            for n in 0..HARMONICS {
                let phase = (n + 1) as f64 * omega * t;
                basis[2 + 2 * n] = phase.cos();
                basis[3 + 2 * n] = phase.sin();
            }
            normal += basis * basis.transpose();
            right += basis * e;
        }
        // The residual sum of squares less the record's own, which does not
        // depend on the period. A singular fit (a record too short for the
        // terms) never wins.
        normal
            .cholesky()
            .map_or(f64::INFINITY, |c| -c.solve(&right).dot(&right))
    };
    // A scan in steps of 0.1 % of the guess, then a golden-section search
    // between the neighbours of the best step.
    let steps = (RANGE.ln() / STEP.ln()).ceil() as i32;
    let periods: Vec<f64> = (-steps..=steps).map(|k| guess * STEP.powi(k)).collect();
    let values: Vec<f64> = periods.iter().map(|&p| misfit(p)).collect();
    let best = (0..values.len()).min_by(|&a, &b| values[a].total_cmp(&values[b]))?;
    if best == 0 || best == values.len() - 1 {
        return None;
    }
    let (mut a, mut b) = (periods[best - 1], periods[best + 1]);
    let ratio = 0.5 * (5.0_f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - ratio * (b - a), a + ratio * (b - a));
    let (mut fc, mut fd) = (misfit(c), misfit(d));
    while b - a > 1e-7 * guess {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - ratio * (b - a);
            fc = misfit(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + ratio * (b - a);
            fd = misfit(d);
        }
    }
    Some(0.5 * (a + b))
}

/// Centred running mean over `width` samples (fewer at the ends).
fn running_mean(v: &[f64], width: usize) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(width / 2), (i + width.div_ceil(2)).min(n));
            v[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect()
}

/// Crests and troughs of a record: the extreme sample of each run of
/// samples above (crest, `true`) or below (trough) the record's mean, as
/// (sample index, is crest), alternating, in time order.
fn crests_and_troughs(eta: &[f64]) -> Vec<(usize, bool)> {
    let mean = eta.iter().sum::<f64>() / eta.len() as f64;
    let mut out: Vec<(usize, bool)> = Vec::new();
    for (i, &e) in eta.iter().enumerate() {
        let crest = e > mean;
        match out.last_mut() {
            Some(last) if last.1 == crest => {
                if (crest && e > eta[last.0]) || (!crest && e < eta[last.0]) {
                    last.0 = i;
                }
            }
            _ => out.push((i, crest)),
        }
    }
    out
}
