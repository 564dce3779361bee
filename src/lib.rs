//! `mps`: a 2D Moving Particle Semi-implicit solver for free-surface and
//! gas–liquid two-phase flow. The library holds the physics; the `mps`
//! binary only parses the command line and drives it.
//!
//! Module map (see `docs/architecture.md`):
//! - [`particles`]: particle data as struct-of-arrays.
//! - [`neighbours`]: cell-list neighbour search.
//! - [`kernel`]: the MPS weight, n0 and λ, and the discrete operators.
//! - [`pressure`]: the pressure Poisson equation and its PCG solve.
//! - [`solver`]: the time step as a pipeline of passes.
//! - [`two_phase`]: reacting gas and the gas stage of the pressure step.
//! - [`scene`]: scene files (TOML) and the particle layout.
//! - [`probes`]: measurements for the diagnostics CSV.
//! - [`profiles`]: velocity profiles along a vertical section.
//! - [`output`]: VTK frames, the .pvd collection and the CSV.
//! - [`run`]: a headless run from start to end time, or resumed from a checkpoint.
//! - [`checkpoint`]: the solver state saved to a file and loaded back bit for bit.
//! - [`wall_motion`]: prescribed wall motion (the wave paddle).
//! - [`validate`]: the reference cases at several resolutions and settings,
//!   their errors, and the validation report.
//! - [`live`]: a run stepping in a background thread, steered by commands
//!   and watched through snapshots (the explorer's engine).

pub mod checkpoint;
pub mod kernel;
pub mod live;
pub mod neighbours;
pub mod output;
pub mod parallel;
pub mod particles;
pub mod pressure;
pub mod probes;
pub mod profiles;
pub mod run;
pub mod scene;
pub mod solver;
pub mod two_phase;
pub mod validate;
pub mod wall_motion;
