//! Every way a scene can be wrong is rejected with the file, line and field.
//!
//! One fixture per error kind lives in `tests/fixtures/bad/`; its first line
//! states what the rejection must say: `# expect: line=N field=F` (an empty
//! field for TOML syntax errors). Part (a) checks the library
//! (`Scene::load`), part (b) the binary (`mps run` / `mps check` exit with
//! code 2, print the error on stderr and write nothing).

use mps::scene::Scene;
use std::path::{Path, PathBuf};
use std::process::Command;

struct Fixture {
    path: PathBuf,
    file_name: String,
    line: usize,
    field: String,
}

fn fixtures() -> Vec<Fixture> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/bad");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("fixture directory")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).expect("fixture readable");
            let first = text.lines().next().unwrap_or_default();
            let spec = first.strip_prefix("# expect:").unwrap_or_else(|| {
                panic!("{}: first line must be `# expect: ...`", path.display())
            });
            let mut line = None;
            let mut field = None;
            for word in spec.split_whitespace() {
                if let Some(v) = word.strip_prefix("line=") {
                    line = Some(v.parse().expect("line number"));
                } else if let Some(v) = word.strip_prefix("field=") {
                    field = Some(v.to_string());
                }
            }
            Fixture {
                file_name: path.file_name().unwrap().to_string_lossy().into_owned(),
                line: line.unwrap_or_else(|| panic!("{}: no line=", path.display())),
                field: field.unwrap_or_default(),
                path,
            }
        })
        .collect()
}

#[test]
fn every_error_kind_has_a_fixture() {
    let names: Vec<String> = fixtures().into_iter().map(|f| f.file_name).collect();
    for kind in [
        "syntax",
        "unknown_field",
        "unknown_field_solver",
        "unknown_field_physics",
        "wrong_type",
        "missing_field",
        "zero_spacing",
        "negative_spacing",
        "spacing_too_coarse",
        "domain_too_large",
        "non_finite",
        "domain_inverted",
        "region_outside_domain",
        "region_inside_wall",
        "rectangle_inverted",
        "circle_radius",
        "polygon_points",
        "polyline_points",
        "tank_inverted",
        "wall_outside_domain",
        "probe_outside_domain",
        "duplicate_probe",
        "bad_probe_name",
        "bad_solver_value",
        "end_time",
        "interval",
        "no_fluid",
        "too_many_particles",
        "wall_motion_type",
        "wall_motion_travel",
        "wall_motion_period",
        "wall_motion_missing_file",
        "profile_times",
        "settle_time",
        "settle_relaxation",
        "density_min_distance",
        "solver_cg_tolerance",
        "profile_bin",
        "polygon_crossing",
        "wall_motion_short_file",
        "wall_layers",
    ] {
        assert!(
            names.contains(&format!("{kind}.toml")),
            "no fixture for {kind}"
        );
    }
}

#[test]
fn load_reports_file_line_and_field() {
    let mut failures = Vec::new();
    for f in fixtures() {
        match Scene::load(&f.path) {
            Ok(_) => failures.push(format!("{}: accepted", f.file_name)),
            Err(e) => {
                let shown = e.to_string();
                if e.line != f.line || e.field != f.field {
                    failures.push(format!(
                        "{}: expected line {} field `{}`, got line {} field `{}`: {shown}",
                        f.file_name, f.line, f.field, e.line, e.field
                    ));
                } else if !shown.contains(&f.file_name) || e.column == 0 {
                    failures.push(format!("{}: bad message: {shown}", f.file_name));
                }
            }
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn binary_rejects_bad_scenes_with_exit_code_2() {
    let tmp = tempfile::tempdir().expect("temporary directory");
    let mut failures = Vec::new();
    for f in fixtures() {
        let out = tmp.path().join(format!("out_{}", f.file_name));
        let place = format!("{}:{}:", f.file_name, f.line);
        let runs = [
            vec![
                "run".into(),
                f.path.display().to_string(),
                "--until".into(),
                "0.01".into(),
                "--out".into(),
                out.display().to_string(),
            ],
            vec!["check".to_string(), f.path.display().to_string()],
        ];
        for args in runs {
            let result = Command::new(env!("CARGO_BIN_EXE_mps"))
                .args(&args)
                .output()
                .expect("run the mps binary");
            let stderr = String::from_utf8_lossy(&result.stderr);
            let what = format!("{} `mps {}`", f.file_name, args[0]);
            if result.status.code() != Some(2) {
                failures.push(format!(
                    "{what}: exit status {:?}, stderr: {stderr}",
                    result.status
                ));
            } else if !stderr.contains(&place) || !stderr.contains(&f.field) {
                failures.push(format!(
                    "{what}: stderr lacks `{place}` / `{}`: {stderr}",
                    f.field
                ));
            }
        }
        if out.exists() {
            failures.push(format!(
                "{}: `mps run` created {}",
                f.file_name,
                out.display()
            ));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}
