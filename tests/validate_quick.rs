//! `mps validate --quick` end to end: one CSV row per planned run with a
//! finite error unless it diverged, a status that agrees with the error and
//! the bound, the Markdown report and a chart with one marker per run, and
//! an exit status that is 0 exactly when every case's finest baseline run is
//! within its bound (otherwise 1, naming each failing case). The time it
//! takes is printed, not asserted (speed belongs to benchmarks); the README
//! quotes it.

use mps::validate::cases::CASES;
use mps::validate::{Mode, plan_of};
use std::process::Command;
use std::time::Instant;

/// Splits one CSV line into fields, honouring double quotes.
fn fields(line: &str) -> Vec<String> {
    let (mut out, mut field, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut field)),
            _ => field.push(c),
        }
    }
    out.push(field);
    out
}

#[test]
fn validate_quick_writes_a_consistent_report_and_exit_status() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("validate");
    let start = Instant::now();
    let result = Command::new(env!("CARGO_BIN_EXE_mps"))
        .args(["validate", "--quick", "--out", out.to_str().unwrap()])
        .output()
        .expect("the mps binary runs");
    let elapsed = start.elapsed();
    let stderr = String::from_utf8_lossy(&result.stderr);
    println!("{stderr}\nmps validate --quick took {elapsed:.1?}");

    let planned: usize = CASES.iter().map(|c| plan_of(c, Mode::Quick).len()).sum();
    let csv = std::fs::read_to_string(out.join("report.csv")).expect("report.csv written");
    let mut lines = csv.lines();
    let header = fields(lines.next().expect("a header"));
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<Vec<String>> = lines.map(fields).collect();
    assert_eq!(rows.len(), planned, "one row per run");
    assert_eq!(
        stderr
            .lines()
            .filter(|l| l.starts_with("validate: ") && l.contains(" l0 = "))
            .count(),
        planned,
        "one progress line per run"
    );
    let (case, variant, l0, error, bound, status) = (
        column("case"),
        column("variant"),
        column("l0_m"),
        column("error"),
        column("bound"),
        column("status"),
    );
    // The finest baseline row of each case decides.
    let mut finest: Vec<(String, f64, bool)> = Vec::new();
    for row in &rows {
        assert_eq!(row.len(), header.len(), "row {row:?}");
        let bound: f64 = row[bound].parse().unwrap();
        match row[status].as_str() {
            "diverged" => assert!(row[error].is_empty(), "a diverged run has no error"),
            s @ ("pass" | "fail") => {
                let e: f64 = row[error].parse().unwrap();
                assert!(e.is_finite() && e >= 0.0, "error {e} in {row:?}");
                assert_eq!(s == "pass", e <= bound, "status against error in {row:?}");
            }
            other => panic!("unknown status {other}"),
        }
        if row[variant] == "baseline" {
            let h: f64 = row[l0].parse().unwrap();
            let pass = row[status] == "pass";
            match finest.iter_mut().find(|f| f.0 == row[case]) {
                Some(f) if h < f.1 => *f = (row[case].clone(), h, pass),
                Some(_) => {}
                None => finest.push((row[case].clone(), h, pass)),
            }
        }
    }
    assert_eq!(finest.len(), CASES.len(), "every case has a baseline run");
    let failing: Vec<&str> = finest
        .iter()
        .filter(|f| !f.2)
        .map(|f| f.0.as_str())
        .collect();
    let code = result.status.code();
    if failing.is_empty() {
        assert_eq!(code, Some(0), "every case within its bound: exit 0");
    } else {
        assert_eq!(code, Some(1), "cases {failing:?} out of bound: exit 1");
        for name in &failing {
            assert!(
                stderr.contains(&format!("validation failed: {name} (baseline run")),
                "the message names {name}"
            );
        }
    }

    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md written");
    for c in &CASES {
        assert!(
            md.contains(&format!("\n## {}\n", c.name)),
            "a section for {}",
            c.name
        );
    }
    assert!(md.contains("## Time per stage") && md.contains("liquid solve"));
    let svg = std::fs::read_to_string(out.join("error_vs_time.svg")).expect("chart written");
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(
        svg.matches("class=\"run").count(),
        planned,
        "one marker per run"
    );
    assert!(svg.contains("class=\"pareto\""), "a Pareto front is drawn");
}

#[test]
fn validate_refuses_bad_arguments_with_exit_code_2() {
    // A report folder that cannot be written is refused before the runs
    // (found only at the end, minutes later, it was an exit code 1).
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a_file");
    std::fs::write(&file, "").unwrap();
    let file = file.to_str().unwrap();
    for args in [
        &["validate", "--threads", "0"][..],
        &["validate", "--threads", "1025"][..],
        &["validate", "--fast"][..],
        &["validate", "--quick", "--out", file][..],
    ] {
        let result = Command::new(env!("CARGO_BIN_EXE_mps"))
            .args(args)
            .output()
            .expect("the mps binary runs");
        assert_eq!(result.status.code(), Some(2), "{args:?}");
        assert!(!String::from_utf8_lossy(&result.stderr).is_empty());
    }
}
