//! Particle layout of a scene.
//!
//! **Fluid.** Candidate points are the lattice `origin + (i + ½, j + ½) l0`. A
//! point belongs to a shape if it lies inside it by more than `1e-6 l0`, so a
//! point exactly on a boundary is out, consistently for every shape. Regions
//! are applied in file order: a point is kept if the last region containing it
//! adds (that region's initial velocity is used). Points on the solid side of a
//! wall, or closer than `½ l0` to its surface line, are clipped, so fluid laid
//! out on the same lattice as a tank fills it exactly. The wall and dummy
//! layers are laid out by [`super::walls`].
//!
//! **Thinning.** Walls and polygons are laid out along their vertices less
//! those within a tenth of `l0` of the line through their neighbours
//! ([`super::outline`]), so a finely sampled bed gets layers `l0` apart.
//!
//! Cost: `O(N (R + S))` for `N` candidate lattice points, `R` regions and `S`
//! wall segments after thinning; the wall dedupe uses a hash grid, `O(B)` for
//! `B` boundary points.

use super::outline::{self, closest_on_segment};
use super::walls::{self, Path};
use super::{
    Aabb, Operation, Phase, Region, Scene, SceneError, Shape, ThinnedOutline, WallGeometry,
};
use crate::particles::{Kind, Particles, Vec2};

/// Most particles a scene may have (estimated before anything is allocated).
pub(super) const MAX_PARTICLES: f64 = 5_000_000.0;

/// Inside/outside tolerance, as a fraction of `l0`.
pub(super) const TOLERANCE: f64 = 1e-6;

/// Why a layout failed; [`LayoutProblem::field`] names the scene field.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum LayoutProblem {
    /// Estimated particle count above [`MAX_PARTICLES`].
    TooMany(f64),
    /// An adding region holds no lattice point at all.
    RegionEmpty(usize),
    /// Every lattice point of an adding region (the first index) is inside
    /// or next to a wall; the second is the wall that takes most of them.
    RegionInsideWall(usize, usize),
    /// After all regions and clipping, no fluid particle is left.
    NoFluid,
}

impl LayoutProblem {
    pub fn field(&self) -> String {
        match self {
            LayoutProblem::TooMany(_) => "particles.spacing".into(),
            LayoutProblem::RegionEmpty(i) | LayoutProblem::RegionInsideWall(i, _) => {
                format!("fluid[{i}]")
            }
            LayoutProblem::NoFluid => "fluid".into(),
        }
    }

    pub fn message(&self, spacing: f64) -> String {
        match self {
            LayoutProblem::TooMany(n) => format!(
                "spacing {spacing} m would give about {n:.0} particles, more than the limit of \
                 {MAX_PARTICLES:.0}; use a coarser spacing or smaller regions"
            ),
            LayoutProblem::RegionEmpty(_) => format!(
                "the region contains no lattice point (points sit at origin + (i + 1/2, j + 1/2) \
                 * {spacing} m); make it larger or move it"
            ),
            LayoutProblem::RegionInsideWall(_, w) => format!(
                "the region lies entirely inside the walls: every lattice point of it is on the \
                 solid side of a wall or within half a spacing of its surface (wall[{w}] takes \
                 the most of them)"
            ),
            LayoutProblem::NoFluid => {
                "the scene has no fluid particles: the regions subtract everything they add".into()
            }
        }
    }
}

/// Lays out every particle: fluid first (regions in order, each row by row from
/// the bottom), then wall particles, then dummy particles.
pub(super) fn build_particles(scene: &Scene) -> Result<Particles, SceneError> {
    let problem = |p: LayoutProblem| SceneError {
        file: scene.source.clone(),
        line: 0,
        column: 0,
        field: p.field(),
        message: p.message(scene.spacing),
    };
    check_estimate(scene).map_err(problem)?;
    let fluid = fluid_points(scene).map_err(problem)?;
    let boundary = walls::boundary_points(scene);
    let mut particles = Particles::default();
    for (position, velocity, phase) in fluid {
        let kind = match phase {
            Phase::Liquid => Kind::Liquid,
            Phase::Gas => Kind::Gas,
        };
        particles.push(kind, position);
        *particles.velocity.last_mut().expect("just pushed") = velocity;
    }
    for b in boundary {
        particles.push(b.kind, b.position);
    }
    Ok(particles)
}

/// Rejects scenes whose estimated particle count exceeds [`MAX_PARTICLES`].
pub(super) fn check_estimate(scene: &Scene) -> Result<(), LayoutProblem> {
    let n = estimate_particles(scene);
    if n > MAX_PARTICLES {
        Err(LayoutProblem::TooMany(n))
    } else {
        Ok(())
    }
}

/// An upper estimate of the particle count: the lattice points the adding
/// regions' bounding boxes hold, plus the wall layers.
pub(super) fn estimate_particles(scene: &Scene) -> f64 {
    let l0 = scene.spacing;
    let fluid: f64 = scene
        .regions
        .iter()
        .filter(|r| r.operation == Operation::Add)
        .map(|r| {
            let b = shape_bounds(&r.shape);
            ((b.max.x - b.min.x) / l0 + 2.0) * ((b.max.y - b.min.y) / l0 + 2.0)
        })
        .sum();
    let walls: f64 = scene
        .walls
        .iter()
        .map(|w| {
            let t = (w.layers + w.dummy_layers) as f64;
            let poly = Path::of_wall(w, l0).points;
            poly.windows(2)
                .map(|s| ((s[1] - s[0]).norm() / l0 + 1.0 + 2.0 * t) * t)
                .sum::<f64>()
        })
        .sum();
    fluid + walls
}

/// A region's shape as the layout uses it: a polygon thinned, others as
/// they are.
pub(super) fn thinned(region: &Region, l0: f64) -> Shape {
    match &region.shape {
        Shape::Polygon { points } => {
            let kept =
                outline::kept_polygon_vertices(points, outline::tolerance(region.thinning, l0));
            Shape::Polygon {
                points: kept.iter().map(|&k| points[k]).collect(),
            }
        }
        other => other.clone(),
    }
}

/// The walls and polygons whose layout drops some of their vertices: the
/// scene field, and how many vertices were given and kept.
pub(super) fn thinning(scene: &Scene) -> Vec<ThinnedOutline> {
    let l0 = scene.spacing;
    let mut out = Vec::new();
    for (r, region) in scene.regions.iter().enumerate() {
        if let (Shape::Polygon { points }, Shape::Polygon { points: kept }) =
            (&region.shape, thinned(region, l0))
            && kept.len() < points.len()
        {
            out.push(ThinnedOutline {
                field: format!("fluid[{r}].points"),
                given: points.len(),
                kept: kept.len(),
                tolerance: outline::tolerance(region.thinning, l0),
            });
        }
    }
    for (w, wall) in scene.walls.iter().enumerate() {
        if let WallGeometry::Polyline { points } = &wall.geometry {
            let kept = Path::of_wall(wall, l0).points.len();
            if kept < points.len() {
                out.push(ThinnedOutline {
                    field: format!("wall[{w}].points"),
                    given: points.len(),
                    kept,
                    tolerance: outline::tolerance(wall.thinning, l0),
                });
            }
        }
    }
    out
}

/// Bounding box of a shape.
pub(super) fn shape_bounds(shape: &Shape) -> Aabb {
    match shape {
        Shape::Rectangle { min, max } => Aabb {
            min: *min,
            max: *max,
        },
        Shape::Circle { center, radius } => Aabb {
            min: center - Vec2::new(*radius, *radius),
            max: center + Vec2::new(*radius, *radius),
        },
        Shape::Polygon { points } => points_bounds(points),
    }
}

pub(super) fn points_bounds(points: &[Vec2]) -> Aabb {
    let mut b = Aabb {
        min: Vec2::repeat(f64::INFINITY),
        max: Vec2::repeat(f64::NEG_INFINITY),
    };
    for p in points {
        b.min = b.min.inf(p);
        b.max = b.max.sup(p);
    }
    b
}

/// Whether `p` lies inside `shape` by more than `tol`.
fn inside(shape: &Shape, p: Vec2, tol: f64) -> bool {
    match shape {
        Shape::Rectangle { min, max } => {
            p.x > min.x + tol && p.x < max.x - tol && p.y > min.y + tol && p.y < max.y - tol
        }
        Shape::Circle { center, radius } => (p - center).norm() < radius - tol,
        Shape::Polygon { points } => {
            let n = points.len();
            let mut crossings = false;
            for k in 0..n {
                let (a, b) = (points[k], points[(k + 1) % n]);
                if closest_on_segment(a, b, p).1 <= tol {
                    return false;
                }
                // Even-odd rule: count edges crossing the ray to +x.
                if (a.y > p.y) != (b.y > p.y) {
                    let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                    if x > p.x {
                        crossings = !crossings;
                    }
                }
            }
            crossings
        }
    }
}

/// The fluid particles (position, velocity): regions in order, row by row.
pub(super) fn fluid_points(scene: &Scene) -> Result<Vec<(Vec2, Vec2, Phase)>, LayoutProblem> {
    let l0 = scene.spacing;
    let tol = TOLERANCE * l0;
    let near = 0.5 * l0 - tol;
    let paths: Vec<Path> = scene.walls.iter().map(|w| Path::of_wall(w, l0)).collect();
    let clipped_by = |p: Vec2| paths.iter().position(|w| w.clips(p, near));
    let shapes: Vec<Shape> = scene.regions.iter().map(|r| thinned(r, l0)).collect();
    let lattice =
        |i: i64, j: i64| scene.origin + Vec2::new((i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0);
    let mut out = Vec::new();
    for (r, region) in scene.regions.iter().enumerate() {
        if region.operation != Operation::Add {
            continue;
        }
        let shape = &shapes[r];
        let b = shape_bounds(shape);
        let lo = (b.min - scene.origin) / l0 - Vec2::repeat(0.5);
        let hi = (b.max - scene.origin) / l0 - Vec2::repeat(0.5);
        let (mut own, mut survivors) = (0usize, 0usize);
        let mut clipped = vec![0usize; paths.len()];
        for j in lo.y.floor() as i64..=hi.y.ceil() as i64 {
            for i in lo.x.floor() as i64..=hi.x.ceil() as i64 {
                let p = lattice(i, j);
                if !inside(shape, p, tol) {
                    continue;
                }
                own += 1;
                if let Some(w) = clipped_by(p) {
                    clipped[w] += 1;
                    continue;
                }
                survivors += 1;
                // A later region containing the point decides its fate.
                let overridden = shapes[r + 1..].iter().any(|later| inside(later, p, tol));
                if !overridden {
                    out.push((p, region.velocity, region.phase));
                }
            }
        }
        if own == 0 {
            return Err(LayoutProblem::RegionEmpty(r));
        }
        if survivors == 0 {
            let most = (0..clipped.len()).max_by_key(|&w| (clipped[w], usize::MAX - w));
            return Err(LayoutProblem::RegionInsideWall(r, most.unwrap_or(0)));
        }
    }
    if out.is_empty() {
        return Err(LayoutProblem::NoFluid);
    }
    Ok(out)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::probes::ProbeSpec;
    use crate::scene::{FluidProperties, OutputSettings, Phase, Region, Wall};
    use crate::solver::settings::{GasSettings, Physics, SolverSettings, TwoPhaseSettings};
    use std::path::PathBuf;

    pub(in crate::scene) fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    pub(in crate::scene) fn rect(min: Vec2, max: Vec2, operation: Operation) -> Region {
        Region {
            phase: Phase::Liquid,
            operation,
            shape: Shape::Rectangle { min, max },
            velocity: Vec2::zeros(),
            thinning: None,
        }
    }

    pub(in crate::scene) fn tank(min: Vec2, max: Vec2) -> Wall {
        Wall {
            geometry: WallGeometry::Tank { min, max },
            layers: 2,
            dummy_layers: 2,
            motion: None,
            thinning: None,
        }
    }

    pub(in crate::scene) fn scene(spacing: f64, regions: Vec<Region>, walls: Vec<Wall>) -> Scene {
        Scene {
            source: PathBuf::from("<test>"),
            text: String::new(),
            name: "test".into(),
            domain: Aabb {
                min: v(-10.0, -10.0),
                max: v(10.0, 10.0),
            },
            spacing,
            origin: Vec2::zeros(),
            settle: Default::default(),
            gravity: v(0.0, -9.81),
            liquid: FluidProperties {
                density: 1000.0,
                viscosity: 1e-3,
            },
            gas: GasSettings::default(),
            regions,
            walls,
            physics: Physics::default(),
            two_phase: TwoPhaseSettings::default(),
            solver: SolverSettings::default(),
            output: OutputSettings {
                end_time: 1.0,
                interval: 0.01,
                vtk_interval: None,
            },
            probes: Vec::<ProbeSpec>::new(),
            profiles: Vec::new(),
        }
    }

    /// Distance from `p` to the nearest other point of `ps` (brute force).
    pub(in crate::scene) fn nearest(ps: &[Vec2], i: usize) -> f64 {
        ps.iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, q)| (q - ps[i]).norm())
            .fold(f64::INFINITY, f64::min)
    }

    pub(in crate::scene) fn on_lattice(p: Vec2, l0: f64) -> bool {
        let f = |x: f64| {
            let u = x / l0 - 0.5;
            (u - u.round()).abs() < 1e-9
        };
        f(p.x) && f(p.y)
    }

    #[test]
    fn boundary_tolerance_excludes_points_on_the_edge() {
        let l0 = 0.01;
        let s = scene(
            l0,
            vec![rect(v(0.0, 0.0), v(0.035, 0.02), Operation::Add)],
            vec![],
        );
        let fluid = fluid_points(&s).unwrap();
        // x = 0.005, 0.015, 0.025 are in; 0.035 is on the edge and out.
        assert_eq!(fluid.len(), 3 * 2);
    }

    #[test]
    fn fluid_below_a_bed_is_clipped_and_reported() {
        let l0 = 0.01;
        let bed = Wall {
            geometry: WallGeometry::Polyline {
                points: vec![v(0.0, 0.1), v(1.0, 0.1)],
            },
            layers: 2,
            dummy_layers: 2,
            motion: None,
            thinning: None,
        };
        let above = rect(v(0.0, 0.1), v(0.2, 0.2), Operation::Add);
        let below = rect(v(0.0, 0.0), v(0.2, 0.1), Operation::Add);
        let s = scene(l0, vec![above.clone()], vec![bed.clone()]);
        assert_eq!(fluid_points(&s).unwrap().len(), 20 * 10);
        let s = scene(l0, vec![above.clone(), below.clone()], vec![bed.clone()]);
        assert_eq!(fluid_points(&s), Err(LayoutProblem::RegionInsideWall(1, 0)));
        // The message names the wall that swallows the region, not the first.
        let far = Wall {
            geometry: WallGeometry::Polyline {
                points: vec![v(0.9, 0.0), v(0.9, 0.3)],
            },
            ..bed.clone()
        };
        let s = scene(l0, vec![above, below], vec![far, bed]);
        assert_eq!(fluid_points(&s), Err(LayoutProblem::RegionInsideWall(1, 1)));
    }

    #[test]
    fn regions_apply_in_order() {
        let l0 = 0.1;
        let mut second = rect(v(0.0, 0.0), v(0.5, 1.0), Operation::Add);
        second.velocity = v(1.0, 0.0);
        let regions = vec![
            rect(v(0.0, 0.0), v(1.0, 1.0), Operation::Add),
            rect(v(0.0, 0.0), v(1.0, 0.5), Operation::Subtract),
            second,
        ];
        let s = scene(l0, regions, vec![]);
        let fluid = fluid_points(&s).unwrap();
        // Top half of the right side from the first region, the whole left
        // half (moving) from the third.
        assert_eq!(fluid.len(), 5 * 5 + 5 * 10);
        assert!(
            fluid[..25]
                .iter()
                .all(|f| f.0.x > 0.5 && f.0.y > 0.5 && f.1 == Vec2::zeros())
        );
        assert!(
            fluid[25..]
                .iter()
                .all(|f| f.0.x < 0.5 && f.1 == v(1.0, 0.0))
        );
        // Rows from the bottom, left to right.
        assert!(
            fluid[25..]
                .windows(2)
                .all(|w| (w[0].0.y, w[0].0.x) < (w[1].0.y, w[1].0.x))
        );
        let s = scene(
            l0,
            vec![
                rect(v(0.0, 0.0), v(1.0, 1.0), Operation::Add),
                rect(v(-1.0, -1.0), v(2.0, 2.0), Operation::Subtract),
            ],
            vec![],
        );
        assert_eq!(fluid_points(&s), Err(LayoutProblem::NoFluid));
    }

    #[test]
    fn circle_and_polygon_shapes() {
        let l0 = 0.01;
        let circle = Region {
            phase: Phase::Liquid,
            operation: Operation::Add,
            shape: Shape::Circle {
                center: v(0.5, 0.5),
                radius: 0.2,
            },
            velocity: Vec2::zeros(),
            thinning: None,
        };
        let s = scene(l0, vec![circle], vec![]);
        let n = fluid_points(&s).unwrap().len() as f64;
        let area = std::f64::consts::PI * 0.04 / (l0 * l0);
        assert!((n - area).abs() < 0.02 * area, "{n} vs {area}");
        // A right triangle with legs of 10 l0 on lattice lines: the points
        // strictly below the diagonal x + y < 0.1.
        let triangle = Region {
            phase: Phase::Liquid,
            operation: Operation::Add,
            shape: Shape::Polygon {
                points: vec![v(0.0, 0.0), v(0.1, 0.0), v(0.0, 0.1)],
            },
            velocity: Vec2::zeros(),
            thinning: None,
        };
        let s = scene(l0, vec![triangle], vec![]);
        let fluid = fluid_points(&s).unwrap();
        assert_eq!(fluid.len(), (1..=9).sum::<usize>());
        assert!(fluid.iter().all(|f| f.0.x + f.0.y < 0.1));
    }

    #[test]
    fn empty_region_and_estimate() {
        let l0 = 0.1;
        let tiny = rect(v(0.01, 0.01), v(0.02, 0.02), Operation::Add);
        let s = scene(l0, vec![tiny], vec![]);
        assert_eq!(fluid_points(&s), Err(LayoutProblem::RegionEmpty(0)));
        let s = scene(
            1e-4,
            vec![rect(v(0.0, 0.0), v(1.0, 1.0), Operation::Add)],
            vec![],
        );
        assert!(matches!(check_estimate(&s), Err(LayoutProblem::TooMany(_))));
    }

    #[test]
    fn build_particles_orders_fluid_then_walls_with_ids_and_velocity() {
        let l0 = 0.01;
        let mut water = rect(v(0.0, 0.0), v(0.05, 0.05), Operation::Add);
        water.velocity = v(0.5, 0.0);
        let s = scene(l0, vec![water], vec![tank(v(0.0, 0.0), v(0.1, 0.1))]);
        let p = s.build_particles().unwrap();
        assert_eq!(p.count(Kind::Liquid), 25);
        assert!(p.kind[..25].iter().all(|&k| k == Kind::Liquid));
        assert!(p.velocity[..25].iter().all(|&u| u == v(0.5, 0.0)));
        assert!(p.velocity[25..].iter().all(|&u| u == Vec2::zeros()));
        assert!(p.id.iter().enumerate().all(|(i, &id)| id as usize == i));
        assert_eq!(p, s.build_particles().unwrap());
    }
}
