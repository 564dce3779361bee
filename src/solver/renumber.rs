//! Renumbering the particles in the order of the neighbour grid's cells.
//!
//! Every pass of a step reads a particle's neighbours by index, so a flow
//! that has scattered its particles in memory pays for it in cache misses.
//! With `[solver] reorder_interval = k > 0`, at the first step and every k
//! steps, the particles are renumbered in [`NeighbourList::cell_order`]:
//! cells row-major, `y` outer, each about a search radius wide, and within
//! a cell in their previous order. It is off by default: measured on the
//! two-phase bench (README, "Particle order"), it takes 17 % off a step of
//! shuffled particles but adds 5 % on a lattice still in the scene's
//! row-by-row order, and it changes the rounding of every result.
//!
//! What moves is the state a step carries to the next: the particle fields
//! (their `id` with them, so output can follow a particle), the last
//! reacting-gas marks and gas pressures, the members of moving walls, and the
//! last number density (it is written to checkpoints and frames). Everything
//! else per particle a step recomputes before reading it.

use super::Solver;
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, Vec2};
use rayon::prelude::*;

/// The permutation and the spare buffers of a renumbering, kept between
/// renumberings so that one does not allocate once the sizes are reached.
#[derive(Clone, Debug, Default)]
pub struct Renumbering {
    /// `new_index[i]`: where the particle at index `i` goes.
    new_index: Vec<u32>,
    pub(crate) spare: Spare,
}

/// One spare buffer per element type: a field is gathered into its spare
/// buffer, and the two are swapped.
#[derive(Clone, Debug, Default)]
pub(crate) struct Spare {
    vec2: Vec<Vec2>,
    f64: Vec<f64>,
    u32: Vec<u32>,
    kind: Vec<Kind>,
    bool: Vec<bool>,
}

impl Spare {
    pub(crate) fn f64(&mut self, values: &mut Vec<f64>, order: &[u32]) {
        gather(values, order, &mut self.f64);
    }

    pub(crate) fn bool(&mut self, values: &mut Vec<bool>, order: &[u32]) {
        gather(values, order, &mut self.bool);
    }
}

/// `values[k] ← values[order[k]]` for every `k`, through `spare`.
fn gather<T: Copy + Send + Sync>(values: &mut Vec<T>, order: &[u32], spare: &mut Vec<T>) {
    debug_assert_eq!(values.len(), order.len());
    spare.clear();
    spare.par_extend(order.par_iter().map(|&old| values[old as usize]));
    std::mem::swap(values, spare);
}

/// Whether the step about to be taken renumbers first.
pub(super) fn due(s: &Solver) -> bool {
    let every = s.settings.reorder_interval;
    every > 0 && s.step.is_multiple_of(every)
}

/// Renumbers every particle in the cell order of `neighbours`, which must
/// have been built on the current positions (and is stale afterwards).
pub(super) fn by_cell(s: &mut Solver, neighbours: &NeighbourList) {
    let order = neighbours.cell_order();
    let r = &mut s.renumbering;
    let p = &mut s.particles;
    gather(&mut p.position, order, &mut r.spare.vec2);
    gather(&mut p.velocity, order, &mut r.spare.vec2);
    r.spare.f64(&mut p.pressure, order);
    gather(&mut p.kind, order, &mut r.spare.kind);
    gather(&mut p.id, order, &mut r.spare.u32);
    r.spare.f64(&mut s.number_density, order);
    gather(&mut s.neighbour_count, order, &mut r.spare.u32);
    if let Some(gas) = s.gas.as_mut() {
        gas.renumber(order, &mut r.spare);
    }
    if !s.moving_walls.is_empty() {
        r.new_index.resize(order.len(), 0);
        for (k, &old) in order.iter().enumerate() {
            r.new_index[old as usize] = k as u32;
        }
        s.moving_walls.renumber(&r.new_index);
    }
}
