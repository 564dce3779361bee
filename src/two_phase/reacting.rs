//! Reacting gas (the seed's eqs. 13–17, method.md §4).
//!
//! A gas particle surrounded by liquid cannot be left to the gas stage alone:
//! the liquid stage would see it as free surface, nothing would push the
//! liquid back, and the gas pressure would climb without bound. Such a particle
//! is *reacting gas*: it joins the liquid stage with liquid density.
//!
//! For gas particle `i`, over neighbours `j` that are liquid or already
//! reacting gas, within the density radius `re`:
//! `n_a1 = Σ w(r_ij)` (standard weight) and `n_a2 = Σ 1` (step weight).
//! `i` reacts if `n_a1 ≥ β_at n0` or `n_a2 ≥ n0^a2`. The two tests catch
//! different cases: gas particles entrained side by side hide one another
//! from the standard density but each still has many liquid neighbours (the
//! count test); a lone droplet landing on a gas particle gives few neighbours
//! but close ones (the density test).
//!
//! A newly reacting particle counts as liquid for its neighbours, so the rule
//! is iterated to a fixed point. Each sweep reads only the previous sweep's
//! set and the set only grows, so the result is the same whatever the
//! particle order or thread count.
//!
//! **\[choice\]** beyond the seed, off unless a scene sets it: a hold. A
//! particle that reacted at the previous step passes the count test with
//! fewer neighbours (`n0_a2_held`), so entrained air that the flow shuffles
//! at the edge of the thresholds does not flicker in and out of the liquid
//! stage from one step to the next.

use crate::kernel::weight;
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, Vec2};
use rayon::prelude::*;

/// The thresholds of the rule and the kernel they apply to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReactingGasRule {
    /// β_at, in (0, 1].
    pub beta_at: f64,
    /// n0^a2: liquid neighbours (step weight) that make a gas particle react.
    pub n0_a2: f64,
    /// The count threshold for a particle that reacted at the previous step
    /// (at most `n0_a2`; equal to it without a hold, the seed's rule).
    pub n0_a2_held: f64,
    /// Reference number density n0 of the density radius.
    pub n0: f64,
    /// Density radius re \[m\].
    pub re: f64,
}

/// The two tests of the rule for one gas particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReactingTests {
    /// `n_a1`: standard-weight number density of liquid and reacting gas.
    pub liquid_density: f64,
    /// `n_a2`: how many liquid and reacting gas neighbours lie within `re`.
    pub liquid_count: usize,
    /// `n_a1 ≥ β_at n0`.
    pub by_density: bool,
    /// `n_a2 ≥ n0^a2`.
    pub by_count: bool,
}

impl ReactingGasRule {
    /// Both tests for particle `i`, given the current reacting set and
    /// whether `i` reacted at the previous step.
    pub fn tests(
        &self,
        i: usize,
        kind: &[Kind],
        position: &[Vec2],
        neighbours: &NeighbourList,
        reacting: &[bool],
        was_reacting: bool,
    ) -> ReactingTests {
        let (mut standard, mut count) = (0.0, 0usize);
        let ri = position[i];
        for &j in neighbours.near(i) {
            let j = j as usize;
            if kind[j] != Kind::Liquid && !reacting[j] {
                continue;
            }
            let w = weight((position[j] - ri).norm(), self.re);
            if w > 0.0 {
                standard += w;
                count += 1;
            }
        }
        ReactingTests {
            liquid_density: standard,
            liquid_count: count,
            by_density: standard >= self.beta_at * self.n0,
            by_count: count as f64
                >= if was_reacting {
                    self.n0_a2_held
                } else {
                    self.n0_a2
                },
        }
    }

    fn reacts(
        &self,
        i: usize,
        kind: &[Kind],
        position: &[Vec2],
        neighbours: &NeighbourList,
        reacting: &[bool],
        was_reacting: bool,
    ) -> bool {
        let t = self.tests(i, kind, position, neighbours, reacting, was_reacting);
        t.by_density || t.by_count
    }
}

/// Marks the reacting gas particles in `reacting` (resized to the particle
/// count; false for every non-gas particle). On entry `reacting` holds the
/// previous step's marks, which the hold reads (any length: a particle beyond
/// it did not react). `scratch` and `previous` are reused between calls.
/// `neighbours.near` must cover the rule's radius. Returns the number of
/// sweeps until nothing changed (at least 1).
pub fn mark_reacting_gas(
    rule: &ReactingGasRule,
    kind: &[Kind],
    position: &[Vec2],
    neighbours: &NeighbourList,
    reacting: &mut Vec<bool>,
    previous: &mut Vec<bool>,
    scratch: &mut Vec<bool>,
) -> usize {
    let n = kind.len();
    std::mem::swap(reacting, previous);
    previous.resize(n, false);
    reacting.clear();
    reacting.resize(n, false);
    scratch.clear();
    scratch.resize(n, false);
    let mut sweeps = 0;
    loop {
        sweeps += 1;
        let current: &[bool] = reacting;
        let was: &[bool] = previous;
        let changed = scratch
            .par_iter_mut()
            .enumerate()
            .map(|(i, next)| {
                *next = current[i]
                    || (kind[i] == Kind::Gas
                        && rule.reacts(i, kind, position, neighbours, current, was[i]));
                *next != current[i]
            })
            .filter(|&c| c)
            .count();
        std::mem::swap(reacting, scratch);
        if changed == 0 {
            return sweeps;
        }
    }
}
