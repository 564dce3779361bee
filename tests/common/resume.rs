//! A small, fast scene and the comparisons of the checkpoint/resume tests.

use mps::output::csv::CsvTable;
use mps::output::pvd::PvdCollection;
use mps::output::vtk::read_vtu;
use std::path::{Path, PathBuf};

/// A 0.1 m × 0.2 m water column collapsing in a 0.4 m tank at l0 = 1 cm
/// (200 liquid particles). `dt_max` is large enough that the Courant limit
/// sets Δt once the front moves, so the steps vary in length and a resume
/// must restore the schedule exactly to land on the same steps.
pub const TINY_DAM_BREAK: &str = r#"
name = "tiny dam break"

[domain]
min = [-0.05, -0.05]
max = [0.45, 0.35]

[particles]
spacing = 0.01

[[fluid]]
shape = "rectangle"
min = [0.0, 0.0]
max = [0.1, 0.2]

[[wall]]
type = "tank"
min = [0.0, 0.0]
max = [0.4, 0.3]

[solver]
dt_max = 0.002

[output]
end_time = 0.37
interval = 0.01
vtk_interval = 0.02

[[probe]]
name = "front"
type = "surge_front"

[[profile]]
name = "column"
x = 0.05
times = [0.05, 0.15, 0.3]
"#;

/// Writes [`TINY_DAM_BREAK`] into `dir` and returns its path.
pub fn write_tiny_scene(dir: &Path) -> PathBuf {
    let path = dir.join("tiny_dam_break.toml");
    std::fs::write(&path, TINY_DAM_BREAK).expect("write the scene");
    path
}

/// Asserts that two run folders hold the same output: every CSV column but
/// `wall_s` (wall time, never reproducible) bit for bit, the same .pvd
/// entries, and byte-identical frame files. Returns the number of frames.
pub fn assert_same_output(expected: &Path, actual: &Path) -> usize {
    let a = CsvTable::load(&expected.join("diagnostics.csv")).expect("expected CSV");
    let b = CsvTable::load(&actual.join("diagnostics.csv")).expect("actual CSV");
    assert_eq!(a.columns(), b.columns());
    assert_eq!(a.rows(), b.rows(), "row counts");
    let wall = a.columns().iter().position(|c| c == "wall_s").unwrap();
    for r in 0..a.rows() {
        for (c, name) in a.columns().iter().enumerate() {
            if c != wall {
                assert_eq!(
                    a.row(r)[c].to_bits(),
                    b.row(r)[c].to_bits(),
                    "row {r}, column {name}: {} vs {}",
                    a.row(r)[c],
                    b.row(r)[c]
                );
            }
        }
    }

    let pa = PvdCollection::load(&expected.join("run.pvd")).expect("expected .pvd");
    let pb = PvdCollection::load(&actual.join("run.pvd")).expect("actual .pvd");
    let bits = |p: &PvdCollection| -> Vec<(u64, String)> {
        p.entries()
            .iter()
            .map(|(t, f)| (t.to_bits(), f.clone()))
            .collect()
    };
    assert_eq!(bits(&pa), bits(&pb), ".pvd entries");
    assert!(
        pb.entries().windows(2).all(|w| w[0].0 < w[1].0),
        "each frame listed once, in time order"
    );

    let files = |dir: &Path| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir.join("frames"))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        names
    };
    let names = files(expected);
    assert_eq!(names, files(actual), "frame files");
    let listed: Vec<String> = pb
        .entries()
        .iter()
        .map(|(_, f)| f.trim_start_matches("frames/").to_string())
        .collect();
    assert_eq!(listed, names, "the .pvd lists every frame file once");
    for name in &names {
        let (fa, fb) = (
            expected.join("frames").join(name),
            actual.join("frames").join(name),
        );
        assert!(
            std::fs::read(&fa).unwrap() == std::fs::read(&fb).unwrap(),
            "frame {name} differs"
        );
    }
    // Velocity profiles: the same files, byte for byte (a resumed run
    // neither loses one nor writes one twice with other content).
    let profiles = |dir: &Path| -> Vec<(String, Vec<u8>)> {
        let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir.join("profiles"))
            .map(|d| {
                d.map(|e| {
                    let e = e.unwrap();
                    (
                        e.file_name().into_string().unwrap(),
                        std::fs::read(e.path()).unwrap(),
                    )
                })
                .collect()
            })
            .unwrap_or_default();
        out.sort();
        out
    };
    let expected_profiles = profiles(expected);
    assert!(!expected_profiles.is_empty(), "the runs write profiles");
    assert!(
        expected_profiles == profiles(actual),
        "profile files differ"
    );
    let last = names.last().expect("the runs write frames");
    let (va, vb) = (
        read_vtu(&expected.join("frames").join(last)).unwrap(),
        read_vtu(&actual.join("frames").join(last)).unwrap(),
    );
    for field in ["pressure", "number_density"] {
        let bits = |f: &mps::output::vtk::VtuFrame| -> Vec<u64> {
            f.scalar(field)
                .unwrap()
                .iter()
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(&va), bits(&vb), "final {field}");
    }
    let vec_bits = |v: &[mps::particles::Vec2]| -> Vec<(u64, u64)> {
        v.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect()
    };
    assert_eq!(
        vec_bits(&va.positions),
        vec_bits(&vb.positions),
        "final positions"
    );
    assert_eq!(
        vec_bits(va.vector("velocity").unwrap()),
        vec_bits(vb.vector("velocity").unwrap()),
        "final velocities"
    );
    names.len()
}

/// The `wall_s` column of a run folder's CSV.
pub fn wall_column(dir: &Path) -> Vec<f64> {
    let t = CsvTable::load(&dir.join("diagnostics.csv")).unwrap();
    let c = t.columns().iter().position(|c| c == "wall_s").unwrap();
    (0..t.rows()).map(|r| t.row(r)[c]).collect()
}
