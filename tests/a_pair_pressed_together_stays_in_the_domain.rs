//! The liquid stage bounds its pair terms below a distance (README,
//! "Stability"): the pressure gradient below `gradient_min_distance`, the
//! number density below `density_min_distance`. A reacting gas particle the
//! step has brought 0.08 l0 from a liquid one is thrown out of the domain by
//! the seed's operators within one step. With the gradient bounded the pair
//! stays in the flow, but not gently: the pair's number density (about
//! 4.7 n0, the kernel is singular at r = 0) makes a large pressure, and the
//! fastest particle leaves at about 20 m/s. With the number density bounded
//! too the pressure is that of a pair at 0.5 l0, and the push a tenth of that.

use mps::particles::{Kind, Vec2};
use mps::scene::Scene;
use mps::solver::Solver;
use std::path::Path;

/// Still water 5 cm deep, l0 = 5 mm, with one gas particle in it (the
/// lattice point (0.0525, 0.0225)): liquid surrounds it, so it reacts.
const POOL: &str = r#"
[domain]
min = [-0.025, -0.025]
max = [0.125, 0.1]

[particles]
spacing = 0.005

[[fluid]]
shape = "rectangle"
min = [0.0, 0.0]
max = [0.1, 0.05]

[[fluid]]
phase = "gas"
shape = "rectangle"
min = [0.05, 0.02]
max = [0.055, 0.025]

[[wall]]
type = "tank"
min = [0.0, 0.0]
max = [0.1, 0.08]

[solver]
gradient_min_distance = GRADIENT
density_min_distance = DENSITY
"#;

/// One step with the gas particle moved to 0.08 l0 from its liquid
/// neighbour on the right, the gradient and the number density bounded at
/// the given distances \[l0\]: the fastest fluid particle after it \[m/s\]
/// and the pair's distance \[l0\]; `None` if the step throws a particle out
/// of the domain.
fn after_the_squeeze(gradient: f64, density: f64) -> Option<(f64, f64)> {
    let text = POOL
        .replace("GRADIENT", &format!("{gradient:?}"))
        .replace("DENSITY", &format!("{density:?}"));
    let scene = Scene::parse(&text, Path::new("pool.toml")).expect("valid scene");
    let mut solver = Solver::from_scene(&scene).expect("builds");
    // The pool's hydrostatic pressure first.
    for _ in 0..20 {
        solver.step().expect("a step");
    }
    assert!(solver.max_speed() < 0.05, "a calm pool first");
    let l0 = scene.spacing;
    let p = &mut solver.particles;
    let gas = (0..p.len()).find(|&i| p.kind[i] == Kind::Gas).unwrap();
    let right = p.position[gas] + Vec2::new(l0, 0.0);
    let liquid = (0..p.len())
        .filter(|&j| p.kind[j] == Kind::Liquid)
        .min_by(|&a, &b| {
            (p.position[a] - right)
                .norm()
                .total_cmp(&(p.position[b] - right).norm())
        })
        .unwrap();
    p.position[gas] = p.position[liquid] - Vec2::new(0.08 * l0, 0.0);
    match solver.step() {
        Ok(_) => {
            assert!(solver.is_reacting(gas), "liquid surrounds the gas");
            let p = &solver.particles;
            Some((
                solver.max_speed(),
                (p.position[liquid] - p.position[gas]).norm() / l0,
            ))
        }
        Err(e) => {
            println!("bounds {gradient} l0 (gradient), {density} l0 (density): {e}");
            None
        }
    }
}

#[test]
fn a_reacting_pair_pressed_together_stays_in_the_domain() {
    assert_eq!(
        after_the_squeeze(0.0, 0.0),
        None,
        "the seed's operators throw it out"
    );
    let (hard, apart) = after_the_squeeze(0.5, 0.0).expect("the bounded gradient keeps it");
    println!(
        "gradient bounded at 0.5 l0: fastest particle {hard:.2} m/s, the pair {apart:.2} l0 apart"
    );
    assert!(hard.is_finite() && apart > 0.08, "pushed apart: {apart} l0");
    let (gentle, apart) = after_the_squeeze(0.5, 0.5).expect("both bounds keep it");
    println!(
        "and the number density too: fastest particle {gentle:.2} m/s, the pair {apart:.2} l0 apart"
    );
    assert!(apart > 0.08, "pushed apart: {apart} l0");
    assert!(
        gentle < 0.2 * hard,
        "the bounded number density makes the push gentle: {gentle} against {hard} m/s"
    );
}
