//! Velocity profiles: the liquid's `u` and `v` against elevation along a
//! vertical section at chosen times (the seed's Fig. 6 compares such
//! profiles under the breaking crest with PIV).
//!
//! A profile takes the liquid particles within `half_width` of the section
//! `x`, sorts them into bins of height `bin` counted from the domain's
//! bottom (so the bins are the same at every time), and writes the mean
//! velocity of every non-empty bin. Each requested time is written once,
//! at the first step that reaches it, to its own file
//! `profiles/NAME_KKK.csv` (`KKK` the index of the time), atomically.

use crate::output::atomic::write_atomically;
use crate::particles::{Kind, Particles, Vec2};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// A profile as a scene declares it (`[[profile]]`). Lengths in m, times in s.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileSpec {
    /// Names the files (`profiles/NAME_KKK.csv`).
    pub name: String,
    /// Abscissa of the vertical section \[m\].
    pub x: f64,
    /// Times to sample, increasing \[s\].
    pub times: Vec<f64>,
    /// Liquid within this distance of the section counts \[m\].
    pub half_width: f64,
    /// Height of the elevation bins \[m\].
    pub bin: f64,
}

/// One bin of a sampled profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileBin {
    /// Elevation of the bin centre \[m\].
    pub y: f64,
    /// Mean liquid velocity in the bin \[m/s\].
    pub velocity: Vec2,
    pub particles: usize,
}

impl ProfileSpec {
    /// The profile of `particles` now; `floor` is the elevation bins count
    /// from (the domain's bottom) \[m\].
    pub fn sample(&self, particles: &Particles, floor: f64) -> Vec<ProfileBin> {
        let mut sums: Vec<(Vec2, usize)> = Vec::new();
        for i in 0..particles.len() {
            let r = particles.position[i];
            if particles.kind[i] != Kind::Liquid || (r.x - self.x).abs() > self.half_width {
                continue;
            }
            let k = ((r.y - floor) / self.bin).floor().max(0.0) as usize;
            if sums.len() <= k {
                sums.resize(k + 1, (Vec2::zeros(), 0));
            }
            sums[k].0 += particles.velocity[i];
            sums[k].1 += 1;
        }
        sums.iter()
            .enumerate()
            .filter(|(_, (_, n))| *n > 0)
            .map(|(k, (sum, n))| ProfileBin {
                y: floor + (k as f64 + 0.5) * self.bin,
                velocity: sum / *n as f64,
                particles: *n,
            })
            .collect()
    }

    /// The file of time number `k` inside the run folder `out`.
    pub fn path(&self, out: &Path, k: usize) -> PathBuf {
        out.join("profiles")
            .join(format!("{}_{k:03}.csv", self.name))
    }
}

/// How a profile file starts: what tells a run's profiles from a user's
/// own CSV files in the same folder.
pub const FILE_START: &str = "# velocity profile ";

/// Writes one sampled profile as CSV (`y_m,u_m_s,v_m_s,particles`) after a
/// comment line saying where and when it was taken.
pub fn write(
    path: &Path,
    spec: &ProfileSpec,
    requested: f64,
    time: f64,
    step: u64,
    bins: &[ProfileBin],
) -> io::Result<()> {
    write_atomically(path, |w: &mut dyn Write| {
        writeln!(
            w,
            "{FILE_START}{} at x = {} m (liquid within {} m), requested t = {} s, sampled at \
             t = {} s (step {step})",
            spec.name, spec.x, spec.half_width, requested, time
        )?;
        writeln!(w, "y_m,u_m_s,v_m_s,particles")?;
        for b in bins {
            writeln!(
                w,
                "{},{},{},{}",
                b.y, b.velocity.x, b.velocity.y, b.particles
            )?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_profile_averages_the_liquid_near_the_section_by_elevation() {
        let mut p = Particles::default();
        let mut add = |kind, x: f64, y: f64, u: f64| {
            p.push(kind, Vec2::new(x, y));
            *p.velocity.last_mut().unwrap() = Vec2::new(u, -u);
        };
        add(Kind::Liquid, 0.5, 0.01, 1.0);
        add(Kind::Liquid, 0.501, 0.015, 3.0); // same bin [0.01, 0.02)
        add(Kind::Liquid, 0.5, 0.035, 5.0);
        add(Kind::Liquid, 0.52, 0.01, 100.0); // off the section
        add(Kind::Gas, 0.5, 0.01, 100.0); // not liquid
        let spec = ProfileSpec {
            name: "s".into(),
            x: 0.5,
            times: vec![1.0],
            half_width: 0.002,
            bin: 0.01,
        };
        let bins = spec.sample(&p, 0.0);
        assert_eq!(bins.len(), 2);
        assert!((bins[0].y - 0.015).abs() < 1e-12 && bins[0].particles == 2);
        assert!((bins[0].velocity - Vec2::new(2.0, -2.0)).norm() < 1e-12);
        assert!((bins[1].y - 0.035).abs() < 1e-12 && bins[1].particles == 1);
    }
}
