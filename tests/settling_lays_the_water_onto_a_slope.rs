//! A lattice meeting a wall at an angle leaves a gap of half a spacing on
//! average between the fluid and the wall; `[particles] settle_time` lets the
//! fluid fall into it before t = 0 (`mps::scene::Settle`).

use mps::particles::Kind;
use mps::scene::Scene;
use mps::solver::Solver;
use std::path::Path;
use std::process::Command;

/// Still water 4 cm deep over a 1/10 slope, l0 = 4 mm (the breaking wave's
/// bed, coarser and without the paddle or the air).
const SLOPE: &str = r#"
[domain]
min = [-0.05, -0.05]
max = [0.75, 0.12]

[particles]
spacing = 0.004
SETTLE

[[fluid]]
shape = "polygon"
points = [[0.0, 0.0], [0.7, 0.0], [0.7, 0.04], [0.0, 0.04]]

[[wall]]
# A paddle, which must stay put while the water settles.
type = "polyline"
points = [[0.0, 0.1], [0.0, 0.0]]

[wall.motion]
type = "sine"
amplitude = 0.01
period = 0.8

[[wall]]
type = "polyline"
points = [[-0.03, 0.0], [0.2, 0.0], [0.7, 0.05], [0.7, 0.1]]
"#;

const DEPTH: f64 = 0.04;

fn scene(settle: &str) -> Scene {
    Scene::parse(&SLOPE.replace("SETTLE", settle), Path::new("slope.toml")).expect("valid scene")
}

/// Height above the slope's line \[m\] (the slope from x = 0.2 m).
fn above_bed(x: f64, y: f64) -> f64 {
    y - 0.1 * (x - 0.2).max(0.0)
}

/// Liquid particles over the slope within 1.5 l0 of its line and at least
/// 3 l0 under the still surface, and how many of them have zero pressure
/// (were taken for free surface) after the first step.
fn bed_at_zero_pressure(solver: &mut Solver) -> (usize, usize) {
    solver.step().expect("a step");
    let (p, l0) = (&solver.particles, solver.spacing);
    let bed: Vec<usize> = (0..p.len())
        .filter(|&i| {
            let r = p.position[i];
            p.kind[i] == Kind::Liquid
                && r.x > 0.22
                && r.y < DEPTH - 3.0 * l0
                && above_bed(r.x, r.y) < 1.5 * l0
        })
        .collect();
    let zero = bed.iter().filter(|&&i| p.pressure[i] <= 0.0).count();
    (bed.len(), zero)
}

/// Largest liquid speed over the next `duration` \[s\] and largest pressure.
fn largest_speed_and_pressure(solver: &mut Solver, duration: f64) -> (f64, f64) {
    let end = solver.time + duration;
    let (mut speed, mut pressure) = (0.0f64, 0.0f64);
    while solver.time < end - 1e-12 {
        solver.step_at_most(end - solver.time).expect("a step");
        speed = speed.max(solver.max_speed());
        pressure = pressure.max(solver.max_pressure());
    }
    (speed, pressure)
}

#[test]
fn settled_water_rests_on_the_slope_from_the_first_step() {
    let hydrostatic = 1000.0 * 9.81 * DEPTH;

    let mut laid = Solver::start(&scene("")).expect("builds");
    let (bed, zero) = bed_at_zero_pressure(&mut laid);
    let (speed, pressure) = largest_speed_and_pressure(&mut laid, 0.05);
    println!(
        "as laid out: {zero} of {bed} bed particles at zero pressure; over 0.05 s speed {speed:.3} m/s, pressure {pressure:.0} Pa"
    );

    let mut settled = Solver::start(&scene("settle_time = 0.05")).expect("builds and settles");
    assert_eq!((settled.time, settled.step), (0.0, 0));
    assert_eq!(settled.max_speed(), 0.0, "the clock starts at rest");
    let (bed_s, zero_s) = bed_at_zero_pressure(&mut settled);
    let (speed_s, pressure_s) = largest_speed_and_pressure(&mut settled, 0.05);
    println!(
        "settled: {zero_s} of {bed_s} bed particles at zero pressure; over 0.05 s speed {speed_s:.3} m/s, pressure {pressure_s:.0} Pa (hydrostatic at the bed {hydrostatic:.0} Pa)"
    );
    // As laid out the water next to the slope is free surface, so the
    // column above it falls and lands on the bed.
    assert!(bed > 0 && 2 * zero > bed, "{zero} of {bed}");
    assert!(
        pressure > 3.0 * hydrostatic && speed > 0.2,
        "{speed} {pressure}"
    );
    // Settled, it carries its weight from the first step, and the first
    // 50 ms stay calm: half the speed √(g l0) = 0.2 m/s of a fall through
    // one spacing, and the bed's pressure near the hydrostatic.
    assert!(bed_s > 0 && zero_s == 0, "{zero_s} of {bed_s}");
    assert!(speed_s < 0.1, "{speed_s} m/s");
    assert!(pressure_s < 1.5 * hydrostatic, "{pressure_s} Pa");
}

#[test]
fn settling_holds_the_walls_and_starts_the_clock_at_rest() {
    let laid = Solver::from_scene(&scene("settle_time = 0.02")).expect("builds");
    let settled = Solver::start(&scene("settle_time = 0.02")).expect("settles");
    let (a, b) = (&laid.particles, &settled.particles);
    let mut moved = 0;
    for i in 0..a.len() {
        if a.kind[i].is_fluid() {
            assert_eq!(b.velocity[i], nalgebra::Vector2::zeros());
            moved += usize::from(a.position[i] != b.position[i]);
        } else {
            assert_eq!(
                (a.position[i], a.velocity[i]),
                (b.position[i], b.velocity[i])
            );
        }
    }
    assert!(moved > 0, "the fluid settled");
    assert_eq!((settled.time, settled.step), (0.0, 0));
    assert!(settled.last_report.is_none());
}

#[test]
fn a_settling_that_diverges_is_an_error_of_settle_time() {
    // Water with nothing under it falls out of the domain's bottom.
    let text = "[domain]\nmin = [-0.1, -0.01]\nmax = [0.2, 0.2]\n\n[particles]\n\
                spacing = 0.01\nsettle_time = 0.2\n\n[[fluid]]\nshape = \"rectangle\"\n\
                min = [0.0, 0.0]\nmax = [0.1, 0.05]\n";
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("falls.toml");
    std::fs::write(&file, text).unwrap();
    let scene = Scene::load(&file).expect("the file itself is valid");
    let e = Solver::start(&scene).err().expect("the settling diverges");
    assert_eq!((e.line, e.field.as_str()), (7, "particles.settle_time"));
    assert!(e.message.contains("left the domain"), "{e}");

    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_mps"))
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("falls.toml:7:") && stderr.contains("particles.settle_time"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing written");
    let check = Command::new(env!("CARGO_BIN_EXE_mps"))
        .args(["check", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "`mps check` does not run the settling"
    );
}
