//! The cell-list neighbour search against the O(N²) reference.

use mps::neighbours::{NeighbourList, brute_force};
use mps::particles::Vec2;
use proptest::prelude::*;

/// The cell-list result as sorted lists, checking the flat layout on the way.
fn sorted_lists(list: &NeighbourList) -> Vec<Vec<u32>> {
    assert_eq!(list.offsets().len(), list.len() + 1);
    assert_eq!(list.total(), list.indices().len());
    (0..list.len())
        .map(|i| {
            let mut v = list.of(i).to_vec();
            v.sort_unstable();
            v
        })
        .collect()
}

fn check(positions: &[Vec2], radius: f64) {
    let mut list = NeighbourList::new();
    list.build(positions, radius);
    assert_eq!(list.len(), positions.len());
    assert_eq!(sorted_lists(&list), brute_force(positions, radius));
    check_cell_order(&list);
}

/// `cell_order` is a permutation.
fn check_cell_order(list: &NeighbourList) {
    let mut order = list.cell_order().to_vec();
    order.sort_unstable();
    assert!(order.iter().enumerate().all(|(k, &i)| k == i as usize));
}

/// A particle set: a box `w × h` at `(x0, y0)`, uniform points, clusters and
/// duplicates.
fn particle_set() -> impl Strategy<Value = (Vec<Vec2>, f64)> {
    let scale = prop_oneof![Just(1.0), Just(1e-3), Just(1e3), Just(1e-7)];
    (
        scale,
        -3.0f64..3.0,
        -3.0f64..3.0,
        prop_oneof![Just(0.0), 1e-9f64..1e-3, 0.01f64..10.0],
        prop_oneof![Just(0.0), 1e-9f64..1e-3, 0.01f64..10.0],
        prop::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0u8..8), 0..400),
        prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 1..5),
        prop_oneof![0.001f64..0.05, 0.05f64..0.5, 0.5f64..3.0],
    )
        .prop_map(|(s, x0, y0, w, h, points, centres, rel_radius)| {
            let (x0, y0, w, h) = (x0 * s, y0 * s, w * s, h * s);
            let extent = w.max(h).max(1e-3 * s);
            let mut out: Vec<Vec2> = Vec::with_capacity(points.len());
            for (u, v, kind) in points {
                let p = match kind {
                    // Cluster around a centre, within a tenth of the radius.
                    0..=1 => {
                        let c = centres[(u * centres.len() as f64) as usize % centres.len()];
                        Vec2::new(
                            x0 + c.0 * w + (v - 0.5) * 0.1 * rel_radius * extent,
                            y0 + c.1 * h + (u - 0.5) * 0.1 * rel_radius * extent,
                        )
                    }
                    // Duplicate an earlier point.
                    2 if !out.is_empty() => out[(u * out.len() as f64) as usize % out.len()],
                    // Uniform in the box.
                    _ => Vec2::new(x0 + u * w, y0 + v * h),
                };
                out.push(p);
            }
            (out, rel_radius * extent)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn cell_list_equals_brute_force((positions, radius) in particle_set()) {
        let mut list = NeighbourList::new();
        list.build(&positions, radius);
        prop_assert_eq!(sorted_lists(&list), brute_force(&positions, radius));
    }

    #[test]
    fn rebuild_reuses_buffers_correctly(
        (a, ra) in particle_set(),
        (b, rb) in particle_set(),
    ) {
        let mut list = NeighbourList::new();
        list.build(&a, ra);
        list.build(&b, rb);
        prop_assert_eq!(sorted_lists(&list), brute_force(&b, rb));
        list.build(&a, ra);
        prop_assert_eq!(sorted_lists(&list), brute_force(&a, ra));
    }

    /// The near sub-list is the full list filtered by the shorter radius,
    /// in the full list's order (so sums over it add the same terms in the
    /// same order), and the full list is what `build` alone gives.
    #[test]
    fn near_list_is_the_full_list_filtered_in_order(
        (positions, radius) in particle_set(),
        fraction in prop_oneof![Just(1.0), 0.05f64..1.0],
        (other, other_radius) in particle_set(),
    ) {
        let near_radius = radius * fraction;
        let mut list = NeighbourList::new();
        // Built first for another set, so stale buffers would show.
        list.build_with_near(&other, other_radius, other_radius * 0.5);
        list.build_with_near(&positions, radius, near_radius);
        let mut plain = NeighbourList::new();
        plain.build(&positions, radius);
        prop_assert_eq!(list.indices(), plain.indices());
        prop_assert_eq!(list.near_radius(), Some(near_radius));
        let r2 = near_radius * near_radius;
        for i in 0..positions.len() {
            let expected: Vec<u32> = list
                .of(i)
                .iter()
                .copied()
                .filter(|&j| {
                    let d = positions[j as usize] - positions[i];
                    d.x * d.x + d.y * d.y < r2
                })
                .collect();
            prop_assert_eq!(list.near(i), &expected[..], "particle {}", i);
            // Without a near radius, `near` is the whole list.
            prop_assert_eq!(plain.near(i), plain.of(i));
        }
    }
}

#[test]
#[should_panic(expected = "near radius must lie in")]
fn near_radius_beyond_the_search_radius_panics() {
    let mut list = NeighbourList::new();
    list.build_with_near(&[Vec2::new(0.0, 0.0)], 1.0, 1.5);
}

#[test]
fn empty_and_single() {
    check(&[], 1.0);
    check(&[Vec2::new(3.0, -2.0)], 1.0);
    let mut list = NeighbourList::new();
    list.build(&[], 1.0);
    assert!(list.is_empty());
    assert_eq!(list.offsets(), &[0]);
}

#[test]
fn all_at_one_point() {
    let positions = vec![Vec2::new(0.25, 0.5); 100];
    check(&positions, 0.1);
    let mut list = NeighbourList::new();
    list.build(&positions, 0.1);
    assert!((0..100).all(|i| list.of(i).len() == 99));
}

#[test]
fn distance_equal_to_radius_is_excluded() {
    let positions = [
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(0.0, 0.5),
    ];
    let mut list = NeighbourList::new();
    list.build(&positions, 1.0);
    assert_eq!(list.of(0), &[2]);
    assert!(list.of(1).is_empty());
    check(&positions, 1.0);
}

#[test]
fn huge_spread_is_guarded() {
    // Two tight groups 1e300 apart with a tiny radius: the cell count would be
    // absurd without the guard.
    let mut positions = Vec::new();
    for k in 0..50 {
        let t = k as f64 * 1e-3;
        positions.push(Vec2::new(-1e300 + t, t));
        positions.push(Vec2::new(1e300 - t, -t));
        positions.push(Vec2::new(t, 1e300 * t));
    }
    check(&positions, 2.5e-3);
    // The extent itself overflows f64.
    let extreme = [
        Vec2::new(-f64::MAX, 0.0),
        Vec2::new(f64::MAX, 0.0),
        Vec2::new(f64::MAX, 1.0),
        Vec2::new(0.0, -f64::MAX),
    ];
    check(&extreme, 2.0);
    // An infinite radius: everyone is everyone's neighbour (as long as the
    // squared distance does not overflow).
    check(&positions, f64::INFINITY);
    let near: Vec<Vec2> = (0..60)
        .map(|k| Vec2::new(k as f64, 1e6 * k as f64))
        .collect();
    let mut list = NeighbourList::new();
    list.build(&near, f64::INFINITY);
    assert!((0..near.len()).all(|i| list.of(i).len() == near.len() - 1));
}

#[test]
fn thin_line_of_many_particles() {
    let positions: Vec<Vec2> = (0..3000)
        .map(|i| Vec2::new(i as f64 * 0.01, 1e-12 * (i % 7) as f64))
        .collect();
    check(&positions, 0.035);
}

#[test]
#[should_panic(expected = "non-finite position")]
fn nan_position_panics() {
    let mut list = NeighbourList::new();
    list.build(&[Vec2::new(0.0, 0.0), Vec2::new(f64::NAN, 1.0)], 1.0);
}

#[test]
#[should_panic(expected = "radius must be positive")]
fn zero_radius_panics() {
    let mut list = NeighbourList::new();
    list.build(&[Vec2::new(0.0, 0.0)], 0.0);
}

/// A jittered lattice of `n` particles (deterministic).
fn lattice(n: usize) -> Vec<Vec2> {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|k| {
            // Scrambled order, so that index order is not spatial order.
            let k = (k * 7919) % n;
            Vec2::new(
                (k % side) as f64 + 0.3 * (next() - 0.5),
                (k / side) as f64 + 0.3 * (next() - 0.5),
            )
        })
        .collect()
}

#[test]
fn identical_with_one_and_two_threads() {
    let positions = lattice(20_000);
    let run = |threads: usize| {
        common::with_threads(threads, || {
            let mut list = NeighbourList::new();
            list.build(&positions, 2.1);
            (
                list.offsets().to_vec(),
                list.indices().to_vec(),
                list.cell_order().to_vec(),
            )
        })
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one, two);
    assert_eq!(run(2), two);
}

#[test]
fn large_lattice_matches_brute_force_and_order_is_documented() {
    let positions = lattice(3000);
    let mut list = NeighbourList::new();
    list.build(&positions, 4.0);
    assert_eq!(sorted_lists(&list), brute_force(&positions, 4.0));
    // Neighbours appear in the relative order of `cell_order`.
    let mut rank = vec![0usize; positions.len()];
    for (k, &i) in list.cell_order().iter().enumerate() {
        rank[i as usize] = k;
    }
    for i in 0..positions.len() {
        assert!(
            list.of(i)
                .windows(2)
                .all(|w| rank[w[0] as usize] < rank[w[1] as usize])
        );
    }
}

mod common;
use common::counting;

#[global_allocator]
static ALLOCATOR: counting::Counting = counting::Counting;

#[test]
fn rebuild_does_not_allocate() {
    let positions = lattice(5000);
    // One thread, the current one, so that all the work is counted.
    let pool = common::current_thread_pool();
    let mut list = NeighbourList::new();
    list.build(&positions, 2.1);
    let moved: Vec<Vec2> = positions.iter().map(|p| p * 1.0001).collect();
    // The first rebuild may grow the buffers a little (more neighbours).
    list.build(&moved, 2.1);
    let count = counting::allocations(|| {
        list.build(&positions, 2.1);
        list.build(&moved, 2.1);
    });
    assert_eq!(count, 0);
    drop(pool);
}
