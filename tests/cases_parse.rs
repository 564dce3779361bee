//! The shipped cases load, validate and lay out their particles.

use mps::particles::{Kind, Particles};
use mps::probes::ProbeKind;
use mps::scene::Scene;
use std::path::{Path, PathBuf};

fn case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(name)
}

fn load(name: &str) -> (Scene, Particles) {
    let scene = Scene::load(&case(name)).unwrap_or_else(|e| panic!("{e}"));
    let particles = scene.build_particles().unwrap_or_else(|e| panic!("{e}"));
    (scene, particles)
}

fn on_lattice(p: f64, origin: f64, l0: f64) -> bool {
    let u = (p - origin) / l0 - 0.5;
    (u - u.round()).abs() < 1e-9
}

#[test]
fn every_case_loads_and_builds() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut count = 0;
    for entry in std::fs::read_dir(dir).expect("cases directory") {
        let path = entry.expect("directory entry").path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let p = scene.build_particles().unwrap_or_else(|e| panic!("{e}"));
        assert!(p.count(Kind::Liquid) > 0, "{}", path.display());
        assert!(p.count(Kind::Wall) > 0, "{}", path.display());
        assert!(p.count(Kind::Dummy) > 0, "{}", path.display());
        assert!(
            p.position.iter().all(|&x| scene.domain.contains(x)),
            "{}: a particle outside the domain",
            path.display()
        );
        count += 1;
    }
    assert!(count >= 2);
}

#[test]
fn dam_break_column_is_36_by_73_at_4_mm() {
    let (scene, p) = load("dam_break.toml");
    assert_eq!(scene.name, "dam break");
    assert_eq!(scene.spacing, 0.004);
    assert_eq!(p.count(Kind::Liquid), 36 * 73);
    // Fluid first; every particle of the layout on the lattice.
    assert!(p.kind[..36 * 73].iter().all(|&k| k == Kind::Liquid));
    for x in &p.position {
        assert!(on_lattice(x.x, scene.origin.x, scene.spacing), "{x:?}");
        assert!(on_lattice(x.y, scene.origin.y, scene.spacing), "{x:?}");
    }
    // Tank 146 x 125 spacings, 2 wall and 2 dummy layers, full corner blocks.
    let (nx, ny) = (146, 125);
    assert_eq!(
        p.count(Kind::Wall) + p.count(Kind::Dummy),
        4 * (nx + 2 * ny + 8)
    );
    assert_eq!(p.count(Kind::Wall), 2 * nx + 4 * ny + 8);
    assert_eq!(scene.output.end_time, 1.0);
    assert_eq!(scene.output.vtk_interval, Some(0.02));
    let names: Vec<&str> = scene.probes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["front", "p_wall", "liquid"]);
    assert_eq!(scene.probes[0].kind, ProbeKind::SurgeFront);
    assert_eq!(scene.probes[2].kind, ProbeKind::PhaseMean);
    let ProbeKind::Pressure { at, radius } = scene.probes[1].kind else {
        panic!("p_wall is a pressure probe");
    };
    assert!(at.x > 0.5 && at.y < 0.02);
    assert!((radius - 3.0 * scene.spacing).abs() < 1e-15);
}

#[test]
fn still_water_fills_the_tank_at_rest() {
    let (scene, p) = load("still_water.toml");
    assert_eq!(p.count(Kind::Liquid), 60 * 30);
    assert!(
        p.velocity
            .iter()
            .all(|u| *u == mps::particles::Vec2::zeros())
    );
    let top = p
        .position
        .iter()
        .zip(&p.kind)
        .filter(|(_, k)| **k == Kind::Liquid)
        .map(|(x, _)| x.y)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((top - 0.1475).abs() < 1e-12);
    let names: Vec<&str> = scene.probes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["p_bottom", "p_mid", "eta", "liquid"]);
    assert_eq!(scene.probes[2].kind, ProbeKind::WaveGauge { x: 0.15 });
}

#[test]
fn dam_break_finer_resolutions_fill_the_column() {
    let text = std::fs::read_to_string(case("dam_break.toml")).unwrap();
    for (spacing, columns, rows) in [("0.002", 73, 146), ("0.001", 146, 292)] {
        let text = text.replace("spacing = 0.004", &format!("spacing = {spacing}"));
        let scene = Scene::parse(&text, &case("dam_break.toml")).unwrap_or_else(|e| panic!("{e}"));
        let p = scene.build_particles().unwrap();
        assert_eq!(p.count(Kind::Liquid), columns * rows, "l0 = {spacing}");
    }
}

#[test]
fn breaking_wave_matches_the_seed_layout() {
    // method.md §6: l0 = 2 mm, a paddle 0.2 m offshore of the toe of a 1/10
    // slope, H = 1.96 cm, T = 0.777 s. The water 0.08 m deep fills the flat
    // bed and the wedge over the slope: (0.2 h + 5 h²) / l0² = 11,800
    // particles. The air covers the water from the paddle to the slope (the
    // seed's 16,500 particles of both phases are exceeded by 23 %; README).
    let (scene, p) = load("breaking_wave.toml");
    assert_eq!(scene.spacing, 0.002);
    assert_eq!(p.count(Kind::Liquid), 11_800);
    let gas_x: Vec<f64> = p
        .position
        .iter()
        .zip(&p.kind)
        .filter(|(_, k)| **k == Kind::Gas)
        .map(|(r, _)| r.x)
        .collect();
    assert!(gas_x.iter().any(|&x| x < 0.01), "air at the paddle");
    assert!(gas_x.iter().any(|&x| x > 1.0), "air over the shoreline");
    let paddle: Vec<_> = scene.walls.iter().filter(|w| w.motion.is_some()).collect();
    assert_eq!(paddle.len(), 1, "one moving wall, the paddle");
    let motion = paddle[0].motion.as_ref().unwrap();
    assert_eq!(motion.direction.x, 1.0);
    match &motion.law {
        mps::wall_motion::MotionLaw::Sine { period, .. } => assert_eq!(*period, 0.777),
        other => panic!("a piston paddle follows a sine, got {other:?}"),
    }
    // The paddle's face is at x = 0 and the toe 0.2 m onshore of it: no
    // liquid behind the paddle, and the bed is flat up to x = 0.2 m.
    let liquid_x = p
        .position
        .iter()
        .zip(&p.kind)
        .filter(|(_, k)| **k == Kind::Liquid)
        .map(|(r, _)| r.x)
        .fold(f64::INFINITY, f64::min);
    assert!((liquid_x - 0.001).abs() < 1e-9, "{liquid_x}");
    let gauges: Vec<_> = scene
        .probes
        .iter()
        .filter_map(|pr| match pr.kind {
            ProbeKind::WaveGauge { x } => Some(x),
            _ => None,
        })
        .collect();
    assert!(
        gauges.iter().any(|&x| x > 0.0 && x < 0.2),
        "a gauge over the flat bed"
    );
    assert!(gauges.iter().any(|&x| x > 0.2), "a gauge on the slope");
}

#[test]
fn still_water_fine_is_200_by_40_at_2_mm() {
    let (scene, p) = load("still_water_fine.toml");
    assert_eq!(scene.spacing, 0.002);
    assert_eq!(p.count(Kind::Liquid), 200 * 40);
    assert_eq!(p.count(Kind::Gas), 0);
}
