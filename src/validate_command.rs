//! `mps validate`: runs the reference cases, prints a line per run on
//! stderr, writes the report, and fails when a baseline run is outside its
//! case's bound.

use mps::validate::{self, Mode, RunRecord};
use std::io::Write;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

fn say(message: &str) {
    let _ = writeln!(std::io::stderr(), "{message}");
}

fn progress_line(r: &RunRecord) -> String {
    let error = match &r.outcome {
        Ok(m) => format!(
            "error {:.3} % (bound {:.1} %)",
            100.0 * m.error,
            100.0 * r.bound
        ),
        Err(message) => format!("diverged: {message}"),
    };
    format!(
        "validate: {} {} l0 = {:.3} mm: {error}, {}, {:.1} s wall",
        r.case,
        r.variant,
        1e3 * r.l0,
        r.status().name(),
        r.wall_s
    )
}

/// Creates `out` if needed and checks that a file can be written into it.
fn writable_folder(out: &Path) -> Result<(), String> {
    if out.exists() && !out.is_dir() {
        return Err("is a file, not a folder".into());
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create the folder: {e}"))?;
    let probe = out.join(".mps-validate-write-test");
    std::fs::write(&probe, b"").map_err(|e| format!("cannot write into the folder: {e}"))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Exit code 0 when every baseline run is within its bound, 1 otherwise
/// (or when the report cannot be written), 2 when `out` cannot take it.
pub fn run(quick: bool, out: &Path, threads: Option<usize>) -> ExitCode {
    let mode = if quick { Mode::Quick } else { Mode::Full };
    // The report is written at the end, after minutes of runs: a folder it
    // cannot go into is refused first.
    if let Err(why) = writable_folder(out) {
        say(&format!("mps: error: --out {}: {why}", out.display()));
        return ExitCode::from(2);
    }
    let pool = match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
    {
        Ok(p) => p,
        Err(e) => {
            say(&format!("mps: error: cannot start worker threads: {e}"));
            return ExitCode::from(1);
        }
    };
    let start = Instant::now();
    let records = pool.install(|| validate::validate(mode, |r| say(&progress_line(r))));
    if let Err(e) = validate::report::write(out, mode, &records) {
        say(&format!(
            "mps: error: cannot write the report into {}: {e}",
            out.display()
        ));
        return ExitCode::from(1);
    }
    say(&format!(
        "validate: {} runs in {:.1} s; report in {}",
        records.len(),
        start.elapsed().as_secs_f64(),
        out.display()
    ));
    let failures = validate::failures(&records);
    if failures.is_empty() {
        return ExitCode::SUCCESS;
    }
    for r in &failures {
        let what = match &r.outcome {
            Ok(m) => format!(
                "error {:.3} % exceeds its bound {:.1} %",
                100.0 * m.error,
                100.0 * r.bound
            ),
            Err(message) => format!("diverged: {message}"),
        };
        say(&format!(
            "mps: validation failed: {} ({} run, l0 = {:.3} mm): {what}",
            r.case,
            r.variant,
            1e3 * r.l0
        ));
    }
    ExitCode::from(1)
}
