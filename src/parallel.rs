//! Small parallel helpers whose results do not depend on the thread count.

use rayon::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};

/// Elements per chunk of a deterministic reduction. Fixed, so the grouping of
/// floating-point additions never depends on how rayon splits the work.
const CHUNK: usize = 4096;

/// `Σ_{i<n} f(i)`, summed chunk by chunk in parallel, the chunk sums added in
/// order: bit-identical whatever the number of threads.
pub fn sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let chunks = n.div_ceil(CHUNK);
    let partial: Vec<f64> = (0..chunks)
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum::<f64>())
        .collect();
    partial.iter().sum()
}

/// Fills variable-length rows in parallel: row `r` owns
/// `data[start[r] - start[0] .. start[r + 1] - start[0]]` of both slices.
/// The rows are split recursively, so every row is written by exactly one task.
pub fn fill_rows<A: Send, B: Send>(
    rows: Range<usize>,
    start: &[usize],
    a: &mut [A],
    b: &mut [B],
    fill: &(impl Fn(usize, &mut [A], &mut [B]) + Sync),
) {
    let base = start[rows.start];
    if rows.len() <= 512 {
        for r in rows {
            let (lo, hi) = (start[r] - base, start[r + 1] - base);
            fill(r, &mut a[lo..hi], &mut b[lo..hi]);
        }
        return;
    }
    let mid = rows.start + rows.len() / 2;
    let split = start[mid] - base;
    let (a_lo, a_hi) = a.split_at_mut(split);
    let (b_lo, b_hi) = b.split_at_mut(split);
    rayon::join(
        || fill_rows(rows.start..mid, start, a_lo, b_lo, fill),
        || fill_rows(mid..rows.end, start, a_hi, b_hi, fill),
    );
}

/// Rows below which a row loop of [`split_rows`] stays on one thread.
const MIN_ROWS_PER_PART: usize = 256;

/// `f(first, rows)` on consecutive runs of `out`, one run per thread,
/// `first` being the index of a run's first row; the runs hold about the
/// same work, `work[i]` being the work before row `i` (a CSR matrix's
/// `row_start`, so that a run holds about as many entries as another) or,
/// for `None`, one unit a row. The first run is the calling thread's.
///
/// Why not rayon's own split: on two threads it hands a loop over in
/// several pieces, each a hand-over between the cores, and each piece
/// goes to whichever thread is free, so a row is written by one core in
/// one loop and read by the other in the next. One run per thread, split
/// by work rather than by rows (the rows of a pressure matrix in lattice
/// order differ: at 10^4 particles the first half of the rows holds 17 %
/// more entries than the second), made the two-thread step 2–4 % faster
/// at 10^4 and 3·10^4 particles (README, Benchmarks). The result does not
/// depend on the split: every row is computed alone. The price is that a
/// loop waits for its slowest run: a thread slowed by other work on the
/// machine is not relieved, as it is by rayon's pieces. The particle
/// passes, whose cost per particle varies with its kind, lost with one
/// run per thread split by count (docs/two-threads.md) and keep rayon's
/// split.
pub fn split_rows<T: Send>(
    out: &mut [T],
    work: Option<&[usize]>,
    f: &(impl Fn(usize, &mut [T]) + Sync),
) {
    let parts = rayon::current_num_threads()
        .min(out.len() / MIN_ROWS_PER_PART)
        .max(1);
    split_into(out, 0, work, parts, f);
}

/// `f(i, &mut out[i])` for every row, split as [`split_rows`] splits.
pub fn for_rows<T: Send>(
    out: &mut [T],
    work: Option<&[usize]>,
    f: &(impl Fn(usize, &mut T) + Sync),
) {
    split_rows(out, work, &|first, rows: &mut [T]| {
        for (k, row) in rows.iter_mut().enumerate() {
            f(first + k, row);
        }
    });
}

/// [`split_rows`] of `out` (rows `first..first + out.len()`) in `parts` runs.
fn split_into<T: Send>(
    out: &mut [T],
    first: usize,
    work: Option<&[usize]>,
    parts: usize,
    f: &(impl Fn(usize, &mut [T]) + Sync),
) {
    let n = out.len();
    if parts <= 1 || n < 2 {
        f(first, out);
        return;
    }
    let left = parts / 2;
    let mid = match work {
        None => n * left / parts,
        Some(w) => {
            let (lo, hi) = (w[first], w[first + n]);
            let target = lo + (hi - lo) * left / parts;
            w[first..first + n].partition_point(|&s| s < target)
        }
    }
    .clamp(1, n - 1);
    let (a, b) = out.split_at_mut(mid);
    rayon::join(
        || split_into(a, first, work, left, f),
        || split_into(b, first + mid, work, parts - left, f),
    );
}

/// Frontier rows handed to one task of a [`FrontierSearch`] level (small:
/// the frontier of a search from a free surface is a few rows of particles).
const FRONTIER_CHUNK: usize = 64;

/// A breadth-first search over a graph given by neighbour lists, one level
/// at a time, each level in parallel. Which elements are reached does not
/// depend on the order the work is done in, so neither on the thread count.
/// The buffers are kept, so a search in the steady state allocates nothing.
#[derive(Debug, Default)]
pub struct FrontierSearch {
    reached: Vec<AtomicBool>,
    frontier: Vec<u32>,
    next: Vec<u32>,
    /// What each task of a level found, concatenated into `next`.
    found: Vec<Vec<u32>>,
}

/// Scratch space: a clone starts empty ([`FrontierSearch::run`] sizes it).
impl Clone for FrontierSearch {
    fn clone(&self) -> Self {
        FrontierSearch::default()
    }
}

impl FrontierSearch {
    /// Marks every element of `0..n` reachable from the `seed`s by `step`s
    /// from `i` to each `j` in `links(i)` with `joins(i, j)`.
    pub fn run<'a>(
        &mut self,
        n: usize,
        seed: impl Fn(usize) -> bool + Sync,
        links: impl Fn(usize) -> &'a [u32] + Sync,
        joins: impl Fn(usize, usize) -> bool + Sync,
    ) {
        self.reached.truncate(n);
        let old = self.reached.len();
        self.reached
            .extend((old..n).map(|_| AtomicBool::new(false)));
        let reached = &self.reached;
        reached.par_iter().enumerate().for_each(|(i, r)| {
            r.store(seed(i), Ordering::Relaxed);
        });
        self.frontier.clear();
        self.frontier
            .extend((0..n as u32).filter(|&i| reached[i as usize].load(Ordering::Relaxed)));
        while !self.frontier.is_empty() {
            let tasks = self.frontier.len().div_ceil(FRONTIER_CHUNK);
            if self.found.len() < tasks {
                self.found.resize_with(tasks, Vec::new);
            }
            let frontier = &self.frontier;
            let search = |(t, found): (usize, &mut Vec<u32>)| {
                found.clear();
                let end = ((t + 1) * FRONTIER_CHUNK).min(frontier.len());
                for &i in &frontier[t * FRONTIER_CHUNK..end] {
                    for &j in links(i as usize) {
                        let mark = &reached[j as usize];
                        if !mark.load(Ordering::Relaxed)
                            && joins(i as usize, j as usize)
                            && !mark.swap(true, Ordering::Relaxed)
                        {
                            found.push(j);
                        }
                    }
                }
            };
            self.found[..tasks]
                .par_iter_mut()
                .enumerate()
                .for_each(search);
            self.next.clear();
            for found in &self.found[..tasks] {
                self.next.extend_from_slice(found);
            }
            std::mem::swap(&mut self.frontier, &mut self.next);
        }
    }

    /// Whether the last [`FrontierSearch::run`] reached `i`.
    pub fn reached(&self, i: usize) -> bool {
        self.reached[i].load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sum_is_independent_of_threads() {
        let f = |i: usize| ((i as f64) * 0.37).sin() * 1e-3 + 1.0 / (1.0 + i as f64);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| sum(100_003, f));
        let b = two.install(|| sum(100_003, f));
        assert_eq!(a.to_bits(), b.to_bits());
        assert_eq!(sum(0, f), 0.0);
    }

    #[test]
    fn fill_rows_covers_every_row_once() {
        let lengths: Vec<usize> = (0..3000).map(|r| r % 7).collect();
        let mut start = vec![0];
        for l in &lengths {
            start.push(start.last().unwrap() + l);
        }
        let total = *start.last().unwrap();
        let mut a = vec![usize::MAX; total];
        let mut b = vec![0u8; total];
        fill_rows(0..lengths.len(), &start, &mut a, &mut b, &|r, a, b| {
            a.fill(r);
            b.fill(1);
        });
        for r in 0..lengths.len() {
            assert!(a[start[r]..start[r + 1]].iter().all(|&x| x == r));
        }
        assert!(b.iter().all(|&x| x == 1));
    }

    #[test]
    fn the_frontier_search_reaches_what_a_plain_search_does() {
        // A grid graph 200 x 200 searched from its left column, compared
        // with a sequential search: a wall at x = 70 with one gap, a closed
        // wall at x = 140, and scattered closed cells.
        let side = 200usize;
        let open = |i: usize| {
            let (x, y) = (i % side, i / side);
            !((x == 70 && y != 100) || x == 140 || i % 17 == 5)
        };
        let links: Vec<Vec<u32>> = (0..side * side)
            .map(|i| {
                let (x, y) = (i % side, i / side);
                let mut l = Vec::new();
                if x > 0 {
                    l.push((i - 1) as u32)
                }
                if x + 1 < side {
                    l.push((i + 1) as u32)
                }
                if y > 0 {
                    l.push((i - side) as u32)
                }
                if y + 1 < side {
                    l.push((i + side) as u32)
                }
                l
            })
            .collect();
        let seed = |i: usize| i.is_multiple_of(side) && open(i);
        let mut expected = vec![false; side * side];
        let mut stack: Vec<usize> = (0..side * side).filter(|&i| seed(i)).collect();
        stack.iter().for_each(|&i| expected[i] = true);
        while let Some(i) = stack.pop() {
            for &j in &links[i] {
                let j = j as usize;
                if open(j) && !expected[j] {
                    expected[j] = true;
                    stack.push(j);
                }
            }
        }
        assert!(expected.iter().filter(|&&e| !e).count() > side * side / 4);
        assert!(expected[199 * side + 100]); // beyond the gap
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut search = FrontierSearch::default();
            pool.install(|| {
                search.run(side * side, seed, |i| &links[i], |_, j| open(j));
            });
            for (i, &e) in expected.iter().enumerate() {
                assert_eq!(search.reached(i), e, "{threads} threads, element {i}");
            }
        }
    }
}
