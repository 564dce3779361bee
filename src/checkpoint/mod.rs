//! Checkpoints: everything a run needs to continue exactly where it stopped.
//!
//! A checkpoint holds the solver state that carries from one step to the next
//! (particles including the pressures that warm-start the next solve, time,
//! step, the last step report, the number density written to frames, the
//! stage timers, and with gas the gas-stage pressures and reacting marks),
//! every parameter the solver runs with (which the explorer
//! may have changed since the scene was loaded), the scene text verbatim, and
//! for a headless run its place in the output schedule ([`RunProgress`]).
//! Neighbour lists, kernels and the pressure matrix are rebuilt by the first
//! step after loading; none of them carries information between steps.
//!
//! # File format (version [`FORMAT_VERSION`])
//! `MAGIC` (8 bytes), the format version (u32), the payload length (u64), the
//! FNV-1a hash of the payload (u64), then the payload: little-endian fields in
//! the order of `encode`, floats as raw bits. [`load`] checks each in turn and
//! refuses a file of another version, a truncated or corrupted one with a
//! [`CheckpointError`] naming the file; no byte string makes it panic.
//!
//! Files are written atomically (write, sync, rename), so `DIR/checkpoint` is
//! always the complete newest checkpoint.

mod bytes;
mod fields;

use crate::output::atomic::write_atomically;
use crate::output::vtk::VtkFormat;
use crate::scene::{Scene, SceneError};
use crate::solver::Solver;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The name of the checkpoint file inside a run's output folder.
pub const FILE_NAME: &str = "checkpoint";

/// The version this build writes and the only one it reads. Bump it whenever
/// the payload changes: an old file is then refused with a clear message
/// instead of being misread.
pub const FORMAT_VERSION: u32 = 12;

const MAGIC: &[u8; 8] = b"MPSCHKPT";
/// Magic, version, payload length, checksum.
const HEADER_LEN: usize = 8 + 4 + 8 + 8;

/// Where a headless run stands in its output schedule, restored exactly so
/// that the resumed run writes rows, frames and checkpoints at the same steps.
#[derive(Clone, Debug, PartialEq)]
pub struct RunProgress {
    /// End time of the run \[s\].
    pub until: f64,
    /// Interval between diagnostics rows \[s\].
    pub interval: f64,
    pub next_row: f64,
    pub vtk_every: Option<f64>,
    pub next_frame: Option<f64>,
    pub vtk_format: VtkFormat,
    pub checkpoint_every: Option<f64>,
    pub next_checkpoint: Option<f64>,
    /// Numbered frames written so far (the next is `frame_{frames:06}`).
    pub frames: u64,
    /// Rows of `diagnostics.csv` and entries of `run.pvd` written so far:
    /// anything after them was written after this checkpoint and is dropped.
    pub csv_rows: u64,
    pub pvd_entries: u64,
    /// Wall time of the run so far \[s\] (the `wall_s` column continues from it).
    pub wall_seconds: f64,
}

/// What [`load`] gives back.
pub struct Restored {
    /// The scene parsed again from the stored text (with its original path).
    pub scene: Scene,
    pub solver: Solver,
    /// `None` for a checkpoint saved outside a headless run (the explorer).
    pub progress: Option<RunProgress>,
}

#[derive(Debug, Error)]
pub enum CheckpointError {
    #[error("cannot read checkpoint {path}: {source}")]
    Read { path: PathBuf, source: io::Error },
    #[error("cannot write checkpoint {path}: {source}")]
    Write { path: PathBuf, source: io::Error },
    #[error("{path}: not an mps checkpoint (no checkpoint signature at its start)")]
    NotACheckpoint { path: PathBuf },
    #[error(
        "{path}: checkpoint format version {found}, this build reads version {FORMAT_VERSION}; \
         resume it with the mps version that wrote it"
    )]
    Version { path: PathBuf, found: u32 },
    #[error("{path}: truncated: {found} bytes, {expected} expected")]
    Truncated {
        path: PathBuf,
        expected: u64,
        found: u64,
    },
    #[error("{path}: checksum mismatch, file corrupted")]
    Checksum { path: PathBuf },
    #[error("{path}: invalid checkpoint: {message}")]
    Invalid { path: PathBuf, message: String },
    #[error("{path}: the scene stored in the checkpoint does not load: {source}")]
    Scene { path: PathBuf, source: SceneError },
}

impl CheckpointError {
    /// Whether the checkpoint itself is at fault (missing, damaged, of
    /// another version), as opposed to a failure to write one.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, CheckpointError::Write { .. })
    }
}

/// Writes a checkpoint of `solver`, which runs `scene`, to `path` atomically.
pub fn save(
    path: &Path,
    solver: &Solver,
    scene: &Scene,
    progress: Option<&RunProgress>,
) -> Result<(), CheckpointError> {
    let payload = fields::encode(solver, scene, progress);
    write_atomically(path, |w: &mut dyn Write| {
        w.write_all(MAGIC)?;
        w.write_all(&FORMAT_VERSION.to_le_bytes())?;
        w.write_all(&(payload.len() as u64).to_le_bytes())?;
        w.write_all(&bytes::fnv1a(&payload).to_le_bytes())?;
        w.write_all(&payload)
    })
    .map_err(|source| CheckpointError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads the checkpoint at `path` and rebuilds the solver and scene.
pub fn load(path: &Path) -> Result<Restored, CheckpointError> {
    let data = std::fs::read(path).map_err(|source| CheckpointError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    decode(&data, path)
}

/// [`load`] on bytes already read; `path` names them in errors.
pub fn decode(data: &[u8], path: &Path) -> Result<Restored, CheckpointError> {
    let payload = check_header(data, path)?;
    let invalid = |message: String| CheckpointError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    let decoded = fields::decode(payload).map_err(invalid)?;
    let scene = Scene::parse(&decoded.scene_text, &decoded.scene_source).map_err(|source| {
        CheckpointError::Scene {
            path: path.to_path_buf(),
            source,
        }
    })?;
    let mut solver = decoded.solver;
    solver.moving_walls = scene.moving_walls(&solver.particles).map_err(|m| {
        invalid(format!(
            "the particles do not fit the stored scene's moving walls: {m}"
        ))
    })?;
    Ok(Restored {
        scene,
        solver,
        progress: decoded.progress,
    })
}

/// Checks signature, version, length and checksum; returns the payload.
fn check_header<'a>(data: &'a [u8], path: &Path) -> Result<&'a [u8], CheckpointError> {
    let path = path.to_path_buf();
    let truncated = |expected: u64, path: PathBuf| CheckpointError::Truncated {
        path,
        expected,
        found: data.len() as u64,
    };
    let magic_len = MAGIC.len().min(data.len());
    if data[..magic_len] != MAGIC[..magic_len] {
        return Err(CheckpointError::NotACheckpoint { path });
    }
    if data.len() < HEADER_LEN {
        return Err(truncated(HEADER_LEN as u64, path));
    }
    let word = |at: usize| u64::from_le_bytes(data[at..at + 8].try_into().expect("8 bytes"));
    // The version comes before the length so that a file of another version
    // is named as such even if the rest of its header is laid out differently.
    let version = u32::from_le_bytes(data[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(CheckpointError::Version {
            path,
            found: version,
        });
    }
    let (length, checksum) = (word(12), word(20));
    let expected = (HEADER_LEN as u64).saturating_add(length);
    if (data.len() as u64) < expected {
        return Err(truncated(expected, path));
    }
    if data.len() as u64 > expected {
        return Err(CheckpointError::Invalid {
            path,
            message: format!(
                "{} bytes after the end of the data",
                data.len() as u64 - expected
            ),
        });
    }
    let payload = &data[HEADER_LEN..];
    if bytes::fnv1a(payload) != checksum {
        return Err(CheckpointError::Checksum { path });
    }
    Ok(payload)
}
