//! Outlines of walls and fluid regions: whether a polygon crosses itself, and
//! polylines and polygons thinned to what the particle lattice can show.
//!
//! **Crossing edges.** A scene's polygon may be a traced outline of
//! thousands of points, so its edges are tested only against those sharing
//! a cell of a grid about as fine as the edges are long: near `O(n)` for
//! the usual outline, where trying every pair took 16 s at 10^5 points.
//!
//! **Thinning.**
//! A wall's layers are laid segment by segment with a point on every corner,
//! so a bed given as thousands of points a fraction of `l0` apart (a measured
//! bathymetry, a finely sampled curve) would get wall layers far denser than
//! `l0`, and every lattice point would be tested against every segment. The
//! layout therefore drops the vertices that lie within [`TOLERANCE`]` · l0`
//! of the line through the vertices kept around them (Douglas & Peucker,
//! 1973): the kept path is nowhere farther than that from the given one, and
//! a scene whose vertices are all real corners is laid out exactly as given.
//! An outline's `thinning` key sets that distance in metres instead: larger
//! for a measured outline whose noise exceeds a tenth of `l0`, 0 to lay it
//! along every point.

use crate::particles::Vec2;
use std::collections::HashMap;

/// Largest distance of a dropped vertex from the kept path, as a fraction of
/// `l0`: a tenth of a spacing, well below what the lattice resolves.
pub const TOLERANCE: f64 = 0.1;

/// The largest distance \[m\] of a dropped vertex from the outline laid
/// out, for an outline whose `thinning` key is `given` \[m\]: the key, or
/// [`TOLERANCE`]` · l0` without it.
pub(super) fn tolerance(given: Option<f64>, l0: f64) -> f64 {
    given.unwrap_or(TOLERANCE * l0)
}

/// Indices of the vertices of the open polyline `points` to keep, in order:
/// both ends, and every vertex farther than `tolerance` \[m\] from the
/// segment joining the nearest kept vertices on either side of it.
pub(super) fn kept_vertices(points: &[Vec2], tolerance: f64) -> Vec<usize> {
    let n = points.len();
    if n <= 2 {
        return (0..n).collect();
    }
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    // Spans still to split; a stack, since a deep recursion could overflow
    // on a long curve split one vertex at a time.
    let mut spans = vec![(0, n - 1)];
    while let Some((first, last)) = spans.pop() {
        let (a, b) = (points[first], points[last]);
        let mut farthest = (tolerance, None);
        for (k, &p) in points.iter().enumerate().take(last).skip(first + 1) {
            let d = distance_to_segment(a, b, p);
            if d > farthest.0 {
                farthest = (d, Some(k));
            }
        }
        if let (_, Some(k)) = farthest {
            keep[k] = true;
            spans.push((first, k));
            spans.push((k, last));
        }
    }
    (0..n).filter(|&k| keep[k]).collect()
}

/// Indices of the vertices of the closed polygon `points` to keep: vertex 0
/// and those [`kept_vertices`] keeps of the ring closed through it.
pub(super) fn kept_polygon_vertices(points: &[Vec2], tolerance: f64) -> Vec<usize> {
    let n = points.len();
    let mut ring = points.to_vec();
    ring.push(points[0]);
    let mut kept = kept_vertices(&ring, tolerance);
    kept.retain(|&k| k < n);
    kept
}

/// What keeps a polygon from being laid out as a region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum PolygonFault {
    /// Fewer than three points (how many).
    TooFewPoints(usize),
    /// Collinear points, or edges crossing so that the parts cancel.
    ZeroArea,
    /// Edges `i` and `j` cross ([`crossing_edges`]).
    Crossing(usize, usize),
}

impl PolygonFault {
    /// The fault in a sentence, for a scene message.
    pub(super) fn describe(self) -> String {
        match self {
            PolygonFault::TooFewPoints(n) => format!("a polygon needs at least 3 points, got {n}"),
            PolygonFault::ZeroArea => "the polygon has zero area (its points are collinear, or \
                                      its edges cross so that its parts cancel)"
                .to_string(),
            PolygonFault::Crossing(a, b) => format!(
                "the polygon's edges {a} and {b} cross (edge k runs from point k to the next): \
                 a region's outline must not cross itself"
            ),
        }
    }
}

/// The first fault of the polygon `vertices`, if any, in the order of
/// [`PolygonFault`]'s variants.
pub(super) fn polygon_fault(vertices: &[Vec2]) -> Option<PolygonFault> {
    let n = vertices.len();
    if n < 3 {
        return Some(PolygonFault::TooFewPoints(n));
    }
    let twice_area: f64 = (0..n)
        .map(|k| {
            let (a, b) = (vertices[k], vertices[(k + 1) % n]);
            a.x * b.y - a.y * b.x
        })
        .sum();
    if twice_area.abs() <= f64::EPSILON * vertices.iter().map(|p| p.norm_squared()).sum::<f64>() {
        return Some(PolygonFault::ZeroArea);
    }
    crossing_edges(vertices).map(|(a, b)| PolygonFault::Crossing(a, b))
}

/// The first pair `(i, j)`, `i < j`, of a polygon's edges that cross each
/// other (edge `k` runs from point `k` to the next), if any: first by `i`,
/// then by `j`. Edges that only touch, or share a vertex, do not count.
pub(super) fn crossing_edges(vertices: &[Vec2]) -> Option<(usize, usize)> {
    let n = vertices.len();
    if n < 4 {
        return None;
    }
    let edge = |k: usize| (vertices[k], vertices[(k + 1) % n]);
    let (mut lo, mut hi) = (vertices[0], vertices[0]);
    let mut length = 0.0;
    for k in 0..n {
        let (a, b) = edge(k);
        lo = lo.inf(&a);
        hi = hi.sup(&a);
        length += (b - a).norm();
    }
    // Cells no smaller than the mean edge, and about n of them over the
    // outline's box, so an edge covers a few cells and a cell a few edges.
    let extent = (hi - lo).max();
    let cell = (length / n as f64).max(extent / (n as f64).sqrt());
    if !(cell > 0.0 && cell.is_finite()) {
        return crossing_edges_among(vertices, &mut (0..n).collect::<Vec<_>>());
    }
    let index = |x: f64, origin: f64| ((x - origin) / cell).floor() as i64;
    let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for k in 0..n {
        let (a, b) = edge(k);
        let (min, max) = (a.inf(&b), a.sup(&b));
        for i in index(min.x, lo.x)..=index(max.x, lo.x) {
            for j in index(min.y, lo.y)..=index(max.y, lo.y) {
                cells.entry((i, j)).or_default().push(k);
            }
        }
    }
    cells
        .values_mut()
        .filter_map(|edges| crossing_edges_among(vertices, edges))
        .min()
}

/// The first crossing pair of a polygon's edges among `edges` (in order).
fn crossing_edges_among(vertices: &[Vec2], edges: &mut [usize]) -> Option<(usize, usize)> {
    let n = vertices.len();
    let turn = |a: Vec2, b: Vec2, c: Vec2| (b - a).perp(&(c - a));
    edges.sort_unstable();
    for (e, &i) in edges.iter().enumerate() {
        let (p, q) = (vertices[i], vertices[(i + 1) % n]);
        for &j in &edges[e + 1..] {
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let (r, s) = (vertices[j], vertices[(j + 1) % n]);
            let crosses =
                turn(p, q, r) * turn(p, q, s) < 0.0 && turn(r, s, p) * turn(r, s, q) < 0.0;
            if crosses {
                return Some((i, j));
            }
        }
    }
    None
}

/// Closest point of segment `a b` to `p`: its parameter in `[0, 1]` and
/// distance (`a` itself if the segment has no length).
pub(super) fn closest_on_segment(a: Vec2, b: Vec2, p: Vec2) -> (f64, f64) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (t, (a + ab * t - p).norm())
}

fn distance_to_segment(a: Vec2, b: Vec2, p: Vec2) -> f64 {
    closest_on_segment(a, b, p).1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    /// Every pair tried, as the scene loader did before the grid.
    fn crossing_edges_by_every_pair(vertices: &[Vec2]) -> Option<(usize, usize)> {
        crossing_edges_among(vertices, &mut (0..vertices.len()).collect::<Vec<_>>())
    }

    #[test]
    fn the_grid_finds_the_same_first_crossing_as_every_pair() {
        // Star-like outlines with random radii: some cross, some do not.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut random = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut crossing, mut simple) = (0, 0);
        for trial in 0..400 {
            let n = 4 + trial % 60;
            let wobble = [0.05, 0.5, 2.0][trial % 3];
            let points: Vec<Vec2> = (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * (k as f64 + wobble * random()) / n as f64;
                    let r = 1.0 + wobble * random();
                    v(r * a.cos(), r * a.sin())
                })
                .collect();
            let expected = crossing_edges_by_every_pair(&points);
            assert_eq!(crossing_edges(&points), expected, "trial {trial}");
            match expected {
                Some(_) => crossing += 1,
                None => simple += 1,
            }
        }
        assert!(
            crossing > 50 && simple > 50,
            "{crossing} crossing, {simple} simple"
        );
    }

    #[test]
    fn a_long_outline_is_checked_quickly_and_a_crossing_found() {
        // A circle of 10^5 points, then with two neighbouring points swapped.
        let n = 100_000;
        let mut points: Vec<Vec2> = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                v(a.cos(), a.sin())
            })
            .collect();
        assert_eq!(crossing_edges(&points), None);
        points.swap(500, 501);
        assert_eq!(crossing_edges(&points), Some((499, 501)));
    }

    #[test]
    fn points_along_straight_pieces_are_dropped_and_corners_kept() {
        // A bed and a slope sampled every millimetre, plus the two corners.
        let mut points: Vec<Vec2> = (0..=200).map(|i| v(i as f64 * 1e-3, 0.0)).collect();
        points.extend((1..=100).map(|i| v(0.2 + i as f64 * 1e-3, i as f64 * 1e-4)));
        let kept = kept_vertices(&points, 1e-4);
        assert_eq!(kept, vec![0, 200, 300]);
    }

    #[test]
    fn a_curve_keeps_enough_vertices_to_stay_within_the_tolerance() {
        let points: Vec<Vec2> = (0..=1000)
            .map(|i| {
                let a = std::f64::consts::PI * i as f64 / 1000.0;
                v(a.cos(), a.sin())
            })
            .collect();
        let tolerance = 1e-3;
        let kept = kept_vertices(&points, tolerance);
        assert!(kept.len() > 10 && kept.len() < 200, "{} kept", kept.len());
        // Every given vertex lies within the tolerance of the kept path.
        for p in &points {
            let d = kept
                .windows(2)
                .map(|s| distance_to_segment(points[s[0]], points[s[1]], *p))
                .fold(f64::INFINITY, f64::min);
            assert!(d <= tolerance, "a vertex {d} m from the kept path");
        }
    }

    #[test]
    fn a_polyline_with_only_corners_is_kept_whole() {
        let points = [
            v(0.1, 0.45),
            v(0.1, 0.05),
            v(0.05, 0.05),
            v(0.05, 0.3),
            v(0.0, 0.3),
        ];
        assert_eq!(kept_vertices(&points, 2e-4), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn a_polygon_keeps_its_corners_only() {
        // A rectangle with points along its edges, starting mid-edge.
        let mut points = vec![v(0.5, 0.0), v(1.0, 0.0), v(1.0, 0.5), v(1.0, 1.0)];
        points.extend([v(0.0, 1.0), v(0.0, 0.0), v(0.25, 0.0)]);
        let kept = kept_polygon_vertices(&points, 1e-6);
        assert_eq!(kept, vec![0, 1, 3, 4, 5]);
    }
}
