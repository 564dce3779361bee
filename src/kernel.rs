//! The MPS kernel (Koshizuka & Oka 1996) and the constants of its operators.
//!
//! Weight `w(r) = re/r − 1` for `0 < r < re`, else 0. The particle number
//! density `n_i = Σ_j w(|r_ij|)` stands in for the fluid density; its value on
//! an ideal lattice, `n0`, is the incompressibility target. The Laplacian
//! `⟨∇²φ⟩_i = (2 D0 / (λ n0)) Σ_j (φ_j − φ_i) w_ij` needs `λ = Σ w r² / Σ w`,
//! which makes it exact on average for a diffusion from a point source. Both
//! constants are computed once, on a full square lattice around one particle,
//! for each radius the solver uses.

/// Spatial dimension (`D0` in the gradient and Laplacian).
pub const DIMENSION: f64 = 2.0;

/// The MPS weight function; `r` and `re` in the same unit.
#[inline]
pub fn weight(r: f64, re: f64) -> f64 {
    if r > 0.0 && r < re { re / r - 1.0 } else { 0.0 }
}

/// The squared distance from which [`weight`] is 0: `weight(r2.sqrt(), re)`
/// is non-zero exactly for `0 < r2 < weight_end_r2(re)`, so that a loop can
/// pass over a pair without weight before taking its square root (and, where
/// it needs only to know that the weight is not 0, without the division).
/// Exact, and not `re²`: for the last few `r` below `re`, `re / r` rounds
/// to 1 and the weight there is 0. (0 for a radius with no weight at all:
/// not positive, or NaN.)
pub fn weight_end_r2(re: f64) -> f64 {
    // Along positive floats the bit pattern orders as the value does, and
    // the root and the division are monotonic, so `no_weight` turns from
    // false to true once between the smallest float and infinity (where
    // it is true); bisect on the bits for where.
    let no_weight = |bits: u64| weight(f64::from_bits(bits).sqrt(), re) == 0.0;
    let (mut lo, mut hi) = (1u64, f64::INFINITY.to_bits());
    if no_weight(lo) {
        return 0.0;
    }
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if no_weight(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    f64::from_bits(hi)
}

/// The pair factor `w(r) / r²` of the pressure gradient for a pair at
/// squared distance `r2` \[m²\], with `r` taken no shorter than `min_r` \[m\]
/// (the caller multiplies by `r_ij` and the pressure difference, so a
/// closer pair pushes as hard as one at `min_r`); 0 outside `(0, re)`.
#[inline]
pub fn gradient_factor(r2: f64, re: f64, min_r: f64) -> f64 {
    let r = r2.sqrt();
    let w = weight(r, re);
    if w <= 0.0 {
        0.0
    } else if r >= min_r {
        w / r2
    } else {
        weight(min_r, re) / (min_r * r)
    }
}

/// The weight of a pair at distance `r` taken no shorter than `min_r`
/// (same unit): `w(max(r, min_r))` inside `(0, re)`, 0 outside. A pair at
/// `min_r` or farther has exactly `w(r)`.
#[inline]
pub fn bounded_weight(r: f64, re: f64, min_r: f64) -> f64 {
    if r > 0.0 && r < re {
        weight(r.max(min_r), re)
    } else {
        0.0
    }
}

/// Number density `Σ_j w(|r_ij|)` and neighbour count of particle `i` over
/// the neighbours `j` in `neighbours` for which `include(j)` holds, each
/// pair taken no closer than `min_r` \[m\] ([`bounded_weight`]; 0: none),
/// with the radius of `kernel`.
#[inline]
pub fn density_and_count(
    positions: &[crate::particles::Vec2],
    neighbours: &[u32],
    i: usize,
    kernel: &LatticeSums,
    min_r: f64,
    include: impl Fn(usize) -> bool,
) -> (f64, u32) {
    let re = kernel.re;
    let ri = positions[i];
    let (mut sum, mut count) = (0.0, 0);
    for &j in neighbours {
        let j = j as usize;
        if !include(j) {
            continue;
        }
        // No weight from here out, bounded or not: the bound only takes a
        // pair farther out, where there is no weight either.
        let r2 = (positions[j] - ri).norm_squared();
        if !kernel.has_weight(r2) {
            continue;
        }
        let w = bounded_weight(r2.sqrt(), re, min_r);
        if w > 0.0 {
            sum += w;
            count += 1;
        }
    }
    (sum, count)
}

/// Lattice sums of the kernel for one radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatticeSums {
    /// Radius \[m\].
    pub re: f64,
    /// Number density of an interior particle of the ideal lattice.
    pub n0: f64,
    /// Number of neighbours closer than `re` on the ideal lattice.
    pub count0: usize,
    /// `λ = Σ w r² / Σ w` \[m²\].
    pub lambda: f64,
    /// [`weight_end_r2`] of `re` \[m²\]: the weight is non-zero exactly
    /// for `0 < r² < end_r2`.
    pub end_r2: f64,
}

impl LatticeSums {
    /// Sums over a square lattice of spacing `l0` \[m\] for radius `re` \[m\].
    pub fn square_lattice(l0: f64, re: f64) -> Self {
        let reach = (re / l0).ceil() as i64 + 1;
        let (mut n0, mut count0, mut wr2) = (0.0, 0, 0.0);
        for i in -reach..=reach {
            for j in -reach..=reach {
                if i == 0 && j == 0 {
                    continue;
                }
                let r = l0 * ((i * i + j * j) as f64).sqrt();
                let w = weight(r, re);
                if w > 0.0 {
                    n0 += w;
                    count0 += 1;
                    wr2 += w * r * r;
                }
            }
        }
        LatticeSums {
            re,
            n0,
            count0,
            lambda: wr2 / n0,
            end_r2: weight_end_r2(re),
        }
    }

    /// Whether a pair at squared distance `r2` \[m²\] (computed as
    /// `d.norm_squared()`) has weight: `weight(r2.sqrt(), re) != 0`, told
    /// without the root ([`weight_end_r2`]).
    #[inline]
    pub fn has_weight(&self, r2: f64) -> bool {
        r2 > 0.0 && r2 < self.end_r2
    }

    /// Coefficient of the Laplacian, `2 D0 / (λ n0)` \[1/m²\].
    pub fn laplacian_coefficient(&self) -> f64 {
        2.0 * DIMENSION / (self.lambda * self.n0)
    }

    /// Coefficient of the gradient, `D0 / n0`.
    pub fn gradient_coefficient(&self) -> f64 {
        DIMENSION / self.n0
    }
}

/// The two kernels the solver uses: a short one for number density and
/// gradient, a long one for the Laplacian (Koshizuka et al. 1998).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernels {
    pub density: LatticeSums,
    pub laplacian: LatticeSums,
}

impl Kernels {
    /// Radii given in units of `l0` \[m\].
    pub fn new(l0: f64, re_density_l0: f64, re_laplacian_l0: f64) -> Self {
        Kernels {
            density: LatticeSums::square_lattice(l0, re_density_l0 * l0),
            laplacian: LatticeSums::square_lattice(l0, re_laplacian_l0 * l0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_vanishes_outside_support() {
        assert_eq!(weight(0.0, 1.0), 0.0);
        assert_eq!(weight(1.0, 1.0), 0.0);
        assert_eq!(weight(2.0, 1.0), 0.0);
        assert!((weight(0.5, 1.0) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn weight_end_r2_is_where_the_weight_ends_to_the_last_bit() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for re in [2.1 * 0.002, 4.0 * 0.002, 4.6 * 0.0024, 2.1, 3.3e-5, 7.0] {
            let end = weight_end_r2(re);
            let has_weight = |r2: f64| weight(r2.sqrt(), re) != 0.0;
            assert!(has_weight(f64::from_bits(end.to_bits() - 1)), "re = {re}");
            assert!(!has_weight(end), "re = {re}");
            // Every float within 300 steps of the end and of re², and
            // random distances inside and just outside the radius.
            let sweep = |centre: f64| {
                let bits = centre.to_bits();
                (bits - 300..bits + 300).map(f64::from_bits)
            };
            let random: Vec<f64> = (0..20_000)
                .map(|k| {
                    re * re
                        * if k % 2 == 0 {
                            1.2 * uniform()
                        } else {
                            0.999 + 0.002 * uniform()
                        }
                })
                .collect();
            for r2 in sweep(end).chain(sweep(re * re)).chain(random).chain([
                0.0,
                -0.0,
                f64::NAN,
                f64::from_bits(1),
                f64::MAX,
                f64::INFINITY,
            ]) {
                assert_eq!(
                    has_weight(r2),
                    r2 > 0.0 && r2 < end,
                    "re = {re}, r2 = {r2:e}"
                );
            }
        }
    }

    #[test]
    fn a_radius_without_weight_ends_it_at_zero() {
        // 1e-170: below the root of the smallest float, so no distance
        // but 0 is that short.
        for re in [0.0, -1.0, f64::NAN, 1e-170] {
            assert_eq!(weight_end_r2(re), 0.0);
            assert_eq!(weight(f64::from_bits(1).sqrt(), re), 0.0);
        }
        assert_eq!(weight_end_r2(f64::INFINITY), f64::INFINITY);
    }

    #[test]
    fn gradient_factor_is_the_seeds_beyond_the_bound_and_capped_within() {
        let (re, min_r) = (2.1, 0.5);
        for r in [0.5, 0.7, 1.0, 1.9] {
            let r2: f64 = r * r;
            assert_eq!(gradient_factor(r2, re, min_r), weight(r2.sqrt(), re) / r2);
        }
        // The pair term's size, r · factor, stops growing at min_r.
        let at_bound = 0.5 * gradient_factor(0.25, re, min_r);
        for r in [0.01, 0.08, 0.3, 0.49] {
            let size = r * gradient_factor(r * r, re, min_r);
            assert!(
                (size / at_bound - 1.0).abs() < 1e-12,
                "{r}: {size} {at_bound}"
            );
            if r <= 0.3 {
                assert!(
                    weight(r, re) / r > 3.0 * at_bound,
                    "the seed's grows as 1/r²"
                );
            }
        }
        assert_eq!(gradient_factor(0.0, re, min_r), 0.0);
        assert_eq!(gradient_factor(re * re, re, min_r), 0.0);
        // Without a bound it is the seed's everywhere.
        assert_eq!(gradient_factor(0.01, re, 0.0), weight(0.1, re) / 0.01);
    }

    #[test]
    fn bounded_weight_is_the_seeds_beyond_the_bound_and_flat_within() {
        let (re, min_r) = (2.1, 0.5);
        for r in [0.5, 0.7, 1.0, 1.9, 2.1, 3.0] {
            assert_eq!(bounded_weight(r, re, min_r), weight(r, re));
        }
        for r in [0.01, 0.08, 0.3, 0.49] {
            assert_eq!(bounded_weight(r, re, min_r), weight(min_r, re));
            assert!(weight(r, re) > bounded_weight(r, re, min_r));
        }
        // A coincident pair counts nothing, as in the seed's weight.
        assert_eq!(bounded_weight(0.0, re, min_r), 0.0);
        for r in [0.01, 0.3, 1.0] {
            assert_eq!(bounded_weight(r, re, 0.0), weight(r, re));
        }
    }

    #[test]
    fn lattice_sums_for_re_2_1() {
        // 12 neighbours within 2.1 l0: 4 at l0, 4 at √2 l0, 4 at 2 l0.
        let s = LatticeSums::square_lattice(1.0, 2.1);
        assert_eq!(s.count0, 12);
        let expected =
            4.0 * (2.1 - 1.0) + 4.0 * (2.1 / 2f64.sqrt() - 1.0) + 4.0 * (2.1 / 2.0 - 1.0);
        assert!((s.n0 - expected).abs() < 1e-12);
    }

    #[test]
    fn lattice_sums_scale_with_spacing() {
        let a = LatticeSums::square_lattice(1.0, 4.0);
        let b = LatticeSums::square_lattice(0.002, 0.008);
        assert!((a.n0 - b.n0).abs() < 1e-9);
        assert!((a.lambda * 0.002 * 0.002 - b.lambda).abs() < 1e-15);
        assert_eq!(a.count0, b.count0);
    }
}
