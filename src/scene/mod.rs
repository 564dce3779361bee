//! Scene files: what a run simulates.
//!
//! A scene is a TOML file (format: `docs/scene-format.md`). [`Scene::load`]
//! parses and validates it; every rejection is a [`SceneError`] naming the file,
//! line, column and field. [`Scene::build_particles`] lays the fluid regions and
//! the wall and dummy layers on the particle lattice.

mod geometry;
mod load;
mod outline;
mod walls;

pub use load::SceneError;
/// How far from the line through its neighbours a traced point may lie and
/// still be dropped from the layout, in `l0`.
pub use outline::TOLERANCE as THINNING_TOLERANCE;

use crate::particles::{Particles, Vec2};
use crate::probes::ProbeSpec;
use crate::profiles::ProfileSpec;
use crate::solver::settings::{GasSettings, Physics, SolverSettings, TwoPhaseSettings};
use crate::wall_motion::{MovingWalls, WallMotion};
use std::path::{Path, PathBuf};

/// A validated scene. All lengths in metres, times in seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file the scene came from (for messages); `<string>` if parsed from text.
    pub source: PathBuf,
    /// The scene text as read, verbatim: a checkpoint stores it so that a
    /// resumed run rebuilds exactly this scene even if the file has changed.
    pub text: String,
    /// Human-readable name (defaults to the file stem).
    pub name: String,
    /// Box the particles must stay inside; leaving it ends the run.
    pub domain: Aabb,
    /// Particle spacing l0 \[m\].
    pub spacing: f64,
    /// Lattice origin \[m\]: particles sit at `origin + (i + ½, j + ½) l0`.
    pub origin: Vec2,
    /// Damped motion before t = 0 that fits the lattice to walls at an angle.
    pub settle: Settle,
    /// Gravitational acceleration \[m/s²\].
    pub gravity: Vec2,
    pub liquid: FluidProperties,
    /// The gas phase; used only if a region has `phase = "gas"`.
    pub gas: GasSettings,
    pub regions: Vec<Region>,
    pub walls: Vec<Wall>,
    pub physics: Physics,
    pub solver: SolverSettings,
    pub two_phase: TwoPhaseSettings,
    pub output: OutputSettings,
    pub probes: Vec<ProbeSpec>,
    /// Velocity profiles written at chosen times (`[[profile]]`).
    pub profiles: Vec<ProfileSpec>,
}

/// Damped motion under gravity before the clock starts (`[particles]
/// settle_time`). A wall at an angle to the lattice leaves the fluid next to
/// it half a spacing short on average (the lattice points nearer than ½ l0
/// to the wall's line are clipped, over a staircase), so that fluid starts
/// below the free-surface threshold with zero pressure and falls onto the
/// wall (on the breaking wave's slope: 0.7 m/s and 11 kPa at t = 0.015 s).
/// Settling lets it fall with its velocity damped, then starts at rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settle {
    /// Length of the settling \[s\]; 0 (the default): none.
    pub time: f64,
    /// Decay time of the velocities while settling \[s\]: after each step
    /// of `Δt` they are scaled by `1 − Δt / relaxation`.
    pub relaxation: f64,
    /// Line and column of `settle_time` in the scene file, for messages
    /// (`(0, 0)` when the key is absent).
    pub place: (usize, usize),
}

impl Default for Settle {
    fn default() -> Self {
        Settle {
            time: 0.0,
            relaxation: 0.01,
            place: (0, 0),
        }
    }
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec2,
    pub max: Vec2,
}

impl Aabb {
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }
}

/// Material properties of one phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidProperties {
    /// Density ρ \[kg/m³\].
    pub density: f64,
    /// Dynamic viscosity μ \[Pa·s\].
    pub viscosity: f64,
}

impl FluidProperties {
    /// Kinematic viscosity ν = μ / ρ \[m²/s\].
    pub fn kinematic_viscosity(&self) -> f64 {
        self.viscosity / self.density
    }
}

/// The phase a fluid region fills.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Liquid,
    Gas,
}

/// Whether a region adds lattice points or removes them from earlier regions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operation {
    Add,
    Subtract,
}

/// A fluid region; regions are applied in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    pub phase: Phase,
    pub operation: Operation,
    pub shape: Shape,
    /// Initial velocity \[m/s\].
    pub velocity: Vec2,
    /// A polygon's `thinning` \[m\]: vertices within it of the line through
    /// the kept ones around them are dropped from the layout. `None` for
    /// [`THINNING_TOLERANCE`] `· l0`.
    pub thinning: Option<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Rectangle {
        min: Vec2,
        max: Vec2,
    },
    Circle {
        center: Vec2,
        radius: f64,
    },
    /// A simple polygon, vertices in order (either orientation).
    Polygon {
        points: Vec<Vec2>,
    },
}

/// A solid boundary, laid as `layers` wall layers and `dummy_layers` dummy layers.
#[derive(Clone, Debug, PartialEq)]
pub struct Wall {
    pub geometry: WallGeometry,
    /// Layers of wall particles (in the pressure solve).
    pub layers: usize,
    /// Layers of dummy particles behind them (number density only).
    pub dummy_layers: usize,
    /// `None` for a fixed wall.
    pub motion: Option<WallMotion>,
    /// A polyline's `thinning` \[m\], as [`Region::thinning`].
    pub thinning: Option<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum WallGeometry {
    /// An open-topped tank whose inner faces are the sides and bottom of the box.
    Tank { min: Vec2, max: Vec2 },
    /// A polyline; the solid lies on the right-hand side when walking from the
    /// first point to the last (a left-to-right line has its solid below).
    Polyline { points: Vec<Vec2> },
}

/// An outline laid out along fewer of its points than given
/// ([`Scene::thinned_outlines`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ThinnedOutline {
    /// The scene field of the points, as `wall[1].points`.
    pub field: String,
    /// Points given, and points the layout follows.
    pub given: usize,
    pub kept: usize,
    /// The largest distance \[m\] of a dropped point from the kept outline.
    pub tolerance: f64,
}

/// `[output]`: what a run writes and when.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputSettings {
    /// Simulated time the run ends at unless `--until` says otherwise \[s\].
    pub end_time: f64,
    /// Interval between rows of `diagnostics.csv` \[s\].
    pub interval: f64,
    /// Interval between VTK frames \[s\]; `None` writes none unless `--vtk-every`.
    pub vtk_interval: Option<f64>,
}

impl Scene {
    /// Reads, parses and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        load::load(path)
    }

    /// Parses and validates scene text; `source` names it in messages.
    pub fn parse(text: &str, source: &Path) -> Result<Scene, SceneError> {
        load::parse(text, source)
    }

    /// An error about `field` (a dotted path: `liquid.viscosity`,
    /// `fluid[1].velocity`) found after loading, at the place in the scene
    /// file that gives it (the nearest table on its path, or line 1, if the
    /// file leaves it to its default).
    pub fn error_at(&self, field: &str, message: impl Into<String>) -> SceneError {
        load::error_at(&self.text, &self.source, field, message.into())
    }

    /// Lays out the particles: fluid regions on the lattice, clipped by the
    /// walls, then the wall and dummy layers.
    pub fn build_particles(&self) -> Result<Particles, SceneError> {
        geometry::build_particles(self)
    }

    /// The walls and polygons laid out along fewer vertices than given (those
    /// within their thinning tolerance of the line through their neighbours
    /// are dropped), in scene order.
    pub fn thinned_outlines(&self) -> Vec<ThinnedOutline> {
        geometry::thinning(self)
    }

    /// The walls with a `motion`, and which of `particles` belong to each.
    /// `particles` must be this scene's set as [`Scene::build_particles`]
    /// made it, possibly advanced in time: particles are found by id, and
    /// the rest positions are the layout's, not the current ones. An error
    /// says how `particles` does not fit the layout.
    pub fn moving_walls(&self, particles: &Particles) -> Result<MovingWalls, String> {
        let mut walls = MovingWalls::default();
        if self.walls.iter().all(|w| w.motion.is_none()) {
            return Ok(walls);
        }
        let boundary = walls::boundary_points(self);
        let n = particles.len();
        let Some(first_id) = n.checked_sub(boundary.len()) else {
            return Err(format!(
                "{n} particles, but the scene lays out {} wall and dummy particles",
                boundary.len()
            ));
        };
        let mut index_of = vec![u32::MAX; n];
        for (i, &id) in particles.id.iter().enumerate() {
            match index_of.get_mut(id as usize) {
                Some(slot) if *slot == u32::MAX => *slot = i as u32,
                _ => return Err(format!("particle ids are not 0..{n} each once")),
            }
        }
        for (w, wall) in self.walls.iter().enumerate() {
            let Some(motion) = &wall.motion else { continue };
            let mut members = Vec::new();
            let mut rest = Vec::new();
            for (k, b) in boundary.iter().enumerate().filter(|(_, b)| b.wall == w) {
                let i = index_of[first_id + k];
                if particles.kind[i as usize] != b.kind {
                    return Err(format!(
                        "particle {} is {}, the layout of wall {w} has a {} there",
                        first_id + k,
                        particles.kind[i as usize].name(),
                        b.kind.name()
                    ));
                }
                members.push(i);
                rest.push(b.position);
            }
            walls.push(motion.clone(), members, rest);
        }
        Ok(walls)
    }
}
