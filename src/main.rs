//! The `mps` command line: a thin layer over the library.
//!
//! Exit codes: 0 success; 1 an I/O or internal error, or `mps validate`
//! found a case outside its bound; 2 bad input (scene
//! file, options, a damaged or foreign checkpoint); 3 the run diverged;
//! 4 interrupted by SIGINT, SIGTERM or SIGHUP after writing a checkpoint
//! (`mps run --resume DIR` continues it), or while the layout settled
//! before t = 0, with nothing written; 130 a second such signal arrived
//! before the checkpoint was written, and the process ended at once.

mod explorer;
mod validate_command;

use clap::{Args, Parser, Subcommand};
use mps::output::vtk::VtkFormat;
use mps::run::{Checkpointing, RunError, RunOptions};
use mps::scene::Scene;
use mps::solver::Solver;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// How often `mps run` prints a progress line when stderr is not a terminal.
const PROGRESS_LINE_EVERY: std::time::Duration = std::time::Duration::from_secs(30);

/// Exit code of a run stopped by a signal once its checkpoint is written.
const EXIT_INTERRUPTED: u8 = 4;
/// Exit code when a second signal ends the process before the checkpoint.
const EXIT_SECOND_SIGNAL: i32 = 130;

#[derive(Parser)]
#[command(
    name = "mps",
    version,
    about = "Two-phase Moving Particle Semi-implicit solver for 2D free-surface flow",
    long_about = "Two-phase Moving Particle Semi-implicit solver for 2D free-surface flow.\n\n\
        Without a subcommand, `mps [CASE]` opens the terminal explorer on CASE \
        (default: cases/breaking_wave.toml, the seed's plunging breaker).",
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    explore: ExploreArgs,
}

/// `mps [CASE]`: the terminal explorer.
#[derive(Args)]
struct ExploreArgs {
    /// Scene file (TOML) to explore [default: cases/breaking_wave.toml].
    #[arg(conflicts_with = "load")]
    case: Option<PathBuf>,
    /// Open a checkpoint instead of a scene (DIR/checkpoint of `mps run`, or
    /// one saved with `w`); the default output folder is then
    /// out/<scene file stem>-explore.
    #[arg(long, value_name = "CHECKPOINT")]
    load: Option<PathBuf>,
    /// Output folder for diagnostics and frames; default: out/<scene file stem>.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads of the solver (1 to 1024); default: one per core.
    #[arg(long, value_parser = threads_parser(), allow_negative_numbers = true)]
    threads: Option<u16>,
    /// Replace the output of an earlier run in the output folder.
    #[arg(long)]
    force: bool,
    /// Start paused (space starts the run).
    #[arg(long)]
    paused: bool,
}

/// `--threads`: at least one, and no more than a pool can sensibly start
/// (100,000 asked for took a minute creating threads and never ran).
fn threads_parser() -> clap::builder::RangedI64ValueParser<u16> {
    clap::value_parser!(u16).range(1..=1024)
}

/// The scene the explorer opens without a CASE argument.
const DEFAULT_SCENE: &str = "cases/breaking_wave.toml";

/// [`DEFAULT_SCENE`] as it was when mps was built, for a folder without it.
const DEFAULT_SCENE_TEXT: &str = include_str!("../cases/breaking_wave.toml");

#[derive(Subcommand)]
enum Command {
    /// Run a scene headless, writing diagnostics and VTK frames.
    ///
    /// SIGINT (Ctrl-C), SIGTERM or SIGHUP stop the run after the current
    /// step with a checkpoint in the output folder (exit code 4); resume it
    /// with `mps run --resume DIR`.
    #[command(
        override_usage = "mps run [OPTIONS] <CASE>\n       mps run --resume <DIR> [--until <UNTIL>] [--threads <THREADS>] [--checkpoint-every <DT>]"
    )]
    Run {
        /// Scene file (TOML); not with --resume.
        #[arg(required_unless_present = "resume")]
        case: Option<PathBuf>,
        /// Simulated end time [s]; default: the scene's output.end_time.
        #[arg(long, allow_negative_numbers = true)]
        until: Option<f64>,
        /// Output folder; default: out/<scene file stem>.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Interval between VTK frames [s]; default: the scene's output.vtk_interval.
        #[arg(long, allow_negative_numbers = true)]
        vtk_every: Option<f64>,
        /// Write VTK frames as ASCII instead of base64 binary.
        #[arg(long)]
        vtk_ascii: bool,
        /// Worker threads (1 to 1024); default: one per core.
        #[arg(long, value_parser = threads_parser(), allow_negative_numbers = true)]
        threads: Option<u16>,
        /// Replace the output of an earlier run in the output folder.
        #[arg(long)]
        force: bool,
        /// Also write a checkpoint (DIR/checkpoint) every DT seconds of
        /// simulated time; default: only when interrupted (on --resume: keep
        /// the interval the run was started with).
        #[arg(long, value_name = "DT", allow_negative_numbers = true)]
        checkpoint_every: Option<f64>,
        /// Continue the run in DIR from DIR/checkpoint, appending to its
        /// output as if it had never stopped; --until may extend it.
        #[arg(
            long,
            value_name = "DIR",
            conflicts_with_all = ["case", "out", "vtk_every", "vtk_ascii", "force"]
        )]
        resume: Option<PathBuf>,
    },
    /// Validate a scene and print its summary without running it.
    Check {
        /// Scene file (TOML).
        case: PathBuf,
    },
    /// Run every reference case at several resolutions and solver settings
    /// and write the validation report.
    ///
    /// Writes report.md, report.csv and error_vs_time.svg into the output
    /// folder; prints a line per run on stderr. Exit code 1 when a baseline
    /// run exceeds its case's bound or diverges.
    Validate {
        /// Coarse resolutions and short windows (under 3 minutes on two cores).
        #[arg(long)]
        quick: bool,
        /// Output folder of the report.
        #[arg(long, default_value = "out/validate")]
        out: PathBuf,
        /// Worker threads (1 to 1024); default: one per core.
        #[arg(long, value_parser = threads_parser(), allow_negative_numbers = true)]
        threads: Option<u16>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let Some(command) = cli.command else {
        return explore(cli.explore);
    };
    match command {
        Command::Check { case } => check(&case),
        Command::Validate {
            quick,
            out,
            threads,
        } => validate_command::run(quick, &out, threads.map(usize::from)),
        Command::Run {
            case,
            until,
            out,
            vtk_every,
            vtk_ascii,
            threads,
            force,
            checkpoint_every,
            resume,
        } => {
            if let Some(dir) = resume {
                let job = Job::Resume { dir, until };
                return run(job, checkpoint_every, threads.map(usize::from));
            }
            let case = case.expect("clap requires a case without --resume");
            let scene = match Scene::load(&case) {
                Ok(s) => s,
                Err(e) => return fail(2, &e.to_string()),
            };
            let stem = case.file_stem().map(|s| s.to_string_lossy().into_owned());
            let options = RunOptions {
                until: until.unwrap_or(scene.output.end_time),
                out: out
                    .unwrap_or_else(|| Path::new("out").join(stem.unwrap_or_else(|| "run".into()))),
                vtk_every: vtk_every.or(scene.output.vtk_interval),
                vtk_format: if vtk_ascii {
                    VtkFormat::Ascii
                } else {
                    VtkFormat::Binary
                },
                overwrite: force,
            };
            if options.until.is_finite() && options.until > 0.0 {
                warn_profiles_after(&scene, options.until);
            }
            let scene = Box::new(scene);
            run(
                Job::Fresh { scene, options },
                checkpoint_every,
                threads.map(usize::from),
            )
        }
    }
}

fn fail(code: u8, message: &str) -> ExitCode {
    say(&format!("mps: error: {message}"));
    ExitCode::from(code)
}

/// Prints to stderr, ignoring failure: after SIGHUP the terminal may be gone,
/// and a lost message must not turn a clean stop into a panic.
fn say(message: &str) {
    let _ = writeln!(std::io::stderr(), "{message}");
}

/// How often the settling before the explorer opens says how far it got.
const SETTLING_LINE_EVERY: std::time::Duration = std::time::Duration::from_secs(3);

/// The settling runs before the first step; its progress reads t < 0.
fn announce_settling(scene: &Scene) {
    if scene.settle.time > 0.0 {
        say(&format!(
            "mps: settling the layout for {} s before t = 0 (particles.settle_time)",
            scene.settle.time
        ));
    }
}

/// Says which profile times the run will not reach (they are valid in the
/// scene, since `--until` may run past its end time, but give no file).
fn warn_profiles_after(scene: &Scene, until: f64) {
    for profile in &scene.profiles {
        let late: Vec<String> = profile
            .times
            .iter()
            .filter(|&&t| t > until)
            .map(|t| format!("{t} s"))
            .collect();
        if !late.is_empty() {
            say(&format!(
                "mps: warning: profile {}: {} after the run's end, {until} s; no file for {}",
                profile.name,
                late.join(", "),
                if late.len() == 1 { "it" } else { "them" }
            ));
        }
    }
}

/// What `mps run` was asked to do.
enum Job {
    Fresh {
        scene: Box<Scene>,
        options: RunOptions,
    },
    Resume {
        dir: PathBuf,
        until: Option<f64>,
    },
}

impl Job {
    fn out(&self) -> &Path {
        match self {
            Job::Fresh { options, .. } => &options.out,
            Job::Resume { dir, .. } => dir,
        }
    }
}

/// Sets the returned flag on SIGINT, SIGTERM and SIGHUP; a second signal
/// while the flag is set ends the process at once.
fn stop_on_signals() -> std::io::Result<Arc<AtomicBool>> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM, SIGHUP] {
        // Registered first, so that it sees the flag as the earlier signal left it.
        signal_hook::flag::register_conditional_shutdown(
            signal,
            EXIT_SECOND_SIGNAL,
            Arc::clone(&stop),
        )?;
        signal_hook::flag::register(signal, Arc::clone(&stop))?;
    }
    Ok(stop)
}

fn check(case: &Path) -> ExitCode {
    let scene = match Scene::load(case) {
        Ok(s) => s,
        Err(e) => return fail(2, &e.to_string()),
    };
    let solver = match Solver::from_scene(&scene) {
        Ok(s) => s,
        Err(e) => return fail(2, &e.to_string()),
    };
    if let Err(e) = mps::run::first_step_fits(&scene, &solver) {
        return fail(2, &e.to_string());
    }
    let p = &solver.particles;
    let k = &solver.kernels;
    // Written to a buffer first: a closed pipe (`mps check … | head`) must
    // not panic the print.
    let mut out: Vec<u8> = Vec::new();
    let _ = writeln!(out, "scene      {} ({})", scene.name, case.display());
    let _ = writeln!(out, "spacing    l0 = {} m", scene.spacing);
    let _ = writeln!(
        out,
        "domain     [{}, {}] x [{}, {}] m",
        scene.domain.min.x, scene.domain.max.x, scene.domain.min.y, scene.domain.max.y
    );
    let _ = writeln!(out, "particles  {} in all", p.len());
    for kind in [
        mps::particles::Kind::Liquid,
        mps::particles::Kind::Gas,
        mps::particles::Kind::Wall,
        mps::particles::Kind::Dummy,
    ] {
        let _ = writeln!(out, "  {:<8} {}", kind.name(), p.count(kind));
    }
    for o in scene.thinned_outlines() {
        let _ = writeln!(
            out,
            "outline    {}: {} points given, laid out along {} (the others lie within {} m, \
             {:.3} l0, of the line through their neighbours)",
            o.field,
            o.given,
            o.kept,
            o.tolerance,
            o.tolerance / scene.spacing
        );
    }
    let _ = writeln!(
        out,
        "kernel     re = {} l0: n0 = {:.6}, N0 = {};  re = {} l0: n0 = {:.6}, lambda = {:.6} l0^2",
        scene.solver.re_density,
        k.density.n0,
        k.density.count0,
        scene.solver.re_laplacian,
        k.laplacian.n0,
        k.laplacian.lambda / (scene.spacing * scene.spacing)
    );
    if scene.settle.time > 0.0 {
        let _ = writeln!(
            out,
            "settling   {} s before t = 0, relaxation {} s (not run by check)",
            seconds(scene.settle.time),
            seconds(scene.settle.relaxation)
        );
    }
    let _ = writeln!(out, "first dt   {:.3e} s", solver.next_time_step());
    let _ = writeln!(
        out,
        "end time   {} s, diagnostics every {} s",
        seconds(scene.output.end_time),
        seconds(scene.output.interval)
    );
    let _ = writeln!(out, "probes     {}", scene.probes.len());
    let _ = std::io::stdout().write_all(&out);
    ExitCode::SUCCESS
}

/// A time as given, in exponent form far from seconds (below 1e-4 s or from
/// 1e6 s on), so that none prints as hundreds of digits.
fn seconds(t: f64) -> String {
    if t != 0.0 && !(1e-4..1e6).contains(&t.abs()) {
        format!("{t:e}")
    } else {
        format!("{t}")
    }
}

fn run(job: Job, checkpoint_every: Option<f64>, threads: Option<usize>) -> ExitCode {
    let stop = match stop_on_signals() {
        Ok(stop) => stop,
        Err(e) => return fail(1, &format!("cannot install signal handlers: {e}")),
    };
    let checkpointing = Checkpointing {
        every: checkpoint_every,
        stop: Some(stop),
    };
    let pool = match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
    {
        Ok(p) => p,
        Err(e) => return fail(1, &format!("cannot start worker threads: {e}")),
    };
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(1000);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] t = {msg} (eta {eta})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar
    });
    // On resume without --until the end time is in the checkpoint, which the
    // library reads: the bar then shows the time reached without a fraction.
    let until = match &job {
        Job::Fresh { options, .. } => Some(options.until),
        Job::Resume { until, .. } => *until,
    };
    // Without a terminal (nohup, a batch queue) a plain line now and then.
    let started = std::time::Instant::now();
    let mut last_line = started;
    let mut progress = |s: &Solver| {
        if bar.is_none() && last_line.elapsed() >= PROGRESS_LINE_EVERY {
            last_line = std::time::Instant::now();
            let of = until.map_or(String::new(), |end| format!(" of {end} s"));
            let settling = if s.time < 0.0 { " (settling)" } else { "" };
            say(&format!(
                "mps: t = {:.4} s{of}{settling}, step {}, {:.0} s wall",
                s.time,
                s.step,
                started.elapsed().as_secs_f64()
            ));
        }
        if let Some(bar) = &bar
            && s.step.is_multiple_of(10)
        {
            match until {
                Some(end) => {
                    bar.set_position((1000.0 * s.time / end) as u64);
                    bar.set_message(format!("{:.4} / {end} s, step {}", s.time, s.step));
                }
                None => bar.set_message(format!("{:.4} s, step {}", s.time, s.step)),
            }
        }
    };
    if let Job::Fresh { scene, .. } = &job {
        announce_settling(scene);
    }
    let result = pool.install(|| match &job {
        Job::Fresh { scene, options } => {
            mps::run::run_checkpointed(scene, options, &checkpointing, &mut progress)
        }
        Job::Resume { dir, until } => mps::run::resume(dir, *until, &checkpointing, &mut progress),
    });
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    match result {
        Ok(summary) => {
            // The run's wall time counts from t = 0 (and over the sessions
            // before a resume), as the CSV's wall_s does; this process also
            // laid out the scene and settled it, which the progress lines
            // count.
            let process = started.elapsed().as_secs_f64();
            let this_process = match &job {
                Job::Fresh { .. } => {
                    format!("{process:.1} s in all with the layout and any settling")
                }
                Job::Resume { .. } => format!("{process:.1} s in this session"),
            };
            say(&format!(
                "mps: done: t = {:.4} s in {} steps, {:.1} s wall from t = 0 ({:.3e} particle-steps/s; {this_process}), {} frames in {}",
                summary.time,
                summary.steps,
                summary.wall_seconds,
                summary.particles as f64 * summary.steps as f64 / summary.wall_seconds.max(1e-9),
                summary.frames,
                job.out().display()
            ));
            ExitCode::SUCCESS
        }
        Err(e @ RunError::InterruptedSettling { .. }) => {
            say(&format!("mps: {e}"));
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Err(e @ RunError::Interrupted { .. }) => {
            say(&format!(
                "mps: {e}; resume with: mps run --resume {}",
                job.out().display()
            ));
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Err(RunError::Checkpoint(e)) => fail(if e.is_bad_input() { 2 } else { 1 }, &e.to_string()),
        Err(e @ (RunError::Scene(_) | RunError::Options(_) | RunError::Resume { .. })) => {
            fail(2, &e.to_string())
        }
        Err(e @ RunError::Diverged { .. }) => fail(3, &e.to_string()),
        Err(e @ RunError::Io { .. }) => fail(1, &e.to_string()),
    }
}

/// Opens the explorer. Everything that can be wrong with the input is
/// reported before the terminal is touched.
fn explore(args: ExploreArgs) -> ExitCode {
    // From the start, so that a signal during the layout or the settling
    // ends it cleanly too (exit 4, nothing written).
    let stop = match stop_on_signals() {
        Ok(stop) => stop,
        Err(e) => return fail(1, &format!("cannot install signal handlers: {e}")),
    };
    // Everything that can be wrong with the input is reported before the
    // terminal is touched.
    let (scene, restored) = match &args.load {
        Some(path) => match mps::checkpoint::load(path) {
            Ok(restored) => (restored.scene.clone(), Some(restored)),
            Err(e) => return fail(2, &e.to_string()),
        },
        None => {
            let loaded = match &args.case {
                Some(case) => Scene::load(case),
                None if Path::new(DEFAULT_SCENE).is_file() => Scene::load(Path::new(DEFAULT_SCENE)),
                // Away from the repository (an installed binary), the copy
                // built into it: the default scene opens from any folder.
                None => {
                    say(&format!(
                        "mps: no {DEFAULT_SCENE} here; opening the copy built into mps"
                    ));
                    Scene::parse(DEFAULT_SCENE_TEXT, Path::new(DEFAULT_SCENE))
                }
            };
            match loaded {
                Ok(s) => (s, None),
                Err(e) => return fail(2, &e.to_string()),
            }
        }
    };
    // Before the terminal check, so that it is reported even without one;
    // the layout is cheap to build twice (40 ms for the breaking wave).
    if restored.is_none() {
        let first = Solver::from_scene(&scene)
            .map_err(RunError::from)
            .and_then(|solver| mps::run::first_step_fits(&scene, &solver));
        if let Err(e) = first {
            return fail(2, &e.to_string());
        }
    }
    if !(std::io::stdout().is_terminal() && std::io::stdin().is_terminal()) {
        return fail(
            2,
            "the explorer needs a terminal; use `mps run CASE` for a headless run",
        );
    }
    let stem = scene
        .source
        .file_stem()
        .map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned());
    let default_out = match restored {
        Some(_) => format!("{stem}-explore"),
        None => stem,
    };
    let options = mps::live::LiveOptions {
        out: args
            .out
            .unwrap_or_else(|| Path::new("out").join(default_out)),
        overwrite: args.force,
        threads: args.threads.map(usize::from),
        vtk_format: VtkFormat::Binary,
        start_paused: args.paused,
        stop: Some(Arc::clone(&stop)),
    };
    let started = match restored {
        Some(restored) => mps::live::LiveRun::start_restored(restored, &options),
        None => {
            announce_settling(&scene);
            // The terminal is not taken yet: a line now and then says how
            // far the settling has got.
            let started = std::time::Instant::now();
            let mut last_line = started;
            mps::live::LiveRun::start_settling(&scene, &options, &mut |s| {
                if last_line.elapsed() >= SETTLING_LINE_EVERY {
                    last_line = std::time::Instant::now();
                    say(&format!(
                        "mps: settling, t = {:.4} s (from -{} s to 0), {:.0} s wall",
                        s.time,
                        scene.settle.time,
                        started.elapsed().as_secs_f64()
                    ));
                }
            })
        }
    };
    let out = options.out.clone();
    let live = match started {
        Ok(live) => live,
        Err(e @ RunError::InterruptedSettling { .. }) => {
            say(&format!("mps: {e}"));
            return ExitCode::from(EXIT_INTERRUPTED);
        }
        Err(e @ RunError::Io { .. }) => return fail(1, &e.to_string()),
        Err(e) => return fail(2, &e.to_string()),
    };
    match explorer::run(live, &stop) {
        Ok(explorer::Ending::Quit(None)) => ExitCode::SUCCESS,
        Ok(explorer::Ending::Quit(Some(why))) => fail(3, &format!("the run failed: {why}")),
        Ok(explorer::Ending::Interrupted(Ok(saved))) => {
            say(&format!(
                "mps: interrupted; {saved}; open it again with: mps --load {}",
                out.join(mps::checkpoint::FILE_NAME).display()
            ));
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Ok(explorer::Ending::Interrupted(Err(why))) => fail(
            1,
            &format!("interrupted, and the checkpoint not written: {why}"),
        ),
        Err(e) => fail(1, &format!("terminal: {e}")),
    }
}
