//! A headless run: step a scene from t = 0 to an end time, writing the
//! diagnostics CSV, VTK frames and the ParaView collection into one folder.
//!
//! Output layout of `DIR`:
//! - `diagnostics.csv`: one row per output interval (columns: [`Recorder::columns`]).
//! - `frames/frame_NNNNNN.vtu`: particle frames; `frames/diverged.vtu` holds
//!   the last state of a run that diverged.
//! - `run.pvd`: every frame with its time, for ParaView.
//! - `profiles/NAME_KKK.csv`: the scene's velocity profiles, one file per
//!   requested time ([`crate::profiles`]).
//! - `checkpoint`: the newest checkpoint, if the run was asked to write them
//!   ([`Checkpointing`]) or was interrupted; [`resume`] continues from it.
//!
//! Nothing is created before the scene has been built successfully, and
//! every file is written atomically.

use crate::checkpoint::{self, CheckpointError, RunProgress};
use crate::output::csv::CsvTable;
use crate::output::pvd::PvdCollection;
use crate::output::vtk::{PointData, VtkFormat, write_vtu};
use crate::particles::Kind;
use crate::probes::ProbeSet;
use crate::profiles::{self, ProfileSpec};
use crate::scene::{Scene, SceneError};
use crate::solver::{Solver, SolverError, TimeStepLimit};
use std::io::ErrorKind;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use thiserror::Error;

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Simulated end time \[s\].
    pub until: f64,
    /// Output folder.
    pub out: PathBuf,
    /// Interval between VTK frames \[s\]; `None`: no frames.
    pub vtk_every: Option<f64>,
    pub vtk_format: VtkFormat,
    /// Replace the output files of an earlier run in `out`.
    pub overwrite: bool,
}

/// Checkpoints of a headless run, and how to stop it early.
#[derive(Clone, Debug, Default)]
pub struct Checkpointing {
    /// Simulated time between checkpoints \[s\]; `None`: only when stopped
    /// (and, on [`resume`], keep the interval the checkpoint was written with).
    pub every: Option<f64>,
    /// Once set (by a signal handler, say), the run stops after the step in
    /// progress, writes a checkpoint and returns [`RunError::Interrupted`].
    /// The library never installs signal handlers itself.
    pub stop: Option<Arc<AtomicBool>>,
}

/// What a finished run did.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub steps: u64,
    /// Simulated time reached \[s\].
    pub time: f64,
    /// Wall time of the whole run, including the sessions before a resume.
    pub wall_seconds: f64,
    pub frames: usize,
    pub particles: usize,
}

#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error("{0}")]
    Options(String),
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(
        "the run diverged: {error}\nthe last state is in {last_frame}; frames written before are kept"
    )]
    Diverged {
        error: SolverError,
        last_frame: PathBuf,
    },
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The output folder does not match the checkpoint it holds.
    #[error("cannot resume from {dir}: {message}")]
    Resume { dir: PathBuf, message: String },
    /// Stopped on request; the output so far is complete and `checkpoint`
    /// continues it.
    #[error("interrupted at t = {time:.4} s (step {step}); checkpoint written to {checkpoint}")]
    Interrupted {
        checkpoint: PathBuf,
        time: f64,
        step: u64,
    },
    /// Stopped on request while the layout settled (`particles.settle_time`),
    /// before the clock started: nothing was written, nothing can resume.
    #[error(
        "interrupted while settling the layout, at t = {time:.4} s before the clock starts; \
         nothing was written"
    )]
    InterruptedSettling { time: f64 },
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The per-interval bookkeeping shared by headless runs and the explorer:
/// diagnostics rows, probes and frames.
pub struct Recorder {
    pub csv: CsvTable,
    pub pvd: PvdCollection,
    probes: ProbeSet,
    out: PathBuf,
    format: VtkFormat,
    frames: usize,
    row: Vec<f64>,
    kind_codes: Vec<i32>,
    started: Instant,
    /// Wall time of the sessions before a resume \[s\].
    wall_offset: f64,
    profiles: Vec<ProfileSpec>,
    /// For each profile, the index of the next time to sample.
    next_profile: Vec<usize>,
    /// Elevation the profile bins count from (the domain's bottom) \[m\].
    profile_floor: f64,
}

impl Recorder {
    /// Fixed diagnostics columns, before the probe columns.
    pub const COLUMNS: [&'static str; 22] = [
        "step",
        "time",
        "dt",
        "wall_s",
        "cg_iters",
        "cg_residual",
        "max_speed",
        "max_pressure",
        "kinetic_energy",
        "n_liquid",
        "n_gas",
        "n_reacting",
        "cg_iters_gas",
        "cg_residual_gas",
        "max_pressure_gas",
        "gas_area",
        "gas_x",
        "gas_y",
        "reacting_x",
        "reacting_y",
        "beta_at",
        "n0_a2",
    ];

    /// A recorder writing into `out` (which must exist, with `out/frames`).
    pub fn new(scene: &Scene, out: &Path, format: VtkFormat) -> Recorder {
        let probes = ProbeSet::new(
            scene.probes.clone(),
            scene.spacing,
            scene.solver.re_density * scene.spacing,
        );
        let mut columns: Vec<String> = Self::COLUMNS.iter().map(|s| s.to_string()).collect();
        columns.extend(probes.columns());
        Recorder {
            csv: CsvTable::new(&out.join("diagnostics.csv"), columns),
            pvd: PvdCollection::new(&out.join("run.pvd")),
            probes,
            out: out.to_path_buf(),
            format,
            frames: 0,
            row: Vec::new(),
            kind_codes: Vec::new(),
            started: Instant::now(),
            wall_offset: 0.0,
            next_profile: vec![0; scene.profiles.len()],
            profiles: scene.profiles.clone(),
            profile_floor: scene.domain.min.y,
        }
    }

    /// A recorder continuing the output in `out` from a checkpoint: loads the
    /// CSV and .pvd and drops whatever rows, entries and frames were written
    /// after the checkpoint (by a run killed before it could write another).
    pub fn resume(scene: &Scene, out: &Path, progress: &RunProgress) -> Result<Recorder, RunError> {
        let mut recorder = Recorder::new(scene, out, progress.vtk_format);
        let refuse = |message: String| RunError::Resume {
            dir: out.to_path_buf(),
            message,
        };
        let csv_path = recorder.csv.path().to_path_buf();
        let mut csv = CsvTable::load(&csv_path)
            .map_err(|e| refuse(format!("{}: {e}", csv_path.display())))?;
        if csv.columns() != recorder.columns() {
            return Err(refuse(format!(
                "{}: its columns differ from those of the checkpointed scene",
                csv_path.display()
            )));
        }
        let pvd_path = recorder.pvd.path().to_path_buf();
        let mut pvd = if progress.pvd_entries == 0 && !pvd_path.exists() {
            PvdCollection::new(&pvd_path)
        } else {
            PvdCollection::load(&pvd_path)
                .map_err(|e| refuse(format!("{}: {e}", pvd_path.display())))?
        };
        let short = |path: &Path, what: &str, has: usize, wants: u64| {
            refuse(format!(
                "{} has {has} {what}, but the checkpoint was written after {wants}: it does not belong to this checkpoint",
                path.display()
            ))
        };
        if (csv.rows() as u64) < progress.csv_rows {
            return Err(short(&csv_path, "rows", csv.rows(), progress.csv_rows));
        }
        if (pvd.entries().len() as u64) < progress.pvd_entries {
            let has = pvd.entries().len();
            return Err(short(&pvd_path, "frames", has, progress.pvd_entries));
        }
        csv.truncate(progress.csv_rows as usize);
        csv.flush().map_err(io_error(&csv_path))?;
        // A run without frames has no collection, and gets none here.
        if pvd_path.exists() {
            pvd.truncate(progress.pvd_entries as usize)
                .map_err(io_error(&pvd_path))?;
        }
        remove_frames_from(&out.join("frames"), progress.frames)?;
        recorder.csv = csv;
        recorder.pvd = pvd;
        recorder.frames = progress.frames as usize;
        recorder.wall_offset = progress.wall_seconds;
        Ok(recorder)
    }

    /// Writes every profile whose next time the solver has reached.
    pub fn record_profiles(&mut self, solver: &Solver) -> Result<(), RunError> {
        for (spec, next) in self.profiles.iter().zip(&mut self.next_profile) {
            while *next < spec.times.len() && reached(spec.times[*next], solver.time) {
                let path = spec.path(&self.out, *next);
                if let Some(dir) = path.parent() {
                    std::fs::create_dir_all(dir).map_err(io_error(dir))?;
                }
                let bins = spec.sample(&solver.particles, self.profile_floor);
                profiles::write(
                    &path,
                    spec,
                    spec.times[*next],
                    solver.time,
                    solver.step,
                    &bins,
                )
                .map_err(io_error(&path))?;
                *next += 1;
            }
        }
        Ok(())
    }

    /// Marks the profile times up to `time` \[s\] as written (a resumed run
    /// wrote them before its checkpoint).
    fn skip_profiles_to(&mut self, time: f64) {
        for (spec, next) in self.profiles.iter().zip(&mut self.next_profile) {
            *next = spec.times.iter().filter(|&&t| reached(t, time)).count();
        }
    }

    /// Wall time since the run started \[s\], across resumes.
    pub fn wall_seconds(&self) -> f64 {
        self.wall_offset + self.started.elapsed().as_secs_f64()
    }

    /// Column names of the diagnostics CSV.
    pub fn columns(&self) -> &[String] {
        self.csv.columns()
    }

    /// Appends a diagnostics row for the solver's current state and rewrites the CSV.
    pub fn record_row(&mut self, solver: &Solver) -> Result<(), RunError> {
        let report = solver.last_report;
        let n_gas = solver.particles.count(Kind::Gas);
        let gas_centroid = solver.particles.centroid(Kind::Gas);
        let reacting_centroid = solver.reacting_centroid();
        self.row.clear();
        self.row.extend([
            solver.step as f64,
            solver.time,
            report.map_or(0.0, |r| r.dt),
            self.wall_seconds(),
            report.map_or(0.0, |r| r.cg_iterations as f64),
            report.map_or(0.0, |r| r.cg_residual),
            solver.max_speed(),
            solver.max_pressure(),
            solver.kinetic_energy(),
            solver.particles.count(Kind::Liquid) as f64,
            n_gas as f64,
            solver.reacting_count() as f64,
            report
                .and_then(|r| r.gas_cg_iterations)
                .map_or(0.0, |n| n as f64),
            report.and_then(|r| r.gas_cg_residual).unwrap_or(0.0),
            solver.max_gas_pressure(),
            n_gas as f64 * solver.spacing * solver.spacing,
            gas_centroid.x,
            gas_centroid.y,
            reacting_centroid.x,
            reacting_centroid.y,
            solver.two_phase.beta_at,
            solver.two_phase.n0_a2,
        ]);
        self.probes.measure(
            &solver.particles,
            solver.gas.as_ref().map(|g| g.pressure.as_slice()),
            &mut self.row,
        );
        self.csv.push_row(&self.row);
        self.csv
            .flush()
            .map_err(io_error(&self.out.join("diagnostics.csv")))
    }

    /// Writes the current state as a frame named `name` (without extension)
    /// and lists it in the .pvd.
    pub fn write_frame(&mut self, solver: &Solver, name: &str) -> Result<PathBuf, RunError> {
        let p = &solver.particles;
        self.kind_codes.clear();
        self.kind_codes.extend((0..p.len()).map(|i| {
            if solver.is_reacting(i) {
                crate::two_phase::REACTING_GAS_CODE
            } else {
                p.kind[i].code()
            }
        }));
        let relative = format!("frames/{name}.vtu");
        let path = self.out.join(&relative);
        let mut data = vec![
            PointData::Scalar("pressure", &p.pressure),
            PointData::Vector("velocity", &p.velocity),
            PointData::Int("kind", &self.kind_codes),
            PointData::UInt("id", &p.id),
            PointData::Scalar("number_density", &solver.number_density),
        ];
        if let Some(gas) = &solver.gas {
            data.push(PointData::Scalar("gas_pressure", &gas.pressure));
        }
        write_vtu(&path, &p.position, &data, self.format).map_err(io_error(&path))?;
        self.pvd
            .add(solver.time, &relative)
            .map_err(io_error(&self.out.join("run.pvd")))?;
        self.frames += 1;
        Ok(path)
    }

    /// Writes the next numbered frame.
    pub fn write_numbered_frame(&mut self, solver: &Solver) -> Result<PathBuf, RunError> {
        let name = format!("frame_{:06}", self.frames);
        self.write_frame(solver, &name)
    }

    pub fn frames(&self) -> usize {
        self.frames
    }
}

/// Deletes numbered frames `frame_NNNNNN.vtu` with `NNNNNN >= first` in `frames`.
fn remove_frames_from(frames: &Path, first: u64) -> Result<(), RunError> {
    let entries = match std::fs::read_dir(frames) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_error(frames)(e)),
    };
    for entry in entries {
        let entry = entry.map_err(io_error(frames))?;
        let name = entry.file_name();
        let number = name
            .to_str()
            .and_then(|n| n.strip_prefix("frame_")?.strip_suffix(".vtu"))
            .and_then(|n| n.parse::<u64>().ok());
        if number.is_some_and(|k| k >= first) {
            let path = entry.path();
            std::fs::remove_file(&path).map_err(io_error(&path))?;
        }
    }
    Ok(())
}

/// Makes `out` and `out/frames`, refusing to mix with an earlier run's files.
pub fn prepare_output(out: &Path, overwrite: bool) -> Result<(), RunError> {
    let earlier = earlier_output(out, overwrite)?;
    if !earlier.is_empty() {
        replace_earlier(out, &earlier)?;
    }
    let frames = out.join("frames");
    std::fs::create_dir_all(&frames).map_err(io_error(&frames))
}

/// Removes an earlier run's files all or none: they are first moved into a
/// folder of their own in `out` (a rename, which cannot half-happen), and
/// put back if one of them cannot be moved, so that a file that cannot be
/// removed does not leave the earlier run half deleted.
fn replace_earlier(out: &Path, earlier: &[PathBuf]) -> Result<(), RunError> {
    let aside = out.join(format!(".replaced-{}", std::process::id()));
    for sub in ["", "frames", "profiles"] {
        let dir = aside.join(sub);
        std::fs::create_dir_all(&dir).map_err(io_error(&dir))?;
    }
    let mut moved: Vec<(&PathBuf, PathBuf)> = Vec::new();
    for path in earlier {
        // Kept under the same relative path, so that `frames/x` and
        // `profiles/x` cannot meet.
        let to = aside.join(path.strip_prefix(out).unwrap_or(path));
        if let Err(e) = std::fs::rename(path, &to) {
            for (from, to) in moved.iter().rev() {
                let _ = std::fs::rename(to, from);
            }
            let _ = std::fs::remove_dir(&aside);
            return Err(io_error(path)(e));
        }
        moved.push((path, to));
    }
    std::fs::remove_dir_all(&aside).map_err(io_error(&aside))
}

/// The files of an earlier run in `out`, to be replaced (with `overwrite`),
/// or the refusal to mix with them: checked before a run settles, which
/// can take minutes, and again when its output is made. Only the names a
/// run writes count ([`is_run_file`]): anything else a user keeps in `out`,
/// `out/frames` or `out/profiles` is neither a reason to refuse nor removed.
pub(crate) fn earlier_output(out: &Path, overwrite: bool) -> Result<Vec<PathBuf>, RunError> {
    if out.exists() && !out.is_dir() {
        return Err(RunError::Options(format!(
            "--out {} is a file, not a folder",
            out.display()
        )));
    }
    writable(out)?;
    let mut earlier = Vec::new();
    for (sub, kind) in [
        ("", RunFolder::Top),
        ("frames", RunFolder::Frames),
        ("profiles", RunFolder::Profiles),
    ] {
        let dir = out.join(sub);
        let entries = match std::fs::read_dir(&dir) {
            Ok(entries) => entries,
            Err(e) if matches!(e.kind(), ErrorKind::NotFound | ErrorKind::NotADirectory) => {
                continue;
            }
            Err(e) => return Err(io_error(&dir)(e)),
        };
        let mut names = Vec::new();
        for entry in entries {
            let entry = entry.map_err(io_error(&dir))?;
            let is_file = entry.file_type().is_ok_and(|t| t.is_file());
            if let Some(name) = entry.file_name().to_str()
                && is_file
                && is_run_file(kind, name)
                && (!matches!(kind, RunFolder::Profiles) || is_profile(&entry.path()))
            {
                names.push(name.to_string());
            }
        }
        // The first named in a refusal is then the same from run to run.
        names.sort();
        earlier.extend(names.iter().map(|n| dir.join(n)));
    }
    if !earlier.is_empty() && !overwrite {
        return Err(RunError::Options(format!(
            "{} already holds the output of a run ({}); choose another --out or pass --force to replace it",
            out.display(),
            earlier[0].display()
        )));
    }
    Ok(earlier)
}

/// Refuses an `out` the run could not write into, before it settles (which
/// can take minutes): a file is created and removed in `out`, or where
/// `out` does not exist yet, in the nearest folder above it that does.
fn writable(out: &Path) -> Result<(), RunError> {
    // A relative path none of whose folders exists yet is made in the
    // working folder.
    let folder = out
        .ancestors()
        .find(|a| a.is_dir())
        .unwrap_or(Path::new("."));
    let probe = folder.join(format!(".mps-write-test-{}", std::process::id()));
    match std::fs::File::create_new(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(RunError::Options(format!(
            "--out {}: cannot write into {}: {e}",
            out.display(),
            folder.display()
        ))),
    }
}

/// Whether the file at `path` starts as a run's velocity profile does (a
/// user's `survey_2024.csv` has the name of one).
fn is_profile(path: &Path) -> bool {
    use std::io::Read;
    let mut start = [0u8; profiles::FILE_START.len()];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut start))
        .is_ok_and(|()| start == profiles::FILE_START.as_bytes())
}

/// The three folders a run writes into.
#[derive(Clone, Copy)]
enum RunFolder {
    /// `out` itself.
    Top,
    Frames,
    Profiles,
}

/// Whether `name` in `folder` is a name a run writes: `diagnostics.csv`,
/// `run.pvd` and the checkpoint in `out`; `frame_NNNNNN.vtu`,
/// `diverged.vtu` and the explorer's `dump_NNNNNNNN.vtu` in `frames`;
/// `NAME_KKK.csv` in `profiles` (which must also start as a profile does,
/// [`is_profile`]); and anywhere, the temporary
/// `.NAME.tmp.PID.COUNTER` a killed run can leave ([`crate::output::atomic`]).
fn is_run_file(folder: RunFolder, name: &str) -> bool {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let numbered = |prefix: &str, suffix: &str| {
        name.strip_prefix(prefix)
            .and_then(|n| n.strip_suffix(suffix))
            .is_some_and(digits)
    };
    let temporary = name.starts_with('.')
        && name.split(".tmp.").nth(1).is_some_and(|rest| {
            rest.split_once('.')
                .is_some_and(|(pid, count)| digits(pid) && digits(count))
        });
    temporary
        || match folder {
            RunFolder::Top => ["diagnostics.csv", "run.pvd", checkpoint::FILE_NAME].contains(&name),
            RunFolder::Frames => {
                name == "diverged.vtu" || numbered("frame_", ".vtu") || numbered("dump_", ".vtu")
            }
            RunFolder::Profiles => name
                .strip_suffix(".csv")
                .and_then(|n| n.rsplit_once('_'))
                .is_some_and(|(stem, k)| {
                    digits(k)
                        && !stem.is_empty()
                        && stem.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
                }),
        }
}

/// Runs `scene` headless. `progress` is called after every step, the
/// settling's before t = 0 too (negative times, with the step count
/// starting again at 0 when the clock does).
pub fn run(
    scene: &Scene,
    options: &RunOptions,
    progress: &mut dyn FnMut(&Solver),
) -> Result<RunSummary, RunError> {
    run_checkpointed(scene, options, &Checkpointing::default(), progress)
}

fn positive(option: &str, value: Option<f64>) -> Result<(), RunError> {
    match value {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(RunError::Options(format!(
            "{option} must be a positive time in seconds, got {v}"
        ))),
        _ => Ok(()),
    }
}

/// Refuses a scene whose first time step is already shorter than
/// `solver.dt_min`, which the run would report as a divergence at step 0;
/// names the limit that sets it.
pub fn first_step_fits(scene: &Scene, solver: &Solver) -> Result<(), RunError> {
    let dt = solver.next_time_step();
    if dt >= scene.solver.dt_min {
        return Ok(());
    }
    let limit = solver.time_step_limit();
    // The field to change: the fastest region's velocity, the viscosity or
    // the surface tension that sets the step.
    let field = match limit {
        TimeStepLimit::Courant { .. } => scene
            .regions
            .iter()
            .enumerate()
            .filter(|(_, r)| r.velocity.norm() > 0.0)
            .max_by(|a, b| a.1.velocity.norm().total_cmp(&b.1.velocity.norm()))
            .map_or("solver.courant".to_string(), |(k, _)| {
                format!("fluid[{k}].velocity")
            }),
        TimeStepLimit::Capillary => "physics.surface_tension".to_string(),
        TimeStepLimit::Viscous { gas: true } => "gas.viscosity".to_string(),
        TimeStepLimit::Viscous { gas: false } => "liquid.viscosity".to_string(),
        TimeStepLimit::DtMax => "solver.dt_max".to_string(),
    };
    Err(RunError::Scene(scene.error_at(
        &field,
        format!(
            "the first time step, {dt:.3e} s, is shorter than solver.dt_min = {:e} s; it is set \
             by {limit}",
            scene.solver.dt_min
        ),
    )))
}

/// Settles `solver` for the scene's `settle_time`, calling `progress` after
/// every step, unless `stop` is set first: then
/// [`RunError::InterruptedSettling`], with nothing written (a headless run
/// and a live one settle alike).
pub(crate) fn settle_unless_stopped(
    solver: &mut Solver,
    scene: &Scene,
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(&Solver),
) -> Result<(), RunError> {
    let settled = solver.settle_for(scene, &mut |s| {
        progress(s);
        !stop.is_some_and(|s| s.load(Ordering::Relaxed))
    })?;
    if settled {
        Ok(())
    } else {
        Err(RunError::InterruptedSettling { time: solver.time })
    }
}

/// [`run`], writing checkpoints and stopping as `checkpointing` says.
pub fn run_checkpointed(
    scene: &Scene,
    options: &RunOptions,
    checkpointing: &Checkpointing,
    progress: &mut dyn FnMut(&Solver),
) -> Result<RunSummary, RunError> {
    positive("--until", Some(options.until))?;
    positive("--vtk-every", options.vtk_every)?;
    positive("--checkpoint-every", checkpointing.every)?;
    if options.until < scene.solver.dt_min {
        return Err(RunError::Options(format!(
            "--until {:e} s is shorter than the shortest step the scene allows, solver.dt_min = {:e} s",
            options.until, scene.solver.dt_min
        )));
    }
    earlier_output(&options.out, options.overwrite)?;
    let mut solver = Solver::from_scene(scene)?;
    first_step_fits(scene, &solver)?;
    settle_unless_stopped(&mut solver, scene, checkpointing.stop.as_deref(), progress)?;
    prepare_output(&options.out, options.overwrite)?;
    let mut recorder = Recorder::new(scene, &options.out, options.vtk_format);
    let mut schedule = RunProgress {
        until: options.until,
        interval: scene.output.interval,
        next_row: scene.output.interval,
        vtk_every: options.vtk_every,
        next_frame: options.vtk_every,
        vtk_format: options.vtk_format,
        checkpoint_every: checkpointing.every,
        next_checkpoint: checkpointing.every,
        frames: 0,
        csv_rows: 0,
        pvd_entries: 0,
        wall_seconds: 0.0,
    };
    recorder.record_row(&solver)?;
    recorder.record_profiles(&solver)?;
    if options.vtk_every.is_some() {
        recorder.write_numbered_frame(&solver)?;
    }
    let run = Session {
        scene,
        out: &options.out,
        stop: checkpointing.stop.as_deref(),
    };
    run.continue_to_end(&mut solver, &mut recorder, &mut schedule, progress)
}

/// Continues the run whose output folder is `dir` from `dir/checkpoint`, to
/// `until` (default: the end time it was started with), so that its output
/// ends up as that of a run never interrupted.
pub fn resume(
    dir: &Path,
    until: Option<f64>,
    checkpointing: &Checkpointing,
    progress: &mut dyn FnMut(&Solver),
) -> Result<RunSummary, RunError> {
    positive("--until", until)?;
    positive("--checkpoint-every", checkpointing.every)?;
    let path = dir.join(checkpoint::FILE_NAME);
    let restored = checkpoint::load(&path)?;
    let mut solver = restored.solver;
    let mut schedule = restored.progress.ok_or_else(|| RunError::Resume {
        dir: dir.to_path_buf(),
        message: format!(
            "{} was saved outside a headless run and holds no output schedule to continue",
            path.display()
        ),
    })?;
    if let Some(until) = until {
        if until < solver.time {
            return Err(RunError::Options(format!(
                "--until {until} s lies before the checkpoint, taken at t = {} s",
                solver.time
            )));
        }
        schedule.until = until;
    }
    if let Some(every) = checkpointing.every
        && schedule.checkpoint_every != Some(every)
    {
        schedule.checkpoint_every = Some(every);
        schedule.next_checkpoint = Some(solver.time + every);
    }
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).map_err(io_error(&frames))?;
    let mut recorder = Recorder::resume(&restored.scene, dir, &schedule)?;
    recorder.skip_profiles_to(solver.time);
    let run = Session {
        scene: &restored.scene,
        out: dir,
        stop: checkpointing.stop.as_deref(),
    };
    run.continue_to_end(&mut solver, &mut recorder, &mut schedule, progress)
}

/// What stays fixed while a run steps on.
struct Session<'a> {
    scene: &'a Scene,
    out: &'a Path,
    stop: Option<&'a AtomicBool>,
}

impl Session<'_> {
    /// Steps to `schedule.until`, writing rows, frames and checkpoints when
    /// `schedule` says; the same loop serves a fresh run and a resumed one,
    /// which is what makes their output identical.
    fn continue_to_end(
        &self,
        solver: &mut Solver,
        recorder: &mut Recorder,
        schedule: &mut RunProgress,
        progress: &mut dyn FnMut(&Solver),
    ) -> Result<RunSummary, RunError> {
        let end = schedule.until;
        while !reached(end, solver.time) {
            let remaining = end - solver.time;
            if let Err(error) = solver.step_at_most(remaining) {
                recorder.record_row(solver)?;
                let last_frame = recorder.write_frame(solver, "diverged")?;
                return Err(RunError::Diverged { error, last_frame });
            }
            progress(solver);
            recorder.record_profiles(solver)?;
            let done = reached(end, solver.time);
            if reached(schedule.next_row, solver.time) || done {
                recorder.record_row(solver)?;
                advance(&mut schedule.next_row, schedule.interval, solver.time);
            }
            if let (Some(every), Some(at)) = (schedule.vtk_every, schedule.next_frame.as_mut())
                && (reached(*at, solver.time) || done)
            {
                recorder.write_numbered_frame(solver)?;
                advance(at, every, solver.time);
            }
            let mut due = false;
            if let (Some(every), Some(at)) =
                (schedule.checkpoint_every, schedule.next_checkpoint.as_mut())
                && (reached(*at, solver.time) || done)
            {
                advance(at, every, solver.time);
                due = true;
            }
            let stopped = !done && self.stop.is_some_and(|s| s.load(Ordering::Relaxed));
            if due || stopped {
                let path = self.save(solver, recorder, schedule)?;
                if stopped {
                    return Err(RunError::Interrupted {
                        checkpoint: path,
                        time: solver.time,
                        step: solver.step,
                    });
                }
            }
        }
        Ok(RunSummary {
            steps: solver.step,
            time: solver.time,
            wall_seconds: recorder.wall_seconds(),
            frames: recorder.frames(),
            particles: solver.particles.len(),
        })
    }

    fn save(
        &self,
        solver: &Solver,
        recorder: &Recorder,
        schedule: &mut RunProgress,
    ) -> Result<PathBuf, RunError> {
        schedule.frames = recorder.frames() as u64;
        schedule.csv_rows = recorder.csv.rows() as u64;
        schedule.pvd_entries = recorder.pvd.entries().len() as u64;
        schedule.wall_seconds = recorder.wall_seconds();
        let path = self.out.join(checkpoint::FILE_NAME);
        checkpoint::save(&path, solver, self.scene, Some(schedule))?;
        Ok(path)
    }
}

/// Whether `time` has reached the mark `at` (up to rounding: a run that
/// lands on a time by summing steps may fall short of it by an ulp or so).
fn reached(at: f64, time: f64) -> bool {
    time >= at * (1.0 - 1e-12)
}

/// Moves a schedule mark past `time` in steps of `every`, adding exactly as
/// an uninterrupted run would (the mark itself is checkpointed, never
/// recomputed).
///
/// An interval far shorter than the step (down to below the clock's
/// resolution, where adding it would not move the mark at all) puts the
/// mark just past the step at once, so a row, frame or checkpoint is
/// written at every step instead of the loop never ending; no interval a
/// run can honour is that short, so its marks are unchanged.
fn advance(at: &mut f64, every: f64, time: f64) {
    let behind = (time - *at) / every;
    if behind > 1e6 {
        *at = time + every;
    }
    while *at <= time * (1.0 + 1e-12) {
        let next = *at + every;
        if next == *at {
            *at = time + every.max(time * 1e-12);
            break;
        }
        *at = next;
    }
}
