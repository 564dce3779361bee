//! Prescribed wall motion: the wave paddle, and any wall a scene moves.
//!
//! A moving wall translates rigidly along a fixed unit `direction`: each of
//! its particles (wall and dummy layers) sits at `rest + (d(t) − d(0)) ·
//! direction` and moves with `d'(t) · direction`. The wall is therefore where
//! the scene draws it at t = 0, whatever the law's own offset.
//!
//! Laws ([`MotionLaw`]):
//! - a sine `d = A ρ(t) sin(ω t)`, ramped from rest by `ρ(t) = ½ (1 − cos(π
//!   t / T_r))` over the ramp time `T_r` (1 after it), so the paddle starts
//!   with zero displacement, velocity and acceleration jump-free;
//! - a piston wavemaker: the same sine with the amplitude `S / 2` that linear
//!   wavemaker theory (Dean & Dalrymple 1991, §6) gives for a target wave
//!   height `H`, period `T` and still-water depth `h`:
//!   `H / S = 2 (cosh 2kh − 1) / (sinh 2kh + 2kh)`, `ω² = g k tanh kh`;
//! - a time series `(t_k, d_k)` read from a file, linearly interpolated (the
//!   velocity is the slope of the current segment) and held at its ends.
//!
//! The solver moves the walls to the end of each step before the number
//! density is taken, so the pressure solve sees the wall where it will be,
//! and wall velocities enter the viscous term and the divergence source.

use crate::particles::{Particles, Vec2};
use std::f64::consts::PI;

/// How a wall's displacement along its direction evolves, in metres.
#[derive(Clone, Debug, PartialEq)]
pub enum MotionLaw {
    /// `d = amplitude ρ(t) sin(2π t / period)`.
    Sine {
        /// Amplitude \[m\] (half the stroke).
        amplitude: f64,
        /// Period \[s\].
        period: f64,
        /// Ramp time `T_r` \[s\]; 0 starts at full amplitude.
        ramp: f64,
    },
    /// Piecewise-linear displacement \[m\] at increasing times \[s\].
    Series {
        time: Vec<f64>,
        displacement: Vec<f64>,
    },
}

/// A wall's motion: a law and the direction it acts along.
#[derive(Clone, Debug, PartialEq)]
pub struct WallMotion {
    pub law: MotionLaw,
    /// Unit vector of the translation.
    pub direction: Vec2,
}

impl MotionLaw {
    /// Displacement \[m\] and its rate \[m/s\] at time `t` \[s\].
    pub fn at(&self, t: f64) -> (f64, f64) {
        match self {
            MotionLaw::Sine {
                amplitude,
                period,
                ramp,
            } => {
                let omega = 2.0 * PI / period;
                let (rho, rho_rate) = if *ramp > 0.0 && t < *ramp {
                    let a = PI / ramp;
                    (0.5 * (1.0 - (a * t).cos()), 0.5 * a * (a * t).sin())
                } else {
                    (1.0, 0.0)
                };
                let (s, c) = (omega * t).sin_cos();
                (
                    amplitude * rho * s,
                    amplitude * (rho_rate * s + rho * omega * c),
                )
            }
            MotionLaw::Series { time, displacement } => {
                let last = time.len() - 1;
                if t <= time[0] {
                    return (displacement[0], 0.0);
                }
                if t >= time[last] {
                    return (displacement[last], 0.0);
                }
                // The segment k with time[k] <= t < time[k + 1].
                let k = time.partition_point(|&tk| tk <= t) - 1;
                let rate = (displacement[k + 1] - displacement[k]) / (time[k + 1] - time[k]);
                (displacement[k] + rate * (t - time[k]), rate)
            }
        }
    }
}

impl WallMotion {
    /// The least and greatest offset along `direction` \[m\] the wall
    /// ever takes (for a sine, its amplitude either way).
    pub fn travel(&self) -> (f64, f64) {
        match &self.law {
            MotionLaw::Sine { amplitude, .. } => (-amplitude, *amplitude),
            MotionLaw::Series { displacement, .. } => {
                let d0 = displacement[0];
                displacement.iter().fold((0.0f64, 0.0f64), |(lo, hi), d| {
                    (lo.min(d - d0), hi.max(d - d0))
                })
            }
        }
    }

    /// Offset from the rest position \[m\] and velocity \[m/s\] at time `t`.
    pub fn state(&self, t: f64) -> (Vec2, Vec2) {
        let (d, rate) = self.law.at(t);
        let (d0, _) = self.law.at(0.0);
        (self.direction * (d - d0), self.direction * rate)
    }
}

/// Linear wavemaker theory for a piston paddle: the stroke `S` \[m\] (twice
/// the amplitude) that makes waves of height `height` \[m\] and period
/// `period` \[s\] in still water `depth` \[m\] deep under gravity `g`
/// \[m/s²\], and the wavenumber `k` \[1/m\].
pub fn piston_stroke(height: f64, period: f64, depth: f64, g: f64) -> (f64, f64) {
    let k = wavenumber(period, depth, g);
    let kh2 = 2.0 * k * depth;
    let height_over_stroke = 2.0 * (kh2.cosh() - 1.0) / (kh2.sinh() + kh2);
    (height / height_over_stroke, k)
}

/// The wavenumber \[1/m\] of linear waves of period `period` \[s\] in water
/// `depth` \[m\] deep: the root of `ω² = g k tanh(k h)` by Newton's method
/// from the larger of the deep- and shallow-water guesses (the function
/// `g k tanh kh − ω²` is increasing and concave, so Newton from above
/// converges monotonically).
pub fn wavenumber(period: f64, depth: f64, g: f64) -> f64 {
    let omega = 2.0 * PI / period;
    let mut k = (omega * omega / g).max(omega / (g * depth).sqrt());
    for _ in 0..100 {
        let th = (k * depth).tanh();
        let f = g * k * th - omega * omega;
        let df = g * th + g * k * depth * (1.0 - th * th);
        let step = f / df;
        k -= step;
        if step.abs() <= 1e-14 * k {
            break;
        }
    }
    k
}

/// The moving walls of a solver: for each, its motion and its particles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MovingWalls {
    walls: Vec<MovingWall>,
}

#[derive(Clone, Debug, PartialEq)]
struct MovingWall {
    motion: WallMotion,
    /// Particle indices (wall and dummy layers).
    members: Vec<u32>,
    /// Their positions at t = 0 \[m\].
    rest: Vec<Vec2>,
}

impl MovingWalls {
    /// Adds a wall whose particles are `members` (indices into the particle
    /// set), at `rest` \[m\] when the wall's offset is zero.
    pub fn push(&mut self, motion: WallMotion, members: Vec<u32>, rest: Vec<Vec2>) {
        assert_eq!(members.len(), rest.len());
        self.walls.push(MovingWall {
            motion,
            members,
            rest,
        });
    }

    pub fn is_empty(&self) -> bool {
        self.walls.is_empty()
    }

    /// Puts every moving wall where its law has it at time `t` \[s\].
    pub fn place(&self, particles: &mut Particles, t: f64) {
        for wall in &self.walls {
            let (offset, velocity) = wall.motion.state(t);
            for (&i, rest) in wall.members.iter().zip(&wall.rest) {
                particles.position[i as usize] = rest + offset;
                particles.velocity[i as usize] = velocity;
            }
        }
    }

    /// Follows a renumbering of the particles: the particle at index `i`
    /// is now at `new_index[i]`.
    pub fn renumber(&mut self, new_index: &[u32]) {
        for wall in &mut self.walls {
            for m in &mut wall.members {
                *m = new_index[*m as usize];
            }
        }
    }

    /// The offset \[m\] and velocity \[m/s\] of each moving wall at `t`.
    pub fn states(&self, t: f64) -> impl Iterator<Item = (Vec2, Vec2)> + '_ {
        self.walls.iter().map(move |w| w.motion.state(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wavenumber_solves_the_dispersion_relation() {
        for (period, depth) in [(0.777, 0.1), (2.0, 0.05), (0.5, 1.0), (10.0, 5.0)] {
            let g = 9.81;
            let k = wavenumber(period, depth, g);
            let omega = 2.0 * PI / period;
            let residual = g * k * (k * depth).tanh() - omega * omega;
            assert!(residual.abs() < 1e-10 * omega * omega, "{period} {depth}");
        }
    }

    #[test]
    fn the_piston_stroke_has_the_shallow_and_deep_water_limits() {
        // Shallow water: H/S → kh (Dean & Dalrymple); deep water: H/S → 2.
        let g = 9.81;
        let (s, k) = piston_stroke(0.01, 20.0, 0.1, g);
        assert!(((0.01 / s) / (k * 0.1) - 1.0).abs() < 0.01);
        let (s, _) = piston_stroke(0.01, 0.3, 2.0, g);
        assert!((0.01 / s - 2.0).abs() < 1e-6);
    }

    #[test]
    fn the_ramped_sine_starts_from_rest_and_its_rate_is_its_derivative() {
        let law = MotionLaw::Sine {
            amplitude: 0.02,
            period: 0.8,
            ramp: 1.6,
        };
        assert_eq!(law.at(0.0), (0.0, 0.0));
        for t in [0.05, 0.4, 1.2, 1.599, 1.601, 2.5] {
            let h = 1e-6;
            let slope = (law.at(t + h).0 - law.at(t - h).0) / (2.0 * h);
            assert!((slope - law.at(t).1).abs() < 1e-6, "t = {t}");
        }
        // Full amplitude after the ramp.
        assert!((law.at(1.6 + 0.2).0 - 0.02).abs() < 1e-12);
    }

    #[test]
    fn a_series_interpolates_and_holds_its_ends() {
        let law = MotionLaw::Series {
            time: vec![0.0, 1.0, 3.0],
            displacement: vec![0.0, 0.1, -0.1],
        };
        assert_eq!(law.at(-1.0), (0.0, 0.0));
        assert_eq!(law.at(0.5), (0.05, 0.1));
        assert!((law.at(2.0).0 - 0.0).abs() < 1e-15);
        assert_eq!(law.at(2.0).1, -0.1);
        assert_eq!(law.at(4.0), (-0.1, 0.0));
    }

    #[test]
    fn a_wall_is_drawn_where_the_scene_puts_it_at_t0() {
        let motion = WallMotion {
            law: MotionLaw::Series {
                time: vec![0.0, 1.0],
                displacement: vec![0.3, 0.4],
            },
            direction: Vec2::new(1.0, 0.0),
        };
        let (offset, _) = motion.state(0.0);
        assert_eq!(offset, Vec2::zeros());
        let (offset, velocity) = motion.state(0.5);
        assert!((offset.x - 0.05).abs() < 1e-12);
        assert!((velocity.x - 0.1).abs() < 1e-12);
    }
}
