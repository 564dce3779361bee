//! `[wall.motion]`: a moving wall's law, read and checked.

use super::SceneError;
use super::reader::{At, Table};
use crate::particles::Vec2;
use crate::wall_motion::{MotionLaw, WallMotion, piston_stroke};
use std::path::Path;

/// Ramp length when a scene gives none, in periods of the motion.
const RAMP_PERIODS: f64 = 2.0;

/// Reads `t.motion` if present. `g` is the magnitude of gravity \[m/s²\]
/// (the piston law needs it).
pub(super) fn read_motion(t: &Table<'_>, g: f64) -> Result<Option<WallMotion>, SceneError> {
    let Some(m) = t.table("motion", &t.field("motion"))? else {
        return Ok(None);
    };
    let src = m.src();
    let kind = m
        .choice("type", &["sine", "piston", "file"])?
        .ok_or_else(|| {
            m.error_here(
                m.field("type"),
                "missing required field `type` (\"sine\", \"piston\" or \"file\")",
            )
        })?
        .value;
    let own: &[&str] = match kind {
        "sine" => &["amplitude", "period", "ramp_periods"],
        "piston" => &["wave_height", "period", "depth", "ramp_periods"],
        _ => &["path"],
    };
    let allowed: Vec<&str> = ["type", "direction"].iter().chain(own).copied().collect();
    m.check_keys(&allowed, &format!("a {kind} [wall.motion]"), |_| None)?;

    let positive = |key: &str, what: &str| -> Result<At<f64>, SceneError> {
        let v = m.req_f64(key, what)?;
        if v.value > 0.0 {
            Ok(v)
        } else {
            Err(src.error(
                &v.span,
                m.field(key),
                format!("must be positive, got {}", v.value),
            ))
        }
    };
    let ramp = |period: f64| -> Result<f64, SceneError> {
        match m.f64("ramp_periods")? {
            Some(r) if r.value < 0.0 => Err(src.error(
                &r.span,
                m.field("ramp_periods"),
                format!("must be zero or positive, got {}", r.value),
            )),
            Some(r) => Ok(r.value * period),
            None => Ok(RAMP_PERIODS * period),
        }
    };

    let direction = match m.vec2("direction")? {
        Some(d) if d.value.amax() == 0.0 => {
            return Err(src.error(&d.span, m.field("direction"), "must not be the zero vector"));
        }
        // Scaled first: the square of a component as small as 1e-160 is 0.
        Some(d) => (d.value / d.value.amax()).normalize(),
        None => Vec2::new(1.0, 0.0),
    };

    let law = match kind {
        "sine" => {
            let amplitude = positive("amplitude", "amplitude in m (half the stroke)")?.value;
            let period = positive("period", "period in s")?.value;
            MotionLaw::Sine {
                amplitude,
                period,
                ramp: ramp(period)?,
            }
        }
        "piston" => {
            let height = positive("wave_height", "target wave height H in m")?.value;
            let period = positive("period", "wave period T in s")?.value;
            let depth = positive("depth", "still-water depth h at the paddle in m")?;
            if g <= 0.0 {
                return Err(m.error_here(
                    m.field("type"),
                    "a piston wavemaker needs gravity (the scene's gravity is zero)",
                ));
            }
            let (stroke, k) = piston_stroke(height, period, depth.value, g);
            if !(stroke.is_finite() && stroke > 0.0) {
                // cosh and sinh of 2kh overflow above k h ≈ 355 (56
                // wavelengths), and cosh 2kh − 1 rounds to 0 for a vanishing k h.
                return Err(src.error(
                    &depth.span,
                    m.field("depth"),
                    format!(
                        "linear wavemaker theory gives no finite stroke for wave_height = {} m, \
                         period = {} s, depth = {} m (k h = {:.3e}); give a depth and period of \
                         a laboratory flume",
                        super::num(height),
                        super::num(period),
                        super::num(depth.value),
                        k * depth.value
                    ),
                ));
            }
            MotionLaw::Sine {
                amplitude: 0.5 * stroke,
                period,
                ramp: ramp(period)?,
            }
        }
        _ => {
            let path = m.req_string("path", "a file of (time s, displacement m) rows")?;
            let base = src.file.parent().unwrap_or(Path::new(""));
            let file = base.join(path.value);
            let text = std::fs::read_to_string(&file).map_err(|e| {
                src.error(
                    &path.span,
                    m.field("path"),
                    format!("cannot read the motion file {}: {e}", file.display()),
                )
            })?;
            read_series(&text, &file, &m.field("path")).map_err(|e| {
                // What the file lacks has no line of its own there: point
                // at the scene's `path` instead, naming the file.
                if e.line == 0 {
                    src.error(
                        &path.span,
                        m.field("path"),
                        format!("{}: {}", file.display(), e.message),
                    )
                } else {
                    e
                }
            })?
        }
    };
    Ok(Some(WallMotion { law, direction }))
}

/// Parses a time series: one `time, displacement` pair per line (comma or
/// whitespace separated), `#` starting a comment, an optional header line
/// before the first number. Times must increase strictly.
fn read_series(text: &str, file: &Path, field: &str) -> Result<MotionLaw, SceneError> {
    let error = |line: usize, message: String| SceneError {
        file: file.to_path_buf(),
        line,
        column: 1,
        field: field.to_string(),
        message,
    };
    let (mut time, mut displacement) = (Vec::new(), Vec::new());
    let mut header_allowed = true;
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let cells: Vec<&str> = content
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|c| !c.is_empty())
            .collect();
        let numbers: Vec<Option<f64>> = cells.iter().map(|c| c.parse::<f64>().ok()).collect();
        if header_allowed && numbers.iter().all(Option::is_none) {
            header_allowed = false;
            continue;
        }
        header_allowed = false;
        let [Some(t), Some(d)] = numbers[..] else {
            return Err(error(
                line,
                format!("expected two numbers `time, displacement` (s, m), got `{content}`"),
            ));
        };
        if !t.is_finite() || !d.is_finite() {
            return Err(error(line, format!("not a finite number: `{content}`")));
        }
        if let Some(&before) = time.last()
            && t <= before
        {
            return Err(error(
                line,
                format!("times must increase: {t} s follows {before} s"),
            ));
        }
        time.push(t);
        displacement.push(d);
    }
    if time.len() < 2 {
        // Line 0: the caller points at the scene's key instead.
        return Err(error(
            0,
            format!("a motion file needs at least 2 rows, found {}", time.len()),
        ));
    }
    Ok(MotionLaw::Series { time, displacement })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(text: &str) -> Result<MotionLaw, SceneError> {
        read_series(text, Path::new("paddle.csv"), "wall[0].motion.path")
    }

    #[test]
    fn a_series_reads_with_header_comments_and_either_separator() {
        let law =
            series("# paddle\ntime_s,displacement_m\n0, 0\n0.5 0.01 # forward\n\n1.0,0\n").unwrap();
        assert_eq!(
            law,
            MotionLaw::Series {
                time: vec![0.0, 0.5, 1.0],
                displacement: vec![0.0, 0.01, 0.0],
            }
        );
    }

    #[test]
    fn a_bad_series_names_the_line() {
        let e = series("0,0\n1,0.1\n1,0.2\n").unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (3, "wall[0].motion.path"));
        assert!(e.message.contains("increase"), "{}", e.message);
        let e = series("0,0\n0.5\n").unwrap_err();
        assert_eq!(e.line, 2);
        let e = series("t,d\n0,0\nx,y\n").unwrap_err();
        assert_eq!(e.line, 3);
        let e = series("0,0\n").unwrap_err();
        assert!(e.message.contains("at least 2"), "{}", e.message);
    }
}
