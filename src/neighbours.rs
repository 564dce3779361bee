//! Cell-list neighbour search.
//!
//! [`NeighbourList::build`] finds, for every particle, all other particles
//! closer than a radius `r`:
//!
//! 1. the bounding box of the positions is reduced in parallel;
//! 2. the box is covered by square cells of side `h ≥ r` (see [`NeighbourList::build`]
//!    for when `h` is larger than `r`), and every particle gets its cell id
//!    (row-major, `y` outer) in parallel;
//! 3. a stable counting sort (cell counts, prefix sum, placement) yields
//!    [`NeighbourList::cell_order`], the particles grouped by cell;
//! 4. each particle scans the 3×3 block of cells around its own; the three
//!    cells of one block row are contiguous in the cell order, so a scan is
//!    three contiguous runs over positions stored in cell order;
//! 5. the scan runs twice in parallel over the particles: once to count the
//!    neighbours (prefix sum → `offsets`), once to write them, each particle into
//!    its own disjoint slice of `indices`.
//!
//! [`NeighbourList::build_with_near`] also keeps, in the fill scan, a
//! sub-list of the neighbours closer than a second, shorter radius
//! ([`NeighbourList::near`]), in the same relative order. It is stored in
//! the full list's layout (particle `i`'s near neighbours at the start of
//! its full slot), so it needs no count pass and no offsets of its own.
//! Why: the solver searches once per step out to its Laplacian radius
//! (4 l0 and a skin), but most of its passes only look as far as the
//! number-density radius (2.1 l0), and walking the whole list made them
//! visit three times the neighbours they use. A pass that ignores every
//! neighbour beyond the short radius gives the same sums over either list,
//! bit for bit, because the order of the terms it adds is the same.
//!
//! Cost: O(N + C) for the grid (C cells, bounded by `4N + 1024`) plus
//! O(N · k) for the scans, with k the mean number of particles in a 3×3
//! block (≈ 9/π times the neighbour count for a uniform layout). Memory is
//! O(N + C + total neighbours), the near list doubling the last term; all
//! buffers are kept and reused, so a rebuild of a list of the same size does
//! not allocate.

use rayon::prelude::*;

use crate::particles::Vec2;

/// Particles handled by one sequential leaf of the parallel passes.
const GRAIN: usize = 512;

/// Flat neighbour list: for each particle, the indices of all others closer
/// than the radius it was built with.
///
/// # Order
/// The neighbours of particle `i` are ordered by cell id (cells are numbered
/// row-major, `y` outer), and by ascending particle index within a cell; that
/// is, they appear in the same relative order as in
/// [`NeighbourList::cell_order`]. The result depends only on the positions and
/// the radius, never on the number of threads.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    offsets: Vec<u32>,
    indices: Vec<u32>,
    /// The neighbours closer than `near_radius`: particle `i`'s are the
    /// first `near_len[i]` entries of its slot `offsets[i]..offsets[i + 1]`
    /// (both empty when the list was built without a near radius).
    near_indices: Vec<u32>,
    near_len: Vec<u32>,
    near_radius: Option<f64>,
    /// Cell id of each particle.
    cell_of: Vec<u32>,
    /// `cell_start[c]..cell_start[c + 1]` is the range of cell `c` in `order`.
    cell_start: Vec<u32>,
    /// Particle indices sorted by cell (stable).
    order: Vec<u32>,
    /// `sorted[k] = positions[order[k]]`.
    sorted: Vec<Vec2>,
    grid: Grid,
}

/// The cell grid of the last build.
#[derive(Clone, Copy, Debug, Default)]
struct Grid {
    x0: f64,
    y0: f64,
    /// Cell side; infinite in single-cell mode.
    h: f64,
    nx: usize,
    ny: usize,
}

impl Grid {
    /// Chooses the grid for `n` positions with bounding box
    /// `[x0, x1] × [y0, y1]` and search radius `radius`.
    fn new(n: usize, (x0, y0): (f64, f64), (x1, y1): (f64, f64), radius: f64) -> Grid {
        let single = Grid {
            x0,
            y0,
            h: f64::INFINITY,
            nx: 1,
            ny: 1,
        };
        // Cell ids are u32.
        let max_cells = (4 * n + 1024).min(u32::MAX as usize) as f64;
        let ex = x1 - x0;
        let ey = y1 - y0;
        // Rounding in the cell coordinates `(x - x0) / h` is at most a few ulps
        // of the coordinate, which is below `max_cells`; inflating the side by
        // this relative margin guarantees that two particles whose computed
        // distance is below the radius never land two cells apart.
        let margin = 16.0 * (max_cells + 2.0) * f64::EPSILON;
        let mut h = radius * (1.0 + margin);
        if !(ex.is_finite() && ey.is_finite() && h.is_finite()) {
            return single;
        }
        let cells = |h: f64| ((ex / h).floor() + 1.0) * ((ey / h).floor() + 1.0);
        if cells(h) > max_cells {
            // Too many cells (huge spread or tiny radius): grow the cells.
            // Start from the side that would roughly fit, then double.
            let guess = (ex / max_cells)
                .max(ey / max_cells)
                .max(ex.sqrt() * ey.sqrt() / max_cells.sqrt());
            h = h.max(guess);
            while cells(h) > max_cells {
                h *= 2.0;
            }
            if !h.is_finite() {
                return single;
            }
        }
        Grid {
            x0,
            y0,
            h,
            nx: (ex / h).floor() as usize + 1,
            ny: (ey / h).floor() as usize + 1,
        }
    }

    fn cells(&self) -> usize {
        self.nx * self.ny
    }

    /// Cell coordinates of a point inside the bounding box.
    #[inline]
    fn coords(&self, p: &Vec2) -> (usize, usize) {
        if self.nx * self.ny == 1 {
            return (0, 0);
        }
        // `as` saturates: negative or NaN → 0, too large → usize::MAX.
        let cx = ((p.x - self.x0) / self.h).floor() as usize;
        let cy = ((p.y - self.y0) / self.h).floor() as usize;
        (cx.min(self.nx - 1), cy.min(self.ny - 1))
    }
}

/// The neighbour test: squared distance below squared radius, computed in
/// exactly this way by both the cell list and [`brute_force`].
#[inline(always)]
fn within(p: &Vec2, q: &Vec2, r2: f64) -> bool {
    let dx = q.x - p.x;
    let dy = q.y - p.y;
    dx * dx + dy * dy < r2
}

/// Read-only view of the sorted cells used by the scans.
struct Cells<'a> {
    grid: Grid,
    cell_start: &'a [u32],
    order: &'a [u32],
    sorted: &'a [Vec2],
    r2: f64,
    /// Squared radius of the near sub-list (at most `r2`).
    near_r2: f64,
}

impl Cells<'_> {
    /// Calls `f(j, is_neighbour, is_near)` for every candidate `j` in the
    /// 3×3 cell block of particle `i` (at `p`, in cell `cell`), in the
    /// documented order; `is_near` is false unless `NEAR`. The tests are
    /// computed without branching, so the callers can count and store
    /// without mispredicted branches.
    #[inline(always)]
    fn for_each_candidate<const NEAR: bool>(
        &self,
        i: usize,
        p: &Vec2,
        cell: u32,
        mut f: impl FnMut(u32, bool, bool),
    ) {
        let nx = self.grid.nx;
        let cell = cell as usize;
        let (cx, cy) = (cell % nx, cell / nx);
        let x_lo = cx.saturating_sub(1);
        let x_hi = (cx + 1).min(nx - 1);
        let y_lo = cy.saturating_sub(1);
        let y_hi = (cy + 1).min(self.grid.ny - 1);
        let i = i as u32;
        for y in y_lo..=y_hi {
            let row = y * nx;
            let lo = self.cell_start[row + x_lo] as usize;
            let hi = self.cell_start[row + x_hi + 1] as usize;
            for (q, &j) in self.sorted[lo..hi].iter().zip(&self.order[lo..hi]) {
                let other = j != i;
                let close = NEAR && within(p, q, self.near_r2) & other;
                f(j, within(p, q, self.r2) & other, close);
            }
        }
    }

    /// Number of neighbours of particle `i`.
    #[inline]
    fn count(&self, i: usize, p: &Vec2, cell: u32) -> u32 {
        let mut k = 0u32;
        self.for_each_candidate::<false>(i, p, cell, |_, hit, _| k += u32::from(hit));
        k
    }

    /// Writes the neighbours of particle `i` into `out`, which has exactly
    /// [`Cells::count`] entries, and, if `NEAR`, its near neighbours into the
    /// start of `near_out` (as long as `out`); returns how many are near.
    #[inline]
    fn write<const NEAR: bool>(
        &self,
        i: usize,
        p: &Vec2,
        cell: u32,
        out: &mut [u32],
        near_out: &mut [u32],
    ) -> u32 {
        let len = out.len();
        let (mut k, mut m) = (0, 0);
        self.for_each_candidate::<NEAR>(i, p, cell, |j, hit, close| {
            // Store every candidate at the cursor and advance only on a hit:
            // a miss is overwritten by the next hit, and after the last hit
            // the cursor is at `len` and stores stop. A near neighbour is a
            // neighbour, so the near cursor never passes the other.
            if k < len {
                out[k] = j;
                if NEAR {
                    near_out[m] = j;
                }
            }
            k += usize::from(hit);
            m += usize::from(close);
        });
        debug_assert_eq!(k, len);
        m as u32
    }
}

impl NeighbourList {
    /// An empty list (no particles).
    pub fn new() -> Self {
        Self::default()
    }

    /// Rebuilds the list for `positions`: `j` is listed under `i` (and `i`
    /// under `j`) iff `i != j` and `|r_i - r_j| < radius`, the distance being
    /// compared in squared form, `dx² + dy² < radius²`.
    ///
    /// The cells have side `radius` (times `1 + O(N·ε)` to absorb rounding).
    /// If the bounding box would need more than `4 N + 1024` cells (a huge
    /// spread of particles or a tiny radius), the side is grown until it does
    /// not: the result stays exact, only the scans get slower. If the extent
    /// of the box overflows `f64` or the radius is infinite, all particles go
    /// into one cell (O(N²), still exact).
    ///
    /// Buffers are reused: rebuilding for the same number of particles with a
    /// similar layout does not allocate.
    ///
    /// # Panics
    /// Checking positions is the caller's job: a non-finite position panics
    /// with a message naming the particle. Also panics if `radius` is not
    /// positive (or NaN), if there are `u32::MAX` particles or more, or if the
    /// total number of neighbour entries exceeds `u32::MAX`.
    pub fn build(&mut self, positions: &[Vec2], radius: f64) {
        self.build_lists(positions, radius, None);
    }

    /// [`NeighbourList::build`], and also the sub-list [`NeighbourList::near`]
    /// of the neighbours closer than `near_radius` (same squared test).
    ///
    /// # Panics
    /// As [`NeighbourList::build`], and if `near_radius` is not in
    /// `(0, radius]`.
    pub fn build_with_near(&mut self, positions: &[Vec2], radius: f64, near_radius: f64) {
        assert!(
            near_radius > 0.0 && near_radius <= radius,
            "near radius must lie in (0, {radius}], got {near_radius}"
        );
        self.build_lists(positions, radius, Some(near_radius));
    }

    fn build_lists(&mut self, positions: &[Vec2], radius: f64, near_radius: Option<f64>) {
        assert!(
            radius > 0.0,
            "neighbour search radius must be positive, got {radius}"
        );
        let n = positions.len();
        assert!(
            n < u32::MAX as usize,
            "neighbour search supports fewer than 2^32 - 1 particles, got {n}"
        );

        self.offsets.clear();
        self.offsets.resize(n + 1, 0);
        // `indices` and `near_indices` keep their old contents: the fill
        // pass writes every entry that is read, and zeroing 16 MB at 3·10^4
        // particles was a serial 1.7 ms of each build.
        self.near_radius = near_radius;
        self.near_len.clear();
        match near_radius {
            Some(_) => self.near_len.resize(n, 0),
            None => self.near_indices.clear(),
        }
        self.cell_of.clear();
        self.order.clear();
        self.sorted.clear();
        self.cell_start.clear();
        if n == 0 {
            self.indices.clear();
            self.near_indices.clear();
            self.grid = Grid::default();
            return;
        }

        // 1. Bounding box (min/max are exact, so the reduction order is moot).
        let (lo, hi, finite) = positions
            .par_iter()
            .with_min_len(GRAIN)
            .fold(
                || {
                    (
                        (f64::INFINITY, f64::INFINITY),
                        (f64::NEG_INFINITY, f64::NEG_INFINITY),
                        true,
                    )
                },
                |(lo, hi, ok), p| {
                    (
                        (lo.0.min(p.x), lo.1.min(p.y)),
                        (hi.0.max(p.x), hi.1.max(p.y)),
                        ok && p.x.is_finite() && p.y.is_finite(),
                    )
                },
            )
            .reduce(
                || {
                    (
                        (f64::INFINITY, f64::INFINITY),
                        (f64::NEG_INFINITY, f64::NEG_INFINITY),
                        true,
                    )
                },
                |a, b| {
                    (
                        (a.0.0.min(b.0.0), a.0.1.min(b.0.1)),
                        (a.1.0.max(b.1.0), a.1.1.max(b.1.1)),
                        a.2 && b.2,
                    )
                },
            );
        if !finite {
            let i = positions
                .iter()
                .position(|p| !(p.x.is_finite() && p.y.is_finite()))
                .unwrap_or(0);
            panic!(
                "neighbour search: particle {i} has a non-finite position ({}, {})",
                positions[i].x, positions[i].y
            );
        }

        // 2. Grid and cell ids.
        let grid = Grid::new(n, lo, hi, radius);
        self.grid = grid;
        let ncells = grid.cells();
        self.cell_of.resize(n, 0);
        self.cell_of
            .par_iter_mut()
            .zip(positions.par_iter())
            .with_min_len(GRAIN)
            .for_each(|(c, p)| {
                let (cx, cy) = grid.coords(p);
                *c = (cy * grid.nx + cx) as u32;
            });

        // 3. Stable counting sort into cells.
        self.cell_start.resize(ncells + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.order.resize(n, 0);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.cell_start[c as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
        // Each start now holds the end of its cell, i.e. the next start.
        for c in (1..=ncells).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
        self.sorted.resize(n, Vec2::zeros());
        self.sorted
            .par_iter_mut()
            .zip(self.order.par_iter())
            .with_min_len(GRAIN)
            .for_each(|(s, &i)| *s = positions[i as usize]);

        let cells = Cells {
            grid,
            cell_start: &self.cell_start,
            order: &self.order,
            sorted: &self.sorted,
            r2: radius * radius,
            // Unused without a near list.
            near_r2: near_radius.map_or(0.0, |r| r * r),
        };
        let cell_of = &self.cell_of;

        // 4. Count pass.
        self.offsets[1..]
            .par_iter_mut()
            .enumerate()
            .with_min_len(GRAIN)
            .for_each(|(i, count)| *count = cells.count(i, &positions[i], cell_of[i]));
        let mut total = 0u64;
        for o in self.offsets.iter_mut() {
            total += u64::from(*o);
            *o = u32::try_from(total).unwrap_or_else(|_| {
                panic!("neighbour search: more than 2^32 - 1 neighbour entries in total")
            });
        }

        // 5. Fill pass, each particle into its own slots.
        self.indices.resize(total as usize, 0);
        if near_radius.is_some() {
            self.near_indices.resize(total as usize, 0);
        }
        let out = Out {
            indices: &mut self.indices,
            near_indices: &mut self.near_indices,
            near_len: &mut self.near_len,
        };
        fill(&cells, positions, cell_of, &self.offsets, 0..n, out);
    }

    /// The neighbours of particle `i` closer than the near radius, in the
    /// order of [`NeighbourList::of`], when the list was built with
    /// [`NeighbourList::build_with_near`]; otherwise all of `of(i)`. Either
    /// way every neighbour closer than the near radius is in it.
    pub fn near(&self, i: usize) -> &[u32] {
        if self.near_radius.is_none() {
            return self.of(i);
        }
        let start = self.offsets[i] as usize;
        &self.near_indices[start..start + self.near_len[i] as usize]
    }

    /// The radius of [`NeighbourList::near`], if it was built with one.
    pub fn near_radius(&self) -> Option<f64> {
        self.near_radius
    }

    /// The neighbours of particle `i`.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Number of particles the list was built for.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// `true` if the list holds no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat offsets, `len() + 1` entries: the neighbours of `i` are
    /// `indices()[offsets()[i]..offsets()[i + 1]]`.
    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// All neighbour lists, concatenated in particle order.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Total number of neighbour entries (each pair counts twice).
    pub fn total(&self) -> usize {
        self.indices.len()
    }

    /// The particle indices sorted by cell: cells numbered row-major (`y`
    /// outer, cells of side about the radius from the lower-left corner of the
    /// bounding box), ascending index within a cell. A permutation of
    /// `0..len()`; reordering the particles by it improves cache locality.
    pub fn cell_order(&self) -> &[u32] {
        &self.order
    }
}

/// The parts of the output arrays that belong to a range of particles.
struct Out<'a> {
    indices: &'a mut [u32],
    /// Empty when there is no near list.
    near_indices: &'a mut [u32],
    near_len: &'a mut [u32],
}

impl<'a> Out<'a> {
    /// Splits off the first `particles` particles, whose entries are the
    /// first `entries`.
    fn split(self, particles: usize, entries: usize) -> (Out<'a>, Out<'a>) {
        // The near arrays are either as long as the others or empty.
        let (indices, indices_hi) = self.indices.split_at_mut(entries);
        let near_entries = entries.min(self.near_indices.len());
        let (near_indices, near_indices_hi) = self.near_indices.split_at_mut(near_entries);
        let near_particles = particles.min(self.near_len.len());
        let (near_len, near_len_hi) = self.near_len.split_at_mut(near_particles);
        (
            Out {
                indices,
                near_indices,
                near_len,
            },
            Out {
                indices: indices_hi,
                near_indices: near_indices_hi,
                near_len: near_len_hi,
            },
        )
    }
}

/// Writes the neighbours of the particles in `range` into `out`, which holds
/// their part of the arrays (from `offsets[range.start]`), splitting the
/// range recursively into disjoint halves for rayon.
fn fill(
    cells: &Cells,
    positions: &[Vec2],
    cell_of: &[u32],
    offsets: &[u32],
    range: std::ops::Range<usize>,
    out: Out,
) {
    let (lo, hi) = (range.start, range.end);
    if hi - lo <= GRAIN {
        let base = offsets[lo] as usize;
        for i in lo..hi {
            let slot = offsets[i] as usize - base..offsets[i + 1] as usize - base;
            let (p, cell) = (&positions[i], cell_of[i]);
            if out.near_len.is_empty() {
                cells.write::<false>(i, p, cell, &mut out.indices[slot], &mut []);
            } else {
                let near_out = &mut out.near_indices[slot.clone()];
                out.near_len[i - lo] =
                    cells.write::<true>(i, p, cell, &mut out.indices[slot], near_out);
            }
        }
        return;
    }
    let mid = lo + (hi - lo) / 2;
    let (left, right) = out.split(mid - lo, (offsets[mid] - offsets[lo]) as usize);
    rayon::join(
        || fill(cells, positions, cell_of, offsets, lo..mid, left),
        || fill(cells, positions, cell_of, offsets, mid..hi, right),
    );
}

/// O(N²) reference search, same contract as [`NeighbourList::build`] (same
/// squared-distance test); each list sorted ascending.
pub fn brute_force(positions: &[Vec2], radius: f64) -> Vec<Vec<u32>> {
    let r2 = radius * radius;
    positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            positions
                .iter()
                .enumerate()
                .filter(|&(j, q)| j != i && within(p, q, r2))
                .map(|(j, _)| j as u32)
                .collect()
        })
        .collect()
}
