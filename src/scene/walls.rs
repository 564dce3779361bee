//! The wall and dummy layers of a scene's walls.
//!
//! Every wall is a polyline with the solid on its right (a tank is
//! the polyline `(min.x, max.y) → min → (max.x, min.y) → max`). Layer `m`
//! (1-based) follows the polyline offset by `(m − ½) l0` into the solid; the
//! first `layers` layers are wall particles, the next `dummy_layers` dummies.
//! The offset lines of two neighbouring segments are joined at their
//! intersection (a mitre), which gets a point of its own; between two such
//! corners the points are spread evenly at about `l0`, and an open end keeps
//! half a spacing of margin. A vertex where two segments shorter than `8 l0`
//! meet at a bend of at most 30° (a traced curve) is not a corner: the
//! points run on along the offset chords, so each chord does not round its
//! own count. Where the path turns towards the fluid (a tank's
//! bottom corners, a bed meeting an upward slope) the mitres lie beyond the
//! vertex and the layers fill the wedge behind it; a right-angled corner gets a
//! full square block whose point `(a, b)` layers from the two faces is in layer
//! `max(a, b)`. Where the path turns towards the solid the offset segments are
//! shortened to the mitre, so the layers do not overlap. On a tank whose sides
//! are whole multiples of `l0` every point is a lattice point. Points closer
//! than `½ l0` to an already accepted one (overlapping walls, very short
//! segments) are dropped, wall points taking precedence over dummies.

use super::geometry::TOLERANCE;
use super::outline::{self, closest_on_segment};
use super::{Scene, Wall, WallGeometry};
use crate::particles::{Kind, Vec2};
use std::collections::HashMap;
use std::ops::Range;

/// A boundary particle and the stretch of wall that placed it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BoundaryPoint {
    pub position: Vec2,
    pub kind: Kind,
    /// Index of the wall in the scene.
    pub wall: usize,
    /// The wall's given vertices at the two ends of the piece of path the
    /// point was laid along (for a tank: 0 to 1 left, 1 to 2 bottom, 2 to 3
    /// right); more than one apart where vertices in between were thinned or
    /// are the gentle bends of a curve.
    pub vertices: (usize, usize),
}

/// A bend of a wall's thinned path sharper than `max_degrees`.
pub(super) struct SharpBend {
    /// Index of its vertex among those given.
    pub vertex: usize,
    pub degrees: f64,
    /// Whether the bend is as given (its two neighbours kept), rather than
    /// made by the thinning out of gentler ones (a curve, or jitter, tighter
    /// than the thinning's tolerance).
    pub as_given: bool,
}

/// The first bend of a wall's thinned path sharper than `max_degrees`. The
/// layout follows the thinned path, so that is where a bend must leave room
/// for the layers; jitter on a traced outline, dropped by the thinning,
/// does not count.
pub(super) fn sharp_bend(wall: &Wall, l0: f64, max_degrees: f64) -> Option<SharpBend> {
    let path = Path::of_wall(wall, l0);
    (1..path.segments()).find_map(|v| {
        let degrees = path.bend_degrees(v).abs();
        let g = &path.given;
        (degrees > max_degrees).then(|| SharpBend {
            vertex: g[v],
            degrees,
            as_given: g[v - 1] + 1 == g[v] && g[v] + 1 == g[v + 1],
        })
    })
}

/// The polyline of a wall; the solid is on its right-hand side.
pub(super) fn wall_polyline(wall: &Wall) -> Vec<Vec2> {
    match &wall.geometry {
        WallGeometry::Tank { min, max } => {
            vec![Vec2::new(min.x, max.y), *min, Vec2::new(max.x, min.y), *max]
        }
        WallGeometry::Polyline { points } => points.clone(),
    }
}

/// A polyline with its segment directions and solid-side normals.
pub(super) struct Path {
    pub(super) points: Vec<Vec2>,
    /// Index of each point among the vertices given in the scene.
    given: Vec<usize>,
    /// Unit direction of segment `s`.
    dir: Vec<Vec2>,
    /// Unit normal of segment `s` pointing into the solid (right-hand side).
    normal: Vec<Vec2>,
}

/// Which way a polyline turns at an interior vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Turn {
    /// Towards the fluid: the layers fan apart, the wedge is filled.
    Left,
    /// Towards the solid: the layers overlap.
    Right,
    Straight,
}

impl Path {
    /// A wall's polyline, thinned as the layout uses it.
    pub(super) fn of_wall(wall: &Wall, l0: f64) -> Path {
        let all = wall_polyline(wall);
        let given = outline::kept_vertices(&all, outline::tolerance(wall.thinning, l0));
        Path::through(given.iter().map(|&k| all[k]).collect(), given)
    }

    #[cfg(test)]
    fn new(points: Vec<Vec2>) -> Path {
        let given = (0..points.len()).collect();
        Path::through(points, given)
    }

    fn through(points: Vec<Vec2>, given: Vec<usize>) -> Path {
        let dir: Vec<Vec2> = points
            .windows(2)
            .map(|s| (s[1] - s[0]).normalize())
            .collect();
        let normal = dir.iter().map(|d| Vec2::new(d.y, -d.x)).collect();
        Path {
            points,
            given,
            dir,
            normal,
        }
    }

    fn segments(&self) -> usize {
        self.dir.len()
    }

    /// Turn at vertex `v` (`1 ≤ v < points.len() − 1`); ends do not turn.
    fn turn(&self, v: usize) -> Turn {
        if v == 0 || v >= self.points.len() - 1 {
            return Turn::Straight;
        }
        let (a, b) = (self.dir[v - 1], self.dir[v]);
        let sin = a.x * b.y - a.y * b.x;
        if sin > 1e-9 {
            Turn::Left
        } else if sin < -1e-9 {
            Turn::Right
        } else {
            Turn::Straight
        }
    }

    /// How far the path turns at interior vertex `v`, in degrees (positive
    /// towards the fluid, on the left).
    fn bend_degrees(&self, v: usize) -> f64 {
        let (a, b) = (self.dir[v - 1], self.dir[v]);
        (a.x * b.y - a.y * b.x).atan2(a.dot(&b)).to_degrees()
    }

    /// The pieces a wall's layers are laid along, as segment ranges
    /// `(first, end)`: cut at every vertex but where two segments shorter
    /// than [`SMOOTH_SEGMENT`]` l0` meet at a bend of at most
    /// [`SMOOTH_TURN_DEGREES`].
    fn pieces(&self, l0: f64) -> Vec<(usize, usize)> {
        let short = |s: usize| (self.points[s + 1] - self.points[s]).norm() < SMOOTH_SEGMENT * l0;
        let smooth = |v: usize| {
            short(v - 1) && short(v) && self.bend_degrees(v).abs() <= SMOOTH_TURN_DEGREES
        };
        let mut pieces = Vec::new();
        let mut first = 0;
        for v in 1..self.segments() {
            if !smooth(v) {
                pieces.push((first, v));
                first = v;
            }
        }
        pieces.push((first, self.segments()));
        pieces
    }

    /// Signed distance of `p` from the line of segment `s`, positive in the solid.
    fn line_depth(&self, s: usize, p: Vec2) -> f64 {
        (p - self.points[s]).dot(&self.normal[s])
    }

    /// Whether `p` is on the solid side of the wall or closer than `near` to
    /// its surface line.
    pub(super) fn clips(&self, p: Vec2, near: f64) -> bool {
        let mut best = (f64::INFINITY, 0, 0.0);
        for s in 0..self.segments() {
            let (t, d) = closest_on_segment(self.points[s], self.points[s + 1], p);
            if d < best.0 {
                best = (d, s, t);
            }
        }
        let (d, s, t) = best;
        if d < near {
            return true;
        }
        // Nearest to an interior vertex: the solid there is the union (left
        // turn) or intersection (right turn) of the two half-planes.
        let vertex = if t <= 0.0 && s > 0 {
            Some(s)
        } else if t >= 1.0 && s + 1 < self.segments() {
            Some(s + 1)
        } else {
            None
        };
        match vertex {
            Some(v) => {
                let (a, b) = (self.line_depth(v - 1, p) > 0.0, self.line_depth(v, p) > 0.0);
                match self.turn(v) {
                    Turn::Left => a || b,
                    Turn::Right => a && b,
                    Turn::Straight => a,
                }
            }
            None => self.line_depth(s, p) > 0.0,
        }
    }
}

/// A boundary point before deduplication.
struct Candidate {
    position: Vec2,
    /// 1-based layer counted from the surface.
    layer: usize,
    wall: usize,
    vertices: (usize, usize),
}

/// Places the wall and dummy layers of every wall: walls first, then dummies.
pub(super) fn boundary_points(scene: &Scene) -> Vec<BoundaryPoint> {
    let l0 = scene.spacing;
    let mut candidates = Vec::new();
    for (w, wall) in scene.walls.iter().enumerate() {
        wall_candidates(&Path::of_wall(wall, l0), wall, w, l0, &mut candidates);
    }
    let kind = |c: &Candidate| {
        if c.layer <= scene.walls[c.wall].layers {
            Kind::Wall
        } else {
            Kind::Dummy
        }
    };
    // Where two points meet (overlapping walls, tight bends) the wall point wins.
    candidates.sort_by_key(|c| kind(c) == Kind::Dummy);
    let min_distance = 0.5 * l0 - TOLERANCE * l0;
    let cell = 0.5 * l0;
    let cell_of = |p: Vec2| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<Vec2>> = HashMap::new();
    let mut accepted = Vec::with_capacity(candidates.len());
    for c in &candidates {
        let (cx, cy) = cell_of(c.position);
        let crowded = (cx - 1..=cx + 1).any(|x| {
            (cy - 1..=cy + 1).any(|y| {
                grid.get(&(x, y))
                    .is_some_and(|ps| ps.iter().any(|q| (q - c.position).norm() < min_distance))
            })
        });
        if crowded {
            continue;
        }
        grid.entry((cx, cy)).or_default().push(c.position);
        accepted.push(BoundaryPoint {
            position: c.position,
            kind: kind(c),
            wall: c.wall,
            vertices: c.vertices,
        });
    }
    accepted
}

/// Segments shorter than this many `l0` ...
const SMOOTH_SEGMENT: f64 = 8.0;
/// ... meeting at a bend of at most this many degrees are laid out as one
/// piece (a traced curve): a chord of a few `l0` given a whole number of
/// spacings of its own would come out up to a fifth too dense.
const SMOOTH_TURN_DEGREES: f64 = 30.0;

/// The layers of one wall. Layer `m` follows the polyline offset by
/// `(m − ½) l0` into the solid, with mitred corners (the offset lines of two
/// neighbouring segments meet at one corner point). The path is cut into
/// pieces at its corners: every vertex but those where two segments shorter
/// than [`SMOOTH_SEGMENT`]` l0` meet at a bend of at most
/// [`SMOOTH_TURN_DEGREES`] (a curve). A point sits on every corner; along a
/// piece the points are spread evenly at about `l0`; an open end gets half a
/// spacing of margin. On a lattice-aligned tank this puts every point on a
/// lattice point and fills each corner with a square block.
fn wall_candidates(path: &Path, wall: &Wall, w: usize, l0: f64, out: &mut Vec<Candidate>) {
    let last = path.points.len() - 1;
    let pieces = path.pieces(l0);
    for layer in 1..=wall.layers + wall.dummy_layers {
        let h = (layer as f64 - 0.5) * l0;
        let corner = |v: usize| -> Vec2 {
            if v == 0 {
                path.points[0] + path.normal[0] * h
            } else if v == last {
                path.points[last] + path.normal[last - 1] * h
            } else {
                let (n1, n2) = (path.normal[v - 1], path.normal[v]);
                path.points[v] + (n1 + n2) * (h / (1.0 + n1.dot(&n2)))
            }
        };
        for &(first, end) in &pieces {
            let vertices = (path.given[first], path.given[end]);
            let mut push = |position: Vec2| {
                // Guards odd geometry (very short segments between sharp bends).
                if path.clips(position, 0.0) {
                    out.push(Candidate {
                        position,
                        layer,
                        wall: w,
                        vertices,
                    });
                }
            };
            let offset = OffsetPiece::new(path, first..end, &corner);
            let len = offset.length();
            let count = |x: f64| (x.round() as usize).max(1);
            match (first == 0, end == last) {
                (true, true) => {
                    let n = count(len / l0);
                    let step = len / n as f64;
                    for k in 0..n {
                        push(offset.at_from_start((k as f64 + 0.5) * step));
                    }
                }
                (true, false) => {
                    let n = count(len / l0 + 0.5);
                    let step = len / (n as f64 - 0.5);
                    for k in 0..n - 1 {
                        push(offset.at_from_start((k as f64 + 0.5) * step));
                    }
                }
                (false, true) => {
                    let n = count(len / l0 + 0.5);
                    let step = len / (n as f64 - 0.5);
                    for k in (0..n - 1).rev() {
                        push(offset.at_from_end((k as f64 + 0.5) * step));
                    }
                }
                (false, false) => {
                    let n = count(len / l0);
                    let step = len / n as f64;
                    for k in 1..n {
                        push(offset.at_from_start(k as f64 * step));
                    }
                }
            }
            if end != last {
                push(corner(end));
            }
        }
    }
}

/// One piece of a wall layer: the offset segments between two corners.
struct OffsetPiece<'a> {
    /// The corner points, one more than the segments.
    corners: Vec<Vec2>,
    dir: &'a [Vec2],
    /// Length of each offset segment along its direction (the mitres put
    /// both its corners on the segment's offset line).
    lengths: Vec<f64>,
}

impl<'a> OffsetPiece<'a> {
    fn new(path: &'a Path, segments: Range<usize>, corner: &impl Fn(usize) -> Vec2) -> Self {
        let corners: Vec<Vec2> = (segments.start..=segments.end).map(corner).collect();
        let dir = &path.dir[segments];
        let lengths = corners
            .windows(2)
            .zip(dir)
            .map(|(c, d)| (c[1] - c[0]).dot(d))
            .collect();
        OffsetPiece {
            corners,
            dir,
            lengths,
        }
    }

    fn length(&self) -> f64 {
        self.lengths.iter().sum()
    }

    /// The point `t` along the piece from its first corner.
    fn at_from_start(&self, t: f64) -> Vec2 {
        let mut t = t;
        let last = self.lengths.len() - 1;
        for k in 0..last {
            if t <= self.lengths[k] {
                return self.corners[k] + self.dir[k] * t;
            }
            t -= self.lengths[k];
        }
        self.corners[last] + self.dir[last] * t
    }

    /// The point `t` along the piece back from its last corner.
    fn at_from_end(&self, t: f64) -> Vec2 {
        let mut t = t;
        for k in (1..self.lengths.len()).rev() {
            if t <= self.lengths[k] {
                return self.corners[k + 1] - self.dir[k] * t;
            }
            t -= self.lengths[k];
        }
        self.corners[1] - self.dir[0] * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Operation;
    use crate::scene::geometry::tests::{nearest, on_lattice, rect, scene, tank, v};
    use crate::scene::geometry::{fluid_points, points_bounds};

    #[test]
    fn tank_walls_sit_on_the_lattice_with_complete_corner_blocks() {
        let l0 = 0.01;
        let (nx, ny) = (12usize, 7usize);
        let max = v(nx as f64 * l0, ny as f64 * l0);
        let s = scene(
            l0,
            vec![rect(v(0.0, 0.0), max, Operation::Add)],
            vec![tank(v(0.0, 0.0), max)],
        );
        let b = boundary_points(&s);
        let t = 4;
        assert_eq!(b.len(), t * (nx + 2 * ny + 2 * t));
        let walls = b.iter().filter(|p| p.kind == Kind::Wall).count();
        assert_eq!(walls, 2 * nx + 4 * ny + 2 * 4);
        assert!(b.iter().all(|p| on_lattice(p.position, l0)));
        // Each corner block is a full 4 x 4 square; its inner 2 x 2 is wall.
        for left in [true, false] {
            let block: Vec<_> = b
                .iter()
                .filter(|p| p.position.y < 0.0)
                .filter(|p| {
                    if left {
                        p.position.x < 0.0
                    } else {
                        p.position.x > max.x
                    }
                })
                .collect();
            assert_eq!(block.len(), t * t);
            assert_eq!(block.iter().filter(|p| p.kind == Kind::Wall).count(), 4);
        }
        // Walls come before dummies.
        let first_dummy = b.iter().position(|p| p.kind == Kind::Dummy).unwrap();
        assert!(b[first_dummy..].iter().all(|p| p.kind == Kind::Dummy));
        // Fluid fills the tank exactly, one spacing from the first wall layer.
        let fluid = fluid_points(&s).unwrap();
        assert_eq!(fluid.len(), nx * ny);
        let closest = fluid
            .iter()
            .flat_map(|f| b.iter().map(move |w| (w.position - f.0).norm()))
            .fold(f64::INFINITY, f64::min);
        assert!((closest - l0).abs() < 1e-9, "{closest}");
    }

    fn polyline_wall(points: &[Vec2]) -> Wall {
        Wall {
            geometry: WallGeometry::Polyline {
                points: points.to_vec(),
            },
            layers: 2,
            dummy_layers: 2,
            motion: None,
            thinning: None,
        }
    }

    fn distance_to_path(path: &Path, p: Vec2) -> f64 {
        (0..path.segments())
            .map(|k| closest_on_segment(path.points[k], path.points[k + 1], p).1)
            .fold(f64::INFINITY, f64::min)
    }

    /// Checks the boundary particles of a polyline wall: spacing between 0.5
    /// and 1.05 l0, every point of the solid band (away from the open ends)
    /// within `hole` of a particle, wall particles next to the surface and
    /// dummies only deeper than two layers.
    fn assert_complete_band(points: &[Vec2], l0: f64, hole: f64) {
        let s = scene(
            l0,
            vec![rect(v(-1.0, 0.5), v(-0.9, 0.6), Operation::Add)],
            vec![polyline_wall(points)],
        );
        let b = boundary_points(&s);
        let ps: Vec<Vec2> = b.iter().map(|p| p.position).collect();
        for i in 0..ps.len() {
            let d = nearest(&ps, i);
            assert!(d <= 1.05 * l0, "particle at {:?} isolated: {d}", ps[i]);
            assert!(d >= 0.5 * l0 - 1e-9, "particle at {:?} crowded: {d}", ps[i]);
        }
        let path = Path::new(points.to_vec());
        let thickness = 4.0 * l0;
        let ends = [points[0], points[points.len() - 1]];
        let bounds = points_bounds(points);
        let step = 0.1 * l0;
        let (nx, ny) = (
            ((bounds.max.x - bounds.min.x + 2.0 * thickness) / step) as usize,
            ((bounds.max.y - bounds.min.y + 2.0 * thickness) / step) as usize,
        );
        let mut sampled = 0;
        for ix in 0..=nx {
            for iy in 0..=ny {
                let p = bounds.min - Vec2::repeat(thickness) + v(ix as f64, iy as f64) * step;
                let far_from_ends = ends.iter().all(|e| (e - p).norm() > thickness + 2.0 * l0);
                let depth = distance_to_path(&path, p);
                if far_from_ends && path.clips(p, 0.0) && depth < thickness - 0.05 * l0 {
                    sampled += 1;
                    let d = ps
                        .iter()
                        .map(|q| (q - p).norm())
                        .fold(f64::INFINITY, f64::min);
                    assert!(d < hole, "hole at {p:?}: nearest particle {d}");
                }
            }
        }
        assert!(sampled > 100);
        for p in &b {
            let depth = distance_to_path(&path, p.position);
            if depth < l0 {
                assert_eq!(p.kind, Kind::Wall, "{:?}", p.position);
            }
            if depth > 2.5 * l0 {
                assert_eq!(p.kind, Kind::Dummy, "{:?}", p.position);
            }
        }
    }

    #[test]
    fn sloped_bed_has_no_holes() {
        // A flat bed joined to a 1/10 slope, then a flat top: a left and a
        // right turn.
        let points = [v(0.0, 0.0), v(0.3, 0.0), v(1.3, 0.1), v(1.6, 0.1)];
        assert_complete_band(&points, 0.01, 0.75 * 0.01);
    }

    #[test]
    fn steep_bends_have_no_holes() {
        let l0 = 0.01;
        // 1/1 slope between flats.
        assert_complete_band(
            &[v(0.0, 0.0), v(0.2, 0.0), v(0.4, 0.2), v(0.6, 0.2)],
            l0,
            0.75 * l0,
        );
        // A vertical step up (left turn) and down (right turn).
        assert_complete_band(
            &[v(0.0, 0.0), v(0.2, 0.0), v(0.2, 0.2), v(0.4, 0.2)],
            l0,
            0.75 * l0,
        );
        assert_complete_band(
            &[v(0.0, 0.2), v(0.2, 0.2), v(0.2, 0.0), v(0.4, 0.0)],
            l0,
            0.75 * l0,
        );
    }

    #[test]
    fn traced_curves_have_no_holes() {
        let l0 = 0.01;
        // A wavy bed (crests and troughs of radius 13.5 l0) and a bowl of
        // radius 20 l0, each traced at 501 points: laid along the thinned
        // chords as pieces, not chord by chord.
        let wavy: Vec<Vec2> = (0..=500)
            .map(|k| {
                let x = 0.8 * k as f64 / 500.0;
                v(x, 0.03 * (std::f64::consts::TAU * x / 0.4).sin())
            })
            .collect();
        assert_complete_band(&wavy, l0, 0.75 * l0);
        let bowl: Vec<Vec2> = (0..=500)
            .map(|k| {
                let a = std::f64::consts::PI * (1.0 + k as f64 / 500.0);
                v(0.2 * a.cos(), 0.2 * a.sin())
            })
            .collect();
        assert_complete_band(&bowl, l0, 0.75 * l0);
    }
}
