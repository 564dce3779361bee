//! Parsing and validation of scene files.
//!
//! The text is parsed once into toml's spanned document; [`reader`] walks it
//! table by table, so every value keeps the place it was written and every
//! rejection names the file, line, column and dotted field. `[solver]` and
//! `[physics]` are deserialized with serde into the solver's own structs (which
//! own their defaults), with serde's errors mapped back to the key. Checks that
//! need the whole scene (particle count, walls inside the domain, regions not
//! swallowed by walls) run last, on the assembled [`Scene`], through the same
//! layout code as [`Scene::build_particles`].
//!
//! The format is documented field by field in `docs/scene-format.md`.

mod motion;
mod profile;
mod reader;

use super::geometry::{self, LayoutProblem};
use super::outline;
use super::walls;
use super::{
    Aabb, FluidProperties, Operation, OutputSettings, Phase, Region, Scene, Settle, Shape, Wall,
    WallGeometry,
};
use crate::particles::Vec2;
use crate::probes::{ProbeKind, ProbeSpec};
use crate::solver::settings::{
    GasSettings, MAX_DENSITY, Physics, SolverSettings, TwoPhaseSettings,
};
use reader::{At, Source, Span, Table};
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use toml::de::DeTable;

/// Why a scene was rejected: the file, the place in it and the field.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    pub file: PathBuf,
    /// 1-based line, 0 when the error has no place in the file (I/O).
    pub line: usize,
    /// 1-based column, 0 when the error has no place in the file.
    pub column: usize,
    /// Dotted path of the field, e.g. `fluid[0].max`; empty if none applies.
    pub field: String,
    pub message: String,
}

impl fmt::Display for SceneError {
    /// `file:line:col: field: message`; the place is left out when there is
    /// none (line 0) and the field when it is empty (a TOML syntax error).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:", self.file.display())?;
        if self.line > 0 {
            write!(f, "{}:{}:", self.line, self.column)?;
        }
        if !self.field.is_empty() {
            write!(f, " {}:", self.field)?;
        }
        write!(f, " {}", self.message)
    }
}

impl std::error::Error for SceneError {}

pub(super) fn load(path: &Path) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: path.to_path_buf(),
        line: 0,
        column: 0,
        field: String::new(),
        message: format!("cannot read scene file: {e}"),
    })?;
    parse(&text, path)
}

/// A domain narrower than this many spacings cannot hold a wall and a fluid
/// layer; such a spacing is almost surely a typo.
const MIN_SPACINGS_ACROSS: f64 = 4.0;

/// A domain wider than this many spacings along an axis is almost surely a
/// typo too (it could never be filled: the particle cap is 5e6), and would
/// leave particles flying off to nowhere undetected.
const MAX_SPACINGS_ACROSS: f64 = 1e6;
/// Farthest a domain corner may lie from the lattice origin, in spacings.
const MAX_LATTICE_INDEX: f64 = (1u64 << 40) as f64;

pub(super) fn parse(text: &str, source: &Path) -> Result<Scene, SceneError> {
    let src = Source::new(source, text);
    let doc = DeTable::parse(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        src.error(&span, "", toml_message(e.message(), text.get(span.clone())))
    })?;
    let root = Table::root(&src, &doc);
    let mut scene = read_scene(&root)?;
    scene.text = text.to_string();
    Ok(scene)
}

/// An error at `field` (a dotted path as messages write it: `liquid.viscosity`,
/// `fluid[1].velocity`) of the scene `text`, for a problem found after
/// loading: at the field's value if the file gives it, else at the nearest
/// table on its path that it gives, else at line 1.
pub(super) fn error_at(text: &str, source: &Path, field: &str, message: String) -> SceneError {
    let src = Source::new(source, text);
    let mut span = 0..0;
    if let Ok(doc) = DeTable::parse(text) {
        let mut table = doc.get_ref();
        for part in field.split('.') {
            let (key, index) = match part.split_once('[') {
                Some((key, rest)) => (key, rest.trim_end_matches(']').parse::<usize>().ok()),
                None => (part, None),
            };
            let Some(value) = table.get(key) else { break };
            let value = match (value.get_ref(), index) {
                (toml::de::DeValue::Array(items), Some(k)) => match items.get(k) {
                    Some(item) => item,
                    None => break,
                },
                _ => value,
            };
            span = value.span();
            match value.get_ref() {
                toml::de::DeValue::Table(t) => table = t,
                _ => break,
            }
        }
    }
    src.error(&span, field, message)
}

/// The parser's message, with the text it points at when that is a name
/// (the parser says "duplicate key" without saying which).
fn toml_message(message: &str, at: Option<&str>) -> String {
    let at = at
        .map(str::trim)
        .filter(|t| !t.is_empty() && t.len() <= 60 && !t.contains('\n'));
    let mut m = format!("invalid TOML: {message}");
    if let Some(at) = at {
        m.push_str(&format!(" (`{at}`)"));
    }
    if message.contains("duplicate key") {
        m.push_str(
            ": a key or table given twice, or a [table.key] before the [[table]] it belongs to",
        );
    }
    m
}

/// Default gravitational acceleration \[m/s²\].
const GRAVITY: [f64; 2] = [0.0, -9.81];
/// Largest gravity a scene may set \[m/s²\]: far past a geotechnical
/// centrifuge's, so a larger value is a unit mistake (and 1e300 overflowed
/// the first pressure solve).
const MAX_GRAVITY: f64 = 1e4;
/// Sharpest bend of a polyline wall \[degrees\]; sharper ones leave no room
/// for the layers.
const MAX_TURN_DEGREES: f64 = 135.0;
/// Default pressure-probe radius, in l0.
const PROBE_RADIUS: f64 = 3.0;

/// Where the fields of a wall were written, for the checks on the whole scene.
struct WallPlaces {
    min: Span,
    max: Span,
    points: Vec<Span>,
    /// The `motion` table, or the wall's header without one.
    motion: Span,
    /// The `layers` and `dummy_layers` keys, or the wall's header without.
    layers: Span,
    dummy_layers: Span,
}

/// Whether a probe or profile name can name a CSV column or a file:
/// non-empty, ASCII letters, digits and `_` only.
fn is_identifier(name: &str) -> bool {
    !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A coordinate for messages: at most 6 decimals, no trailing zeros; far
/// from metres (below 1e-4 or from 1e6 on) in exponent form, so that no
/// value prints as 0 or as hundreds of digits.
fn num(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e6).contains(&x.abs()) {
        return format!("{x:e}");
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

fn show(v: Vec2) -> String {
    format!("[{}, {}]", num(v.x), num(v.y))
}

fn show_box(b: &Aabb) -> String {
    format!("{} .. {}", show(b.min), show(b.max))
}

/// Advice for keys that belong elsewhere.
fn misplaced(key: &str) -> Option<&'static str> {
    match key {
        "gravity" => {
            Some("`gravity` is a top-level key: write it above the first [table] of the file")
        }
        "name" => Some("`name` is a top-level key: write it above the first [table] of the file"),
        "fluids" | "region" | "regions" => Some("fluid regions are [[fluid]] tables"),
        "walls" => Some("walls are [[wall]] tables"),
        "probes" => Some("probes are [[probe]] tables"),
        _ => None,
    }
}

fn read_scene(root: &Table<'_>) -> Result<Scene, SceneError> {
    let src = root.src();
    root.check_keys(
        &[
            "name",
            "gravity",
            "domain",
            "particles",
            "liquid",
            "gas",
            "fluid",
            "wall",
            "physics",
            "solver",
            "two_phase",
            "output",
            "probe",
            "profile",
        ],
        "the file's top level",
        misplaced,
    )?;
    let name = match root.string("name")? {
        Some(s) => s.value.to_string(),
        None => src
            .file
            .file_stem()
            .map_or_else(|| "scene".to_string(), |s| s.to_string_lossy().into_owned()),
    };
    let gravity = match root.vec2("gravity")? {
        Some(g) if g.value.norm() > MAX_GRAVITY => {
            return Err(src.error(
                &g.span,
                "gravity".to_string(),
                format!(
                    "{} m/s^2 is more than {MAX_GRAVITY:e} m/s^2 (about 1,000 g); check the units",
                    show(g.value)
                ),
            ));
        }
        Some(g) => g.value,
        None => Vec2::new(GRAVITY[0], GRAVITY[1]),
    };

    let domain = read_domain(root)?;
    let (spacing, origin, settle) = read_particles(root)?;
    let extent = domain.value.max - domain.value.min;
    let origin = match origin {
        Some(o) => {
            // Lattice indices beyond 2^40 would place points to no better
            // than 1e-4 l0, and past 2^63 not at all.
            let reach = [domain.value.min, domain.value.max]
                .iter()
                .map(|c| ((c - o.value) / spacing.value).amax())
                .fold(0.0, f64::max);
            if reach.is_nan() || reach > MAX_LATTICE_INDEX {
                return Err(src.error(
                    &o.span,
                    "particles.origin".to_string(),
                    format!(
                        "the lattice origin {} lies {} spacings from the domain {}; lattice \
                         points that far from it cannot be placed to a fraction of l0: put the \
                         origin in or near the domain",
                        show(o.value),
                        num(reach),
                        show_box(&domain.value)
                    ),
                ));
            }
            o.value
        }
        None => Vec2::zeros(),
    };
    if spacing.value * MIN_SPACINGS_ACROSS > extent.x.min(extent.y) {
        return Err(src.error(
            &spacing.span,
            "particles.spacing".to_string(),
            format!(
                "{} m is too coarse for a domain {} m x {} m: it must fit at least {} spacings across",
                spacing.value, extent.x, extent.y, MIN_SPACINGS_ACROSS
            ),
        ));
    }
    let widest = extent.x.max(extent.y);
    if !widest.is_finite() || widest > spacing.value * MAX_SPACINGS_ACROSS {
        return Err(src.error(
            &domain.span,
            "domain.max".to_string(),
            format!(
                "a domain {} m x {} m spans more than {MAX_SPACINGS_ACROSS:e} spacings of {} m along an axis; check the units of [domain] and of particles.spacing",
                extent.x, extent.y, spacing.value
            ),
        ));
    }
    let liquid = read_liquid(root)?;
    let (gas, gas_table) = root.deserialize::<GasSettings>("gas", "gas")?;
    gas.validate().map_err(|(field, message)| {
        let span = gas_table.as_ref().map_or(0..0, |t| t.place(field));
        src.error(&span, format!("gas.{field}"), message)
    })?;
    let (physics, physics_table) = root.deserialize::<Physics>("physics", "physics")?;
    physics.validate().map_err(|(field, message)| {
        let span = physics_table.as_ref().map_or(0..0, |t| t.place(field));
        src.error(&span, format!("physics.{field}"), message)
    })?;
    let (solver, solver_table) = root.deserialize::<SolverSettings>("solver", "solver")?;
    solver.validate().map_err(|(field, message)| {
        let span = solver_table.as_ref().map_or(0..0, |t| t.place(field));
        src.error(&span, format!("solver.{field}"), message)
    })?;
    let (two_phase, two_phase_table) =
        root.deserialize::<TwoPhaseSettings>("two_phase", "two_phase")?;
    two_phase.validate().map_err(|(field, message)| {
        let span = two_phase_table.as_ref().map_or(0..0, |t| t.place(field));
        src.error(&span, format!("two_phase.{field}"), message)
    })?;
    let output = read_output(root, solver.dt_min)?;

    let fluid_tables = root.tables("fluid")?;
    if fluid_tables.is_empty() {
        return Err(root.error_here(
            "fluid",
            "the scene has no [[fluid]] region; at least one is required",
        ));
    }
    let regions = fluid_tables
        .iter()
        .map(|t| read_region(t, &domain.value))
        .collect::<Result<Vec<_>, _>>()?;

    let wall_tables = root.tables("wall")?;
    let mut walls = Vec::new();
    let mut wall_places = Vec::new();
    for t in &wall_tables {
        let (wall, places) = read_wall(t, gravity.norm())?;
        walls.push(wall);
        wall_places.push(places);
    }

    let probe_tables = root.tables("probe")?;
    let mut probes = Vec::new();
    let mut columns: HashMap<String, (usize, String)> = HashMap::new();
    for (i, t) in probe_tables.iter().enumerate() {
        probes.push(read_probe(
            t,
            i,
            spacing.value,
            &domain.value,
            &mut columns,
        )?);
    }

    let mut profile_names = Vec::new();
    let profiles = root
        .tables("profile")?
        .iter()
        .map(|t| profile::read_profile(t, spacing.value, &domain.value, &mut profile_names))
        .collect::<Result<Vec<_>, _>>()?;

    let scene = Scene {
        source: src.file.to_path_buf(),
        // Filled in by `parse`, which has the text.
        text: String::new(),
        name,
        domain: domain.value,
        spacing: spacing.value,
        origin,
        settle,
        gravity,
        liquid,
        gas,
        regions,
        walls,
        physics,
        solver,
        two_phase,
        output,
        probes,
        profiles,
    };

    // Checks on the whole scene, before anything is allocated: a wall
    // whose layers cannot fit in the domain (a layer count in the
    // billions would otherwise be reported as a particle count on the
    // spacing), then the count.
    let diagonal = (scene.domain.max - scene.domain.min).norm();
    for (k, (wall, places)) in scene.walls.iter().zip(&wall_places).enumerate() {
        // From the first layer's particles to the last's, across the wall.
        let span = (wall.layers as f64 + wall.dummy_layers as f64 - 1.0) * scene.spacing;
        if span > diagonal {
            let (field, place) = if wall.dummy_layers > wall.layers {
                ("dummy_layers", &places.dummy_layers)
            } else {
                ("layers", &places.layers)
            };
            return Err(src.error(
                place,
                format!("wall[{k}].{field}"),
                format!(
                    "the wall's {} layers and {} dummy layers span {} m across (at spacing {} \
                     m), more than the domain's diagonal ({} m); use fewer layers",
                    wall.layers,
                    wall.dummy_layers,
                    num(span),
                    num(scene.spacing),
                    num(diagonal)
                ),
            ));
        }
    }
    geometry::check_estimate(&scene)
        .map_err(|p| src.error(&spacing.span, p.field(), p.message(scene.spacing)))?;
    check_outlines(src, &scene, &fluid_tables, &wall_places)?;
    // Every wall and dummy particle inside the domain, and a moving wall's
    // over its whole travel.
    let boundary = walls::boundary_points(&scene);
    for b in &boundary {
        let Some(motion) = &scene.walls[b.wall].motion else {
            continue;
        };
        let (back, forth) = motion.travel();
        for offset in [back, forth] {
            let p = b.position + motion.direction * offset;
            if !scene.domain.contains(p) {
                return Err(src.error(
                    &wall_places[b.wall].motion,
                    format!("wall[{}].motion", b.wall),
                    format!(
                        "the moving wall travels {} m to {} m along {}, which takes a particle \
                         to {}, outside the domain {}; enlarge the domain",
                        num(back),
                        num(forth),
                        show(motion.direction),
                        show(p),
                        show_box(&scene.domain)
                    ),
                ));
            }
        }
    }
    if let Some(b) = boundary
        .into_iter()
        .find(|b| !scene.domain.contains(b.position))
    {
        let wall = &scene.walls[b.wall];
        let places = &wall_places[b.wall];
        let (field, span) = match &wall.geometry {
            WallGeometry::Tank { .. } => {
                if b.position.x < scene.domain.min.x || b.position.y < scene.domain.min.y {
                    ("min", &places.min)
                } else {
                    ("max", &places.max)
                }
            }
            WallGeometry::Polyline { points } => {
                // The given vertex nearest the point, of the piece that laid it.
                let (first, last) = b.vertices;
                let distance = |k: usize| (points[k] - b.position).norm();
                let k = (first..=last)
                    .min_by(|&i, &j| distance(i).total_cmp(&distance(j)))
                    .unwrap_or(first);
                return Err(src.error(
                    &places.points[k],
                    format!("wall[{}].points[{k}]", b.wall),
                    wall_outside_message(wall, &b.position, &scene),
                ));
            }
        };
        return Err(src.error(
            span,
            format!("wall[{}].{field}", b.wall),
            wall_outside_message(wall, &b.position, &scene),
        ));
    }
    // Fluid regions that the walls swallow, and a scene left without fluid.
    geometry::fluid_points(&scene).map_err(|p| {
        let span = match p {
            LayoutProblem::RegionEmpty(i) | LayoutProblem::RegionInsideWall(i, _) => {
                fluid_tables[i].span().clone()
            }
            _ => fluid_tables[0].span().clone(),
        };
        src.error(&span, p.field(), p.message(scene.spacing))
    })?;
    Ok(scene)
}

fn wall_outside_message(wall: &Wall, p: &Vec2, scene: &Scene) -> String {
    let layers = wall.layers + wall.dummy_layers;
    format!(
        "the wall's {layers} particle layers ({} m thick) reach {}, outside the domain {}; \
         enlarge the domain or move the wall",
        layers as f64 * scene.spacing,
        show(*p),
        show_box(&scene.domain)
    )
}

fn read_domain(root: &Table<'_>) -> Result<At<Aabb>, SceneError> {
    let t = root.table("domain", "domain")?.ok_or_else(|| {
        root.error_here(
            "domain",
            "missing required table [domain] (the box the particles must stay inside)",
        )
    })?;
    t.check_keys(&["min", "max"], "[domain]", misplaced)?;
    let min = t.req_vec2("min", "lower-left corner [x, y] in m")?;
    let max = t.req_vec2("max", "upper-right corner [x, y] in m")?;
    if !(min.value.x < max.value.x && min.value.y < max.value.y) {
        return Err(t.src().error(
            &max.span,
            t.field("max"),
            format!(
                "must exceed domain.min = {} in both x and y, got {}",
                show(min.value),
                show(max.value)
            ),
        ));
    }
    Ok(At {
        value: Aabb {
            min: min.value,
            max: max.value,
        },
        // Size errors point at the upper corner.
        span: max.span.clone(),
    })
}

/// Longest accepted `particles.settle_time` \[s\].
const MAX_SETTLE_TIME: f64 = 100.0;

/// `[particles]`: the spacing, the lattice origin if given, the settling.
type ParticlesTable = (At<f64>, Option<At<Vec2>>, Settle);

fn read_particles(root: &Table<'_>) -> Result<ParticlesTable, SceneError> {
    let t = root.table("particles", "particles")?.ok_or_else(|| {
        root.error_here(
            "particles",
            "missing required table [particles] (the particle spacing)",
        )
    })?;
    t.check_keys(
        &["spacing", "origin", "settle_time", "settle_relaxation"],
        "[particles]",
        misplaced,
    )?;
    let spacing = t.req_f64("spacing", "particle spacing l0 in m")?;
    if spacing.value <= 0.0 {
        return Err(t.src().error(
            &spacing.span,
            t.field("spacing"),
            format!("must be positive, got {} m", spacing.value),
        ));
    }
    let origin = t.vec2("origin")?;
    let mut settle = Settle::default();
    if let Some(time) = t.f64("settle_time")? {
        if !(time.value >= 0.0 && time.value.is_finite()) {
            return Err(t.src().error(
                &time.span,
                t.field("settle_time"),
                format!("must be zero or positive, got {} s", time.value),
            ));
        }
        if time.value > MAX_SETTLE_TIME {
            return Err(t.src().error(
                &time.span,
                t.field("settle_time"),
                format!(
                    "must be at most {MAX_SETTLE_TIME} s, got {} s: a layout settles within a \
                     few times sqrt(depth / g), a fraction of a second in a flume and about a \
                     second under 10 m of water, and the run settles it step by step before \
                     t = 0 (check the units)",
                    num(time.value)
                ),
            ));
        }
        settle.time = time.value;
        settle.place = t.src().position(time.span.start);
    }
    if let Some(relaxation) = t.f64("settle_relaxation")? {
        if !(relaxation.value > 0.0 && relaxation.value.is_finite()) {
            return Err(t.src().error(
                &relaxation.span,
                t.field("settle_relaxation"),
                format!("must be positive, got {} s", relaxation.value),
            ));
        }
        settle.relaxation = relaxation.value;
    }
    Ok((spacing, origin, settle))
}

fn read_liquid(root: &Table<'_>) -> Result<FluidProperties, SceneError> {
    let mut liquid = FluidProperties {
        density: 1000.0,
        viscosity: 1.0e-3,
    };
    let Some(t) = root.table("liquid", "liquid")? else {
        return Ok(liquid);
    };
    t.check_keys(&["density", "viscosity"], "[liquid]", misplaced)?;
    if let Some(d) = t.f64("density")? {
        if !(d.value > 0.0 && d.value <= MAX_DENSITY) {
            return Err(t.src().error(
                &d.span,
                t.field("density"),
                format!(
                    "must be positive and at most {MAX_DENSITY:e} kg/m^3 (mercury is 13,534), \
                     got {} kg/m^3; check the units",
                    num(d.value)
                ),
            ));
        }
        liquid.density = d.value;
    }
    if let Some(mu) = t.f64("viscosity")? {
        if mu.value < 0.0 {
            return Err(t.src().error(
                &mu.span,
                t.field("viscosity"),
                format!(
                    "must be zero or positive (dynamic viscosity in Pa.s), got {}",
                    mu.value
                ),
            ));
        }
        liquid.viscosity = mu.value;
    }
    Ok(liquid)
}

/// `[output]`; `dt_min` \[s\] is the scene's shortest step, which a run's end
/// time must not be below (a run shorter than any step it may take).
fn read_output(root: &Table<'_>, dt_min: f64) -> Result<OutputSettings, SceneError> {
    let mut output = OutputSettings {
        end_time: 1.0,
        interval: 0.01,
        vtk_interval: None,
    };
    let Some(t) = root.table("output", "output")? else {
        return Ok(output);
    };
    t.check_keys(
        &["end_time", "interval", "vtk_interval"],
        "[output]",
        misplaced,
    )?;
    let positive = |key: &str| -> Result<Option<At<f64>>, SceneError> {
        match t.f64(key)? {
            Some(v) if v.value <= 0.0 => Err(t.src().error(
                &v.span,
                t.field(key),
                format!("must be a positive time in s, got {}", v.value),
            )),
            v => Ok(v),
        }
    };
    if let Some(v) = positive("end_time")? {
        if v.value < dt_min {
            return Err(t.src().error(
                &v.span,
                t.field("end_time"),
                format!(
                    "{:e} s is shorter than the shortest step the scene allows, \
                     solver.dt_min = {dt_min:e} s",
                    v.value
                ),
            ));
        }
        output.end_time = v.value;
    }
    if let Some(v) = positive("interval")? {
        output.interval = v.value;
    }
    output.vtk_interval = positive("vtk_interval")?.map(|v| v.value);
    Ok(output)
}

/// Rejects a point outside the domain.
fn check_inside(
    t: &Table<'_>,
    field: String,
    p: &At<Vec2>,
    domain: &Aabb,
    what: &str,
) -> Result<(), SceneError> {
    if domain.contains(p.value) {
        Ok(())
    } else {
        Err(t.src().error(
            &p.span,
            field,
            format!(
                "{what} {} lies outside the domain {}",
                show(p.value),
                show_box(domain)
            ),
        ))
    }
}

fn read_region(t: &Table<'_>, domain: &Aabb) -> Result<Region, SceneError> {
    const COMMON: [&str; 4] = ["shape", "phase", "operation", "velocity"];
    let shape_name = t.choice("shape", &["rectangle", "circle", "polygon"])?;
    let shape_name = shape_name
        .ok_or_else(|| {
            t.error_here(
                t.field("shape"),
                "missing required field `shape` (\"rectangle\", \"circle\" or \"polygon\")",
            )
        })?
        .value;
    let own: &[&str] = match shape_name {
        "rectangle" => &["min", "max"],
        "circle" => &["center", "radius"],
        _ => &["points", "thinning"],
    };
    let allowed: Vec<&str> = COMMON.iter().chain(own).copied().collect();
    t.check_keys(
        &allowed,
        &format!("a {shape_name} [[fluid]] region"),
        misplaced,
    )?;

    let phase = match t.choice("phase", &["liquid", "gas"])? {
        Some(p) if p.value == "gas" => Phase::Gas,
        _ => Phase::Liquid,
    };
    let operation = match t.choice("operation", &["add", "subtract"])? {
        Some(o) if o.value == "subtract" => Operation::Subtract,
        _ => Operation::Add,
    };
    let velocity = t.vec2("velocity")?.map_or(Vec2::zeros(), |v| v.value);

    let shape = match shape_name {
        "rectangle" => {
            let (min, max) = read_box(
                t,
                "lower-left corner [x, y] in m",
                "upper-right corner [x, y] in m",
            )?;
            check_inside(t, t.field("min"), &min, domain, "corner")?;
            check_inside(t, t.field("max"), &max, domain, "corner")?;
            Shape::Rectangle {
                min: min.value,
                max: max.value,
            }
        }
        "circle" => {
            let center = t.req_vec2("center", "centre [x, y] in m")?;
            let radius = t.req_f64("radius", "radius in m")?;
            if radius.value <= 0.0 {
                return Err(t.src().error(
                    &radius.span,
                    t.field("radius"),
                    format!("must be positive, got {} m", radius.value),
                ));
            }
            check_inside(t, t.field("center"), &center, domain, "centre")?;
            let r = Vec2::repeat(radius.value);
            let (c, d) = (center.value, domain);
            if !(domain.contains(c - r) && domain.contains(c + r)) {
                return Err(t.src().error(
                    &radius.span,
                    t.field("radius"),
                    format!(
                        "the circle ({} .. {}) reaches outside the domain {}",
                        show(c - r),
                        show(c + r),
                        show_box(d)
                    ),
                ));
            }
            Shape::Circle {
                center: c,
                radius: radius.value,
            }
        }
        _ => {
            let points = t.req_points("points", "vertices [[x, y], ...] in m")?;
            for (k, p) in points.value.iter().enumerate() {
                check_inside(
                    t,
                    format!("{}[{k}]", t.field("points")),
                    p,
                    domain,
                    "vertex",
                )?;
            }
            let vertices: Vec<Vec2> = points.value.iter().map(|p| p.value).collect();
            if let Some(fault) = outline::polygon_fault(&vertices) {
                return Err(t
                    .src()
                    .error(&points.span, t.field("points"), fault.describe()));
            }
            Shape::Polygon { points: vertices }
        }
    };
    Ok(Region {
        phase,
        operation,
        shape,
        velocity,
        thinning: read_thinning(t)?,
    })
}

/// The outlines as the layout follows them, thinned: a polygon thinned past
/// its own width is no region (too few points, no area, or edges that
/// cross), and a wall may bend by at most [`MAX_TURN_DEGREES`].
fn check_outlines(
    src: &Source<'_>,
    scene: &Scene,
    fluid_tables: &[Table<'_>],
    wall_places: &[WallPlaces],
) -> Result<(), SceneError> {
    for (r, region) in scene.regions.iter().enumerate() {
        let Shape::Polygon { points } = geometry::thinned(region, scene.spacing) else {
            continue;
        };
        if let Some(fault) = outline::polygon_fault(&points) {
            let key = if region.thinning.is_some() {
                "thinning"
            } else {
                "points"
            };
            return Err(src.error(
                &fluid_tables[r].place(key),
                format!("fluid[{r}].{key}"),
                format!(
                    "with the points within {} of the line through their neighbours dropped, \
                     the polygon {}: a region thinner than that; give a smaller `thinning`",
                    tolerance_text(region.thinning, scene.spacing),
                    match fault {
                        outline::PolygonFault::TooFewPoints(k) => format!("keeps {k} points"),
                        outline::PolygonFault::ZeroArea => "has no area left".to_string(),
                        outline::PolygonFault::Crossing(a, b) => format!(
                            "crosses itself (kept edges {a} and {b}, edge k running from kept \
                             point k to the next)"
                        ),
                    }
                ),
            ));
        }
    }
    // Bends are checked on the path the layout follows, the thinned one.
    for (w, wall) in scene.walls.iter().enumerate() {
        if let Some(bend) = walls::sharp_bend(wall, scene.spacing, MAX_TURN_DEGREES) {
            let k = bend.vertex;
            let what = if bend.as_given {
                format!("the polyline turns by {:.0} degrees here", bend.degrees)
            } else {
                format!(
                    "the wall turns by {:.0} degrees here once the points within {} of the \
                     line through their neighbours are dropped (a bend, or jitter, tighter \
                     than the lattice can show: smooth the outline or ease the bend; a larger \
                     `thinning` drops jitter)",
                    bend.degrees,
                    tolerance_text(wall.thinning, scene.spacing),
                )
            };
            return Err(src.error(
                &wall_places[w].points[k],
                format!("wall[{w}].points[{k}]"),
                format!(
                    "{what}; at most {MAX_TURN_DEGREES} are supported (split it into separate \
                     walls)"
                ),
            ));
        }
    }
    Ok(())
}

/// The thinning tolerance of an outline whose key is `given`, for a
/// message: "0.0001 m (0.05 l0)", or "0.1 l0" for the default.
fn tolerance_text(given: Option<f64>, l0: f64) -> String {
    match given {
        Some(d) => format!("{} m ({} l0)", num(d), num(d / l0)),
        None => format!("{} l0", outline::TOLERANCE),
    }
}

/// An outline's `thinning` \[m\], if given: zero or positive.
fn read_thinning(t: &Table<'_>) -> Result<Option<f64>, SceneError> {
    match t.f64("thinning")? {
        Some(d) if d.value < 0.0 => Err(t.src().error(
            &d.span,
            t.field("thinning"),
            format!(
                "must be zero or positive (the largest distance in m of a dropped point from \
                 the outline laid out; 0 keeps every point), got {}",
                num(d.value)
            ),
        )),
        d => Ok(d.map(|d| d.value)),
    }
}

fn read_wall(t: &Table<'_>, g: f64) -> Result<(Wall, WallPlaces), SceneError> {
    const COMMON: [&str; 4] = ["type", "layers", "dummy_layers", "motion"];
    let kind = t
        .choice("type", &["tank", "polyline"])?
        .ok_or_else(|| {
            t.error_here(
                t.field("type"),
                "missing required field `type` (\"tank\" or \"polyline\")",
            )
        })?
        .value;
    let own: &[&str] = if kind == "tank" {
        &["min", "max"]
    } else {
        &["points", "thinning"]
    };
    let allowed: Vec<&str> = COMMON.iter().chain(own).copied().collect();
    t.check_keys(&allowed, &format!("a {kind} [[wall]]"), misplaced)?;
    let layers = match t.usize("layers")? {
        Some(l) if l.value == 0 => {
            return Err(t.src().error(
                &l.span,
                t.field("layers"),
                "a wall needs at least 1 layer of wall particles",
            ));
        }
        Some(l) => l.value,
        None => 2,
    };
    let dummy_layers = t.usize("dummy_layers")?.map_or(2, |l| l.value);
    let mut places = WallPlaces {
        min: t.span().clone(),
        max: t.span().clone(),
        points: Vec::new(),
        motion: t.place("motion"),
        layers: t.place("layers"),
        dummy_layers: t.place("dummy_layers"),
    };
    let geometry = if kind == "tank" {
        let (min, max) = read_box(
            t,
            "inner lower-left corner [x, y] in m",
            "inner upper-right corner [x, y] in m",
        )?;
        places.min = min.span;
        places.max = max.span;
        WallGeometry::Tank {
            min: min.value,
            max: max.value,
        }
    } else {
        let points = t.req_points("points", "vertices [[x, y], ...] in m")?;
        if points.value.len() < 2 {
            return Err(t.src().error(
                &points.span,
                t.field("points"),
                format!(
                    "a polyline needs at least 2 points, got {}",
                    points.value.len()
                ),
            ));
        }
        for (k, w) in points.value.windows(2).enumerate() {
            if (w[1].value - w[0].value).norm() == 0.0 {
                return Err(t.src().error(
                    &w[1].span,
                    format!("{}[{}]", t.field("points"), k + 1),
                    "repeats the previous point (a segment of zero length)",
                ));
            }
        }
        places.points = points.value.iter().map(|p| p.span.clone()).collect();
        WallGeometry::Polyline {
            points: points.value.iter().map(|p| p.value).collect(),
        }
    };
    let motion = motion::read_motion(t, g)?;
    Ok((
        Wall {
            geometry,
            layers,
            dummy_layers,
            motion,
            thinning: read_thinning(t)?,
        },
        places,
    ))
}

fn read_probe(
    t: &Table<'_>,
    index: usize,
    spacing: f64,
    domain: &Aabb,
    columns: &mut HashMap<String, (usize, String)>,
) -> Result<ProbeSpec, SceneError> {
    let kind = t
        .choice(
            "type",
            &["pressure", "wave_gauge", "surge_front", "phase_mean"],
        )?
        .ok_or_else(|| {
            t.error_here(
                t.field("type"),
                "missing required field `type` (\"pressure\", \"wave_gauge\", \"surge_front\" \
                 or \"phase_mean\")",
            )
        })?
        .value;
    let own: &[&str] = match kind {
        "pressure" => &["at", "radius"],
        "wave_gauge" => &["x"],
        _ => &[],
    };
    let allowed: Vec<&str> = ["name", "type"].iter().chain(own).copied().collect();
    t.check_keys(&allowed, &format!("a {kind} [[probe]]"), misplaced)?;

    let name = t.req_string("name", "the CSV column name")?;
    if !is_identifier(name.value) {
        return Err(t.src().error(
            &name.span,
            t.field("name"),
            format!(
                "probe name \"{}\" must be non-empty and use only letters, digits and `_` \
                 (it names a CSV column)",
                name.value
            ),
        ));
    }
    let probe_kind = match kind {
        "pressure" => {
            let at = t.req_vec2("at", "the point [x, y] in m")?;
            check_inside(t, t.field("at"), &at, domain, "probe point")?;
            let radius = match t.f64("radius")? {
                Some(r) if r.value <= 0.0 => {
                    return Err(t.src().error(
                        &r.span,
                        t.field("radius"),
                        format!("must be positive, got {} m", r.value),
                    ));
                }
                Some(r) => r.value,
                None => PROBE_RADIUS * spacing,
            };
            ProbeKind::Pressure {
                at: at.value,
                radius,
            }
        }
        "wave_gauge" => {
            let x = t.req_f64("x", "the gauge position x in m")?;
            if !(domain.min.x..=domain.max.x).contains(&x.value) {
                return Err(t.src().error(
                    &x.span,
                    t.field("x"),
                    format!(
                        "x = {} lies outside the domain, which spans x = {} .. {}",
                        x.value, domain.min.x, domain.max.x
                    ),
                ));
            }
            ProbeKind::WaveGauge { x: x.value }
        }
        "surge_front" => ProbeKind::SurgeFront,
        _ => ProbeKind::PhaseMean,
    };
    // Names must give distinct CSV columns (phase_mean writes four).
    let written: Vec<String> = match probe_kind {
        ProbeKind::PhaseMean => ["x", "y", "u", "v"]
            .iter()
            .map(|s| format!("{}_{s}", name.value))
            .collect(),
        _ => vec![name.value.to_string()],
    };
    for column in &written {
        if crate::run::Recorder::COLUMNS.contains(&column.as_str()) {
            let message = format!(
                "CSV column \"{column}\" of this probe is one of the diagnostics' own columns; \
                 choose another name"
            );
            return Err(t.src().error(&name.span, t.field("name"), message));
        }
        if let Some((other, other_name)) = columns.get(column) {
            let message = if other_name == name.value {
                format!(
                    "duplicate probe name \"{}\" (also probe[{other}])",
                    name.value
                )
            } else {
                format!(
                    "CSV column \"{column}\" of this probe is also written by probe[{other}] \
                     (\"{other_name}\"; a phase_mean probe NAME writes NAME_x, NAME_y, NAME_u, \
                     NAME_v); choose another name"
                )
            };
            return Err(t.src().error(&name.span, t.field("name"), message));
        }
    }
    for column in written {
        columns.insert(column, (index, name.value.to_string()));
    }
    Ok(ProbeSpec {
        name: name.value.to_string(),
        kind: probe_kind,
    })
}

/// The `min` and `max` corners of a box; `max` must exceed `min` in x and y.
fn read_box(
    t: &Table<'_>,
    min_what: &str,
    max_what: &str,
) -> Result<(At<Vec2>, At<Vec2>), SceneError> {
    let min = t.req_vec2("min", min_what)?;
    let max = t.req_vec2("max", max_what)?;
    if !(min.value.x < max.value.x && min.value.y < max.value.y) {
        return Err(t.src().error(
            &max.span,
            t.field("max"),
            format!(
                "must exceed min = {} in both x and y, got {}",
                show(min.value),
                show(max.value)
            ),
        ));
    }
    Ok((min, max))
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
[domain]
min = [-0.25, -0.25]
max = [1.25, 1.25]

[particles]
spacing = 0.05

[[fluid]]
shape = "rectangle"
min = [0.0, 0.0]
max = [0.5, 0.5]

[[wall]]
type = "tank"
min = [0.0, 0.0]
max = [1.0, 1.0]
"#;

    fn err(text: &str) -> SceneError {
        Scene::parse(text, Path::new("t.toml")).expect_err("should be rejected")
    }

    #[test]
    fn a_motion_direction_of_tiny_components_is_still_a_direction() {
        let wall = "[[wall]]\ntype = \"polyline\"\npoints = [[1.05, 0.0], [1.05, 1.0]]\n";
        let motion = "[wall.motion]\ntype = \"sine\"\namplitude = 0.01\nperiod = 1.0\n";
        let s = Scene::parse(
            &format!("{BASE}{wall}{motion}direction = [1e-320, -1e-320]\n"),
            Path::new("t.toml"),
        )
        .unwrap();
        let d = s.walls[1].motion.as_ref().unwrap().direction;
        let expected = Vec2::new(1.0, -1.0).normalize();
        assert!((d - expected).norm() < 1e-15, "{d:?}");
        let e = err(&format!("{BASE}{wall}{motion}direction = [0.0, -0.0]\n"));
        assert_eq!(e.field, "wall[1].motion.direction");
    }

    #[test]
    fn a_lattice_origin_far_from_the_domain_is_refused_at_the_origin() {
        let far = BASE.replace("spacing = 0.05", "spacing = 0.05\norigin = [1e300, 0.0]");
        let e = err(&far);
        assert_eq!((e.field.as_str(), e.line), ("particles.origin", 8));
        assert!(
            e.message.contains("put the origin in or near the domain"),
            "{e}"
        );
        // Real-world coordinates are fine: the origin in the domain's corner.
        let utm = BASE
            .replace("spacing = 0.05", "spacing = 0.05\norigin = [500000.0, 0.0]")
            .replace("[-0.25, -0.25]", "[499999.75, -0.25]")
            .replace("max = [1.25, 1.25]", "max = [500001.25, 1.25]")
            .replace("min = [0.0, 0.0]", "min = [500000.0, 0.0]")
            .replace("max = [0.5, 0.5]", "max = [500000.5, 0.5]")
            .replace("max = [1.0, 1.0]", "max = [500001.0, 1.0]");
        let s = Scene::parse(&utm, Path::new("t.toml")).unwrap();
        let liquid = s
            .build_particles()
            .unwrap()
            .count(crate::particles::Kind::Liquid);
        assert_eq!(liquid, 100);
    }

    #[test]
    fn a_table_given_twice_is_named() {
        let e = err(&format!(
            "{BASE}\n[output]\nend_time = 1.0\n[output]\ninterval = 0.1\n"
        ));
        assert!(
            e.message.contains("duplicate key (`output`)"),
            "{}",
            e.message
        );
        assert!(e.message.contains("given twice"), "{}", e.message);
    }

    #[test]
    fn base_scene_loads_with_defaults() {
        let s = Scene::parse(BASE, Path::new("dir/base.toml")).unwrap();
        assert_eq!(s.name, "base");
        assert_eq!(s.gravity, Vec2::new(0.0, -9.81));
        assert_eq!(s.liquid.density, 1000.0);
        assert_eq!(s.walls[0].layers, 2);
        assert_eq!(s.output.end_time, 1.0);
        assert_eq!(s.solver, SolverSettings::default());
        assert_eq!(
            s.build_particles()
                .unwrap()
                .count(crate::particles::Kind::Liquid),
            100
        );
    }

    #[test]
    fn a_negative_count_is_asked_for_as_a_whole_number() {
        let e = err(&format!("{BASE}\n[solver]\ncg_max_iterations = -5\n"));
        assert_eq!(e.field, "solver.cg_max_iterations");
        assert!(
            e.message
                .contains("expected a whole number (no sign, no decimal point)")
                && !e.message.contains("usize"),
            "{e}"
        );
    }

    #[test]
    fn positions_point_at_the_value() {
        let e = err(&BASE.replace("spacing = 0.05", "spacing = -0.05"));
        assert_eq!(
            (e.line, e.column, e.field.as_str()),
            (7, 11, "particles.spacing")
        );
        assert!(
            e.to_string()
                .starts_with("t.toml:7:11: particles.spacing: "),
            "{e}"
        );
        let e = err(&BASE.replace("[particles]\n", "[particles]\nfoo = 1\n"));
        assert_eq!(
            (e.line, e.column, e.field.as_str()),
            (7, 1, "particles.foo")
        );
    }

    #[test]
    fn solver_errors_name_the_key() {
        let e = err(&format!("{BASE}\n[solver]\ncourant = 2.0\n"));
        assert_eq!((e.line, e.field.as_str()), (20, "solver.courant"));
        let e = err(&format!("{BASE}\n[solver]\ncourant = 0.1\nbogus = 1\n"));
        assert_eq!((e.line, e.field.as_str()), (21, "solver.bogus"));
        let e = err(&format!("{BASE}\n[physics]\nviscosity = 1\n"));
        assert_eq!((e.line, e.field.as_str()), (20, "physics.viscosity"));
    }

    #[test]
    fn the_reacting_hold_is_read_and_capped_at_n0_a2() {
        let load = |lines: &str| {
            let text = format!("{BASE}\n[two_phase]\n{lines}\n");
            Scene::parse(&text, Path::new("t.toml")).unwrap().two_phase
        };
        let held = load("reacting_hold = 7");
        assert_eq!((held.reacting_hold, held.n0_a2_held()), (7.0, 7.0));
        assert_eq!(load("n0_a2 = 10").n0_a2_held(), 10.0, "no hold by default");
        assert_eq!(load("reacting_hold = 12").n0_a2_held(), 10.0);
        let e = err(&format!("{BASE}\n[two_phase]\nreacting_hold = -1\n"));
        assert_eq!((e.line, e.field.as_str()), (20, "two_phase.reacting_hold"));
    }

    #[test]
    fn misplaced_gravity_gets_a_hint() {
        let e = err(&BASE.replace("spacing = 0.05", "spacing = 0.05\ngravity = [0, -9.81]"));
        assert_eq!(e.field, "particles.gravity");
        assert!(e.message.contains("top-level"), "{e}");
    }

    #[test]
    fn probe_columns_must_not_shadow_the_diagnostics() {
        let e = err(&format!(
            "{BASE}\n[[probe]]\nname = \"gas\"\ntype = \"phase_mean\"\n"
        ));
        assert_eq!(e.field.as_str(), "probe[0].name");
        assert!(e.message.contains("\"gas_x\""), "{}", e.message);
    }

    #[test]
    fn probe_columns_must_be_distinct() {
        let text = format!(
            "{BASE}\n[[probe]]\nname = \"liquid\"\ntype = \"phase_mean\"\n\n[[probe]]\nname = \"liquid_x\"\ntype = \"surge_front\"\n"
        );
        let e = err(&text);
        assert_eq!((e.line, e.field.as_str()), (24, "probe[1].name"));
        assert!(e.message.contains("probe[0] (\"liquid\""), "{}", e.message);
        // The other way round: a single column first, then the probe whose
        // columns include it; and a name given twice.
        let text = format!(
            "{BASE}\n[[probe]]\nname = \"liquid_x\"\ntype = \"surge_front\"\n\n[[probe]]\nname = \"liquid\"\ntype = \"phase_mean\"\n"
        );
        let e = err(&text);
        assert_eq!(e.field.as_str(), "probe[1].name");
        assert!(e.message.contains("\"liquid_x\""), "{}", e.message);
        let text = format!(
            "{BASE}\n[[probe]]\nname = \"front\"\ntype = \"surge_front\"\n\n[[probe]]\nname = \"front\"\ntype = \"surge_front\"\n"
        );
        let e = err(&text);
        assert!(
            e.message.starts_with("duplicate probe name"),
            "{}",
            e.message
        );
    }

    #[test]
    fn display_without_place_or_field() {
        let e = SceneError {
            file: "a.toml".into(),
            line: 0,
            column: 0,
            field: String::new(),
            message: "cannot read".into(),
        };
        assert_eq!(e.to_string(), "a.toml: cannot read");
    }
}
