//! The reacting-gas rule (the seed's eqs. 13–17) on hand-built particle sets.
//!
//! The two situations of the seed's Fig. 2: gas particles entrained side by
//! side are caught by the count test and not the density test; a lone droplet
//! landing on a gas particle is caught by the density test and not the count
//! test. The fixed point spreads through chains of gas and does not depend
//! on particle order.

use mps::kernel::LatticeSums;
use mps::neighbours::NeighbourList;
use mps::particles::{Kind, Vec2};
use mps::two_phase::reacting::{ReactingGasRule, mark_reacting_gas};
use proptest::prelude::*;

const L0: f64 = 1.0;

fn seed_rule() -> ReactingGasRule {
    let re = 2.1 * L0;
    ReactingGasRule {
        beta_at: 0.85,
        n0_a2: 10.0,
        n0_a2_held: 10.0,
        n0: LatticeSums::square_lattice(L0, re).n0,
        re,
    }
}

/// A square block of liquid, (2h+1)² particles centred on the origin, with
/// the lattice points in `gas` turned into gas.
fn block(h: i32, gas: &[(i32, i32)]) -> (Vec<Kind>, Vec<Vec2>) {
    let mut kind = Vec::new();
    let mut position = Vec::new();
    for j in -h..=h {
        for i in -h..=h {
            position.push(Vec2::new(i as f64 * L0, j as f64 * L0));
            kind.push(if gas.contains(&(i, j)) {
                Kind::Gas
            } else {
                Kind::Liquid
            });
        }
    }
    (kind, position)
}

fn index_of(position: &[Vec2], at: (i32, i32)) -> usize {
    let p = Vec2::new(at.0 as f64 * L0, at.1 as f64 * L0);
    position.iter().position(|q| (q - p).norm() < 1e-9).unwrap()
}

fn mark(rule: &ReactingGasRule, kind: &[Kind], position: &[Vec2]) -> (Vec<bool>, usize) {
    mark_after(rule, kind, position, Vec::new())
}

/// [`mark`] with `before` as the previous step's marks (which the hold reads).
fn mark_after(
    rule: &ReactingGasRule,
    kind: &[Kind],
    position: &[Vec2],
    before: Vec<bool>,
) -> (Vec<bool>, usize) {
    let mut neighbours = NeighbourList::new();
    neighbours.build(position, rule.re);
    let (mut reacting, mut previous, mut scratch) = (before, Vec::new(), Vec::new());
    let sweeps = mark_reacting_gas(
        rule,
        kind,
        position,
        &neighbours,
        &mut reacting,
        &mut previous,
        &mut scratch,
    );
    (reacting, sweeps)
}

#[test]
fn gas_pair_entrained_side_by_side_is_caught_by_the_count_test() {
    let rule = seed_rule();
    let (kind, position) = block(4, &[(0, 0), (1, 0)]);
    let mut neighbours = NeighbourList::new();
    neighbours.build(&position, rule.re);
    let none = vec![false; kind.len()];
    for at in [(0, 0), (1, 0)] {
        let i = index_of(&position, at);
        let t = rule.tests(i, &kind, &position, &neighbours, &none, false);
        // The partner hides the nearest neighbour: 11 of 12 neighbours are
        // liquid, but the density loses w(l0) = 1.1 of n0 = 6.54.
        assert_eq!(t.liquid_count, 11, "{t:?}");
        assert!(t.by_count && !t.by_density, "{t:?}");
    }
    let (reacting, _) = mark(&rule, &kind, &position);
    assert!(reacting[index_of(&position, (0, 0))]);
    assert!(reacting[index_of(&position, (1, 0))]);

    // The density test alone would leave both as gas: the 1999 model's failure.
    let density_only = ReactingGasRule {
        n0_a2: f64::INFINITY,
        ..rule
    };
    let (reacting, _) = mark(&density_only, &kind, &position);
    assert_eq!(reacting.iter().filter(|&&r| r).count(), 0);
}

#[test]
fn droplet_landing_on_a_gas_particle_is_caught_by_the_density_test() {
    let rule = seed_rule();
    // A patch of gas (7 × 7 lattice) with a two-particle droplet closing in
    // on the centre particle from above, 0.3 l0 away.
    let mut kind = Vec::new();
    let mut position = Vec::new();
    for j in -3..=3 {
        for i in -3..=3 {
            position.push(Vec2::new(i as f64, j as f64) * L0);
            kind.push(Kind::Gas);
        }
    }
    for x in [-0.15, 0.15] {
        position.push(Vec2::new(x, 0.3) * L0);
        kind.push(Kind::Liquid);
    }
    let centre = index_of(&position, (0, 0));
    let mut neighbours = NeighbourList::new();
    neighbours.build(&position, rule.re);
    let t = rule.tests(
        centre,
        &kind,
        &position,
        &neighbours,
        &vec![false; kind.len()],
        false,
    );
    assert_eq!(t.liquid_count, 2, "{t:?}");
    assert!(t.by_density && !t.by_count, "{t:?}");

    let (reacting, _) = mark(&rule, &kind, &position);
    assert!(reacting[centre]);
    let count_only = ReactingGasRule {
        beta_at: 1.0,
        n0: f64::INFINITY,
        ..rule
    };
    let (reacting, _) = mark(&count_only, &kind, &position);
    assert!(!reacting[centre], "the count test alone misses the droplet");
}

#[test]
fn gas_far_from_liquid_does_not_react() {
    let rule = seed_rule();
    // Liquid block 9 × 9 with a gas band 3 particles thick replacing its top.
    let gas: Vec<(i32, i32)> = (-4..=4)
        .flat_map(|i| (2..=4).map(move |j| (i, j)))
        .collect();
    let (kind, position) = block(4, &gas);
    let (reacting, _) = mark(&rule, &kind, &position);
    for (i, r) in reacting.iter().enumerate() {
        if kind[i] != Kind::Gas {
            assert!(!r, "a non-gas particle was marked");
        }
    }
    // The top row of gas, two rows above the liquid, has no liquid within re.
    assert!(!reacting[index_of(&position, (0, 4))]);
    // A flat interface: the first gas row sees 4 of 12 liquid: not reacting.
    assert!(!reacting[index_of(&position, (0, 2))]);
}

#[test]
fn reaction_spreads_through_a_chain_to_a_fixed_point() {
    let rule = seed_rule();
    // A vertical chain of five gas particles in liquid. Alone, only the ends
    // have enough liquid neighbours (10); the inner three have 9, 8 and 9
    // and react only once the ends count as liquid.
    let chain: Vec<(i32, i32)> = (-2..=2).map(|j| (0, j)).collect();
    let (kind, position) = block(5, &chain);
    let mut neighbours = NeighbourList::new();
    neighbours.build(&position, rule.re);
    let none = vec![false; kind.len()];
    let count = |at| {
        let t = rule.tests(
            index_of(&position, at),
            &kind,
            &position,
            &neighbours,
            &none,
            false,
        );
        assert!(!t.by_density, "{at:?}: {t:?}");
        t.liquid_count
    };
    assert_eq!(
        [
            count((0, -2)),
            count((0, -1)),
            count((0, 0)),
            count((0, 1)),
            count((0, 2))
        ],
        [10, 9, 8, 9, 10]
    );

    let (reacting, sweeps) = mark(&rule, &kind, &position);
    for at in &chain {
        assert!(reacting[index_of(&position, *at)], "{at:?} not reacting");
    }
    // Sweep 1: the ends; 2: the inner three; 3: no change.
    assert_eq!(sweeps, 3);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Shuffling the particles never changes which ones react.
    #[test]
    fn shuffling_particle_order_never_changes_the_result(
        seed in any::<u64>(),
        gas_fraction in 0.05f64..0.6,
        jitter in 0.0f64..0.3,
    ) {
        let rule = seed_rule();
        let mut rng = Lcg(seed);
        let (mut kind, mut position) = (Vec::new(), Vec::new());
        for j in 0..14 {
            for i in 0..14 {
                let d = Vec2::new(rng.next() - 0.5, rng.next() - 0.5) * (2.0 * jitter);
                position.push(Vec2::new(i as f64, j as f64) * L0 + d);
                kind.push(if rng.next() < gas_fraction { Kind::Gas } else { Kind::Liquid });
            }
        }
        let (reacting, _) = mark(&rule, &kind, &position);

        let mut order: Vec<usize> = (0..kind.len()).collect();
        for k in (1..order.len()).rev() {
            let m = (rng.next() * (k + 1) as f64) as usize;
            order.swap(k, m.min(k));
        }
        let shuffled_kind: Vec<Kind> = order.iter().map(|&i| kind[i]).collect();
        let shuffled_position: Vec<Vec2> = order.iter().map(|&i| position[i]).collect();
        let (shuffled, _) = mark(&rule, &shuffled_kind, &shuffled_position);
        for (k, &i) in order.iter().enumerate() {
            prop_assert_eq!(shuffled[k], reacting[i], "particle {} changed", i);
        }
    }
}

/// A 2 × 2 cluster of gas in liquid: each of its particles has 9 liquid
/// neighbours (the count test needs 10) and about 0.59 n0 (the density test
/// needs 0.85 n0), so the seed's rule leaves it out. A hold of 9 keeps it
/// reacting if it reacted at the previous step, and only then.
#[test]
fn a_hold_keeps_a_shielded_cluster_reacting_only_if_it_reacted() {
    let cluster = [(0, 0), (1, 0), (0, 1), (1, 1)];
    let (kind, position) = block(5, &cluster);
    let mut neighbours = NeighbourList::new();
    neighbours.build(&position, seed_rule().re);
    let members: Vec<usize> = cluster.iter().map(|&at| index_of(&position, at)).collect();
    let run = |rule: &ReactingGasRule, reacted: bool| {
        let mut before = vec![false; kind.len()];
        for &i in &members {
            before[i] = reacted;
        }
        let (reacting, _) = mark_after(rule, &kind, &position, before);
        members.iter().map(|&i| reacting[i]).collect::<Vec<bool>>()
    };
    let seed = seed_rule();
    let t = seed.tests(
        members[0],
        &kind,
        &position,
        &neighbours,
        &vec![false; kind.len()],
        true,
    );
    assert_eq!(t.liquid_count, 9, "{t:?}");
    assert!(!t.by_density, "{t:?}");
    assert_eq!(
        run(&seed, true),
        [false; 4],
        "without a hold the marks lapse"
    );
    let held = ReactingGasRule {
        n0_a2_held: 9.0,
        ..seed
    };
    assert_eq!(run(&held, true), [true; 4], "the hold keeps them");
    assert_eq!(
        run(&held, false),
        [false; 4],
        "the hold does not start a reaction"
    );
}

/// A small deterministic generator for the shuffles (values in [0, 1)).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}
