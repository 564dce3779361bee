//! `[[profile]]`: a velocity-profile section, read and checked.

use super::SceneError;
use super::reader::Table;
use crate::profiles::ProfileSpec;
use crate::scene::Aabb;

/// Most elevation bins a profile may have: its table holds every bin from
/// the domain's bottom to its top, so a bin far finer than the spacing
/// would ask for more memory than the machine has, and leave the bins empty.
const MAX_BINS: usize = 1_000_000;

pub(super) fn read_profile(
    t: &Table<'_>,
    spacing: f64,
    domain: &Aabb,
    names: &mut Vec<String>,
) -> Result<ProfileSpec, SceneError> {
    let src = t.src();
    t.check_keys(
        &["name", "x", "times", "half_width", "bin"],
        "a [[profile]]",
        |_| None,
    )?;
    let name = t.req_string("name", "the profile's name (it names its files)")?;
    if !super::is_identifier(name.value) {
        return Err(src.error(
            &name.span,
            t.field("name"),
            format!(
                "profile name \"{}\" must be non-empty and use only letters, digits and `_` \
                 (it names files)",
                name.value
            ),
        ));
    }
    if names.iter().any(|n| n == name.value) {
        return Err(src.error(
            &name.span,
            t.field("name"),
            format!("a profile named \"{}\" is already declared", name.value),
        ));
    }
    names.push(name.value.to_string());
    let x = t.req_f64("x", "abscissa of the vertical section in m")?;
    if x.value < domain.min.x || x.value > domain.max.x {
        return Err(src.error(
            &x.span,
            t.field("x"),
            format!(
                "{} m is outside the domain's x range [{}, {}] m",
                x.value, domain.min.x, domain.max.x
            ),
        ));
    }
    let times = t.req_numbers("times", "the times to sample in s, increasing")?;
    if times.value.is_empty() {
        return Err(src.error(&times.span, t.field("times"), "needs at least one time"));
    }
    for (k, w) in times.value.iter().enumerate() {
        if w.value < 0.0 {
            return Err(src.error(
                &w.span,
                format!("{}[{k}]", t.field("times")),
                format!("must be zero or positive, got {} s", w.value),
            ));
        }
        if k > 0 && w.value <= times.value[k - 1].value {
            return Err(src.error(
                &w.span,
                format!("{}[{k}]", t.field("times")),
                format!(
                    "times must increase: {} s follows {} s",
                    w.value,
                    times.value[k - 1].value
                ),
            ));
        }
    }
    let length = |key: &str| -> Result<f64, SceneError> {
        match t.f64(key)? {
            Some(v) if v.value <= 0.0 => Err(src.error(
                &v.span,
                t.field(key),
                format!("must be positive, got {} m", v.value),
            )),
            Some(v) => Ok(v.value),
            None => Ok(spacing),
        }
    };
    let bin = length("bin")?;
    let height = domain.max.y - domain.min.y;
    if height / bin > MAX_BINS as f64 {
        // Only a given bin can be this fine: the default, one spacing, is
        // held to at most a million by the domain's own bound.
        let span = t.f64("bin")?.map_or(name.span.clone(), |v| v.span);
        return Err(src.error(
            &span,
            t.field("bin"),
            format!(
                "a bin of {bin:e} m cuts the domain's height of {height} m into {:.3e} bins; \
                 at most {MAX_BINS} (a bin of at least {:.3e} m)",
                height / bin,
                height / MAX_BINS as f64
            ),
        ));
    }
    Ok(ProfileSpec {
        name: name.value.to_string(),
        x: x.value,
        times: times.value.iter().map(|w| w.value).collect(),
        half_width: length("half_width")?,
        bin,
    })
}
