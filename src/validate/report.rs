//! `report.csv`, `report.md` and `error_vs_time.svg`, each written
//! atomically (temporary file, then rename).

use super::analysis::convergence_order;
use super::cases::CASES;
use super::{Mode, RunRecord, Status, VARIANTS, svg};
use crate::output::atomic::write_atomically;
use std::fmt::Write as _;
use std::io;
use std::path::Path;

/// The CSV header; one row per run follows.
pub const CSV_HEADER: &str = "case,variant,l0_m,particles,steps,wall_s,particle_steps_per_s,\
error,signed_error,bound,status,neighbours_s,explicit_s,density_s,assembly_s,solve_s,\
gas_stage_s,pressure_stages_s,correction_s,detail";

/// Writes the three files into `dir` (created if missing).
pub fn write(dir: &Path, mode: Mode, records: &[RunRecord]) -> io::Result<()> {
    std::fs::create_dir_all(dir)?;
    write_atomically(&dir.join("report.csv"), |out| {
        out.write_all(csv(records).as_bytes())
    })?;
    write_atomically(&dir.join("report.md"), |out| {
        out.write_all(markdown(mode, records).as_bytes())
    })?;
    write_atomically(&dir.join("error_vs_time.svg"), |out| {
        out.write_all(svg::chart(records).as_bytes())
    })
}

fn quoted(text: &str) -> String {
    format!("\"{}\"", text.replace('"', "\"\""))
}

/// The CSV text: SI units, errors as fractions, empty error when diverged.
pub fn csv(records: &[RunRecord]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for r in records {
        let (error, signed, detail) = match &r.outcome {
            Ok(m) => (
                format!("{:e}", m.error),
                format!("{:e}", m.signed),
                m.detail.clone(),
            ),
            Err(message) => (String::new(), String::new(), message.clone()),
        };
        let t = &r.times;
        let _ = writeln!(
            out,
            "{},{},{:e},{},{},{:.3},{:.4e},{error},{signed},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{}",
            r.case,
            r.variant,
            r.l0,
            r.particles,
            r.steps,
            r.wall_s,
            r.particle_steps_per_s(),
            r.bound,
            r.status().name(),
            t.neighbours.as_secs_f64(),
            t.explicit.as_secs_f64(),
            t.density.as_secs_f64(),
            t.assembly.as_secs_f64(),
            t.solve.as_secs_f64(),
            t.gas_stage.as_secs_f64(),
            t.pressure_stages.as_secs_f64(),
            t.correction.as_secs_f64(),
            quoted(&detail)
        );
    }
    out
}

fn percent(x: f64) -> String {
    if x.is_finite() {
        format!("{:.2} %", 100.0 * x)
    } else {
        "NaN".into()
    }
}

fn mm(l0: f64) -> String {
    format!("{:.3}", 1e3 * l0)
}

/// What the baseline runs of one case say about convergence, in words
/// built from their numbers (coarsest spacing first).
pub fn convergence_note(baseline: &[&RunRecord]) -> String {
    let measured: Vec<(f64, f64, f64)> = baseline
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok().map(|m| (r.l0, m.error, m.signed)))
        .filter(|(_, e, _)| e.is_finite())
        .collect();
    let diverged: Vec<String> = baseline
        .iter()
        .filter(|r| r.status() == Status::Diverged)
        .map(|r| format!("l0 = {} mm", mm(r.l0)))
        .collect();
    let mut note = String::new();
    let details: Vec<String> = baseline
        .iter()
        .filter_map(|r| {
            let m = r.outcome.as_ref().ok()?;
            Some(format!("{} mm: {}", mm(r.l0), m.detail))
        })
        .collect();
    if !details.is_empty() {
        let _ = write!(note, "Measured (baseline): {}. ", details.join("; "));
    }
    if !diverged.is_empty() {
        let _ = write!(note, "Diverged at {}. ", diverged.join(", "));
    }
    let order = convergence_order(&measured.iter().map(|m| (m.0, m.1)).collect::<Vec<_>>());
    let Some(order) = order else {
        let _ = write!(
            note,
            "Too few measured spacings ({}) to fit an order of convergence.",
            measured.len()
        );
        return note;
    };
    let trail = measured
        .iter()
        .map(|(h, e, _)| format!("{} at {} mm", percent(*e), mm(*h)))
        .collect::<Vec<_>>()
        .join(", ");
    let (coarse, fine) = (measured[0], measured[measured.len() - 1]);
    if order > 0.0 && fine.1 < coarse.1 {
        let _ = write!(
            note,
            "The error falls with resolution ({trail}): observed order {order:.2}."
        );
        return note;
    }
    let _ = write!(
        note,
        "The error does **not** fall with resolution ({trail}; fitted order {order:.2})."
    );
    let above = measured.iter().all(|m| m.2 > 0.0);
    let below = measured.iter().all(|m| m.2 < 0.0);
    let signed = measured
        .iter()
        .map(|m| format!("{:+.2} %", 100.0 * m.2))
        .collect::<Vec<_>>()
        .join(", ");
    if above || below {
        let _ = write!(
            note,
            " The measurement stays {} the reference at every spacing (signed deviation {signed}) \
             and the gap {} under refinement: a bias that a finer lattice does not remove, \
             not a discretisation error that shrinks with l0.",
            if above { "above" } else { "below" },
            if fine.1 > 1.1 * coarse.1 {
                "grows"
            } else {
                "does not shrink"
            }
        );
    } else {
        let _ = write!(
            note,
            " The signed deviation changes sign between spacings ({signed}): the error is at \
             the level of the run-to-run scatter of the measurement, which refinement does \
             not reduce in this range."
        );
    }
    note
}

/// The Markdown report: the summary, a table per case with its
/// convergence, and the per-stage timings.
pub fn markdown(mode: Mode, records: &[RunRecord]) -> String {
    let mut out = String::new();
    let total: f64 = records.iter().map(|r| r.wall_s).sum();
    let _ = writeln!(out, "# Validation report\n");
    let _ = writeln!(
        out,
        "Mode: {} ({} runs, {:.0} s of run wall time). Errors are relative (|measured − reference| / reference); \
         a run passes when its error is within the case's bound, and a case passes when its finest baseline run does (`mps validate` exits with 1 otherwise).\n",
        match mode {
            Mode::Quick => "`--quick`",
            Mode::Full => "full",
        },
        records.len(),
        total
    );
    let _ = writeln!(out, "| variant | settings |\n|---|---|");
    for v in &VARIANTS {
        let _ = writeln!(out, "| `{}` | {} |", v.name, v.description);
    }
    let _ = writeln!(
        out,
        "\n## Summary (baseline)\n\n| case | error measured | bound | l0 [mm] | error | order | runs within bound | case (finest run) |\n|---|---|---|---|---|---|---|---|"
    );
    for case in &CASES {
        let baseline: Vec<&RunRecord> = records
            .iter()
            .filter(|r| r.case == case.name && r.is_baseline())
            .collect();
        if baseline.is_empty() {
            continue;
        }
        let spacings = baseline
            .iter()
            .map(|r| mm(r.l0))
            .collect::<Vec<_>>()
            .join(", ");
        let errors = baseline
            .iter()
            .map(|r| r.error().map_or("diverged".into(), percent))
            .collect::<Vec<_>>()
            .join(", ");
        let order = convergence_order(
            &baseline
                .iter()
                .filter_map(|r| r.error().map(|e| (r.l0, e)))
                .collect::<Vec<_>>(),
        )
        .map_or("–".into(), |p| format!("{p:.2}"));
        let passed = baseline
            .iter()
            .filter(|r| r.status() == Status::Pass)
            .count();
        let finest = baseline
            .iter()
            .min_by(|a, b| a.l0.total_cmp(&b.l0))
            .expect("not empty");
        let _ = writeln!(
            out,
            "| {} | {} | {} | {spacings} | {errors} | {order} | {passed}/{} | **{}** |",
            case.name,
            case.error,
            percent(case.bound),
            baseline.len(),
            finest.status().name()
        );
    }
    for case in &CASES {
        let runs: Vec<&RunRecord> = records.iter().filter(|r| r.case == case.name).collect();
        if runs.is_empty() {
            continue;
        }
        let _ = writeln!(
            out,
            "\n## {}\n\nError: {}; bound {}.\n\n| variant | l0 [mm] | particles | steps | wall [s] | particle-steps/s | error | status | measured |\n|---|---|---|---|---|---|---|---|---|",
            case.name,
            case.error,
            percent(case.bound)
        );
        for r in &runs {
            let (error, detail) = match &r.outcome {
                Ok(m) => (percent(m.error), m.detail.clone()),
                Err(message) => ("–".into(), message.clone()),
            };
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {:.1} | {:.3e} | {error} | {} | {} |",
                r.variant,
                mm(r.l0),
                r.particles,
                r.steps,
                r.wall_s,
                r.particle_steps_per_s(),
                r.status().name(),
                detail.replace('|', "/")
            );
        }
        let baseline: Vec<&RunRecord> = runs.iter().copied().filter(|r| r.is_baseline()).collect();
        let _ = writeln!(out, "\n{}", convergence_note(&baseline));
        if !case.known.is_empty() {
            let _ = writeln!(out, "\n{}", case.known);
        }
    }
    let _ = writeln!(
        out,
        "\n## Time per stage\n\nWall time of each pass of the step summed over the run [s] (share of the step's total). \
         The pressure stages are the liquid stage (assembly and liquid solve) and the gas stage together: on two or more \
         threads the two run at once, so the three columns after it can add up to more than it.\n\n\
         | case | variant | l0 [mm] | neighbours | explicit | density | pressure stages | assembly | liquid solve | gas stage | correction | CG iterations/step |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in records {
        let t = &r.times;
        let total = t.total().as_secs_f64().max(f64::MIN_POSITIVE);
        let cell = |d: std::time::Duration| {
            let s = d.as_secs_f64();
            format!("{s:.2} ({:.0} %)", 100.0 * s / total)
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} |",
            r.case,
            r.variant,
            mm(r.l0),
            cell(t.neighbours),
            cell(t.explicit),
            cell(t.density),
            cell(t.pressure_stages),
            cell(t.assembly),
            cell(t.solve),
            cell(t.gas_stage),
            cell(t.correction),
            t.cg_iterations as f64 / t.steps.max(1) as f64
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::StageTimes;
    use crate::validate::cases::Measurement;

    fn run(l0: f64, signed: Option<f64>) -> RunRecord {
        RunRecord {
            case: "c",
            variant: "baseline",
            l0,
            particles: 100,
            steps: 10,
            wall_s: 1.0,
            bound: 0.08,
            outcome: signed
                .map(|s| Measurement {
                    error: s.abs(),
                    signed: s,
                    detail: format!("dev {s}"),
                })
                .ok_or_else(|| "left the domain".to_string()),
            times: StageTimes::default(),
        }
    }

    #[test]
    fn a_falling_error_is_called_converging_with_its_order() {
        let runs = [run(0.008, Some(0.04)), run(0.004, Some(-0.01))];
        let note = convergence_note(&runs.iter().collect::<Vec<_>>());
        assert!(note.contains("falls with resolution"), "{note}");
        assert!(note.contains("order 2.00"), "{note}");
    }

    #[test]
    fn a_growing_one_sided_error_is_called_a_bias_and_divergences_are_named() {
        let runs = [
            run(0.008, Some(0.05)),
            run(0.006, Some(0.07)),
            run(0.004, Some(0.1)),
            run(0.002, None),
        ];
        let note = convergence_note(&runs.iter().collect::<Vec<_>>());
        assert!(note.contains("does **not** fall"), "{note}");
        assert!(note.contains("above the reference"), "{note}");
        assert!(note.contains("grows"), "{note}");
        assert!(note.contains("Diverged at l0 = 2.000 mm"), "{note}");
        let csv = csv(&runs);
        assert_eq!(csv.lines().count(), 5);
        assert!(csv.lines().last().unwrap().contains(",,,0.08,diverged,"));
    }
}
