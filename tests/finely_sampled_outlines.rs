//! A bed or a water outline given as thousands of points (a measured
//! bathymetry, a sampled curve) is laid out along the vertices that matter:
//! its wall layers stay a spacing apart, and points along a straight piece
//! change nothing.

use mps::particles::Kind;
use mps::scene::Scene;
use mps::solver::Solver;
use mps::validate::measure::hydrostatic_pressure;
use std::path::Path;

fn toml_points(points: &[[f64; 2]]) -> String {
    let pairs: Vec<String> = points
        .iter()
        .map(|p| format!("[{:?}, {:?}]", p[0], p[1]))
        .collect();
    format!("[{}]", pairs.join(", "))
}

/// The scene's thinned outlines: field, points given, points kept.
fn thinned(scene: &Scene) -> Vec<(String, usize, usize)> {
    scene
        .thinned_outlines()
        .into_iter()
        .map(|o| (o.field, o.given, o.kept))
        .collect()
}

/// `corners` with `per_piece` points on each straight piece between them.
fn sampled(corners: &[[f64; 2]], per_piece: usize, closed: bool) -> Vec<[f64; 2]> {
    let mut ends: Vec<[f64; 2]> = corners.to_vec();
    if closed {
        ends.push(corners[0]);
    }
    let mut out = Vec::new();
    for piece in ends.windows(2) {
        let (a, b) = (piece[0], piece[1]);
        for k in 0..per_piece {
            let t = k as f64 / per_piece as f64;
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    if !closed {
        out.push(*corners.last().expect("corners"));
    }
    out
}

#[test]
fn a_bed_and_a_water_outline_sampled_finely_are_laid_out_as_their_corners() {
    let text = std::fs::read_to_string("cases/breaking_wave.toml").expect("the scene");
    let bed = [[-0.06, 0.0], [0.2, 0.0], [1.5, 0.13], [1.5, 0.2]];
    let water = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.08], [0.0, 0.08]];
    assert!(text.contains(&toml_points(&bed)) && text.contains(&toml_points(&water)));
    let fine = text
        .replace(
            &toml_points(&bed),
            &toml_points(&sampled(&bed, 2000, false)),
        )
        .replace(
            &toml_points(&water),
            &toml_points(&sampled(&water, 2000, true)),
        );

    let coarse = Scene::parse(&text, Path::new("breaking_wave.toml")).unwrap();
    let fine = Scene::parse(&fine, Path::new("fine.toml")).unwrap();
    assert_eq!(thinned(&coarse), vec![]);
    assert_eq!(
        thinned(&fine),
        vec![
            ("fluid[0].points".to_string(), 8000, 4),
            ("wall[1].points".to_string(), 6001, 4)
        ]
    );
    let (a, b) = (
        coarse.build_particles().unwrap(),
        fine.build_particles().unwrap(),
    );
    assert_eq!(a.kind, b.kind);
    assert_eq!(a.position, b.position);
}

#[test]
fn jitter_under_a_tenth_of_a_spacing_is_dropped_not_refused() {
    // The breaking wave's flat bed traced every 0.05 mm with a sawtooth of
    // +-0.08 mm (0.04 l0): every traced point turns by about 144 degrees,
    // past the 135 allowed, which refused the scene while bends were checked
    // on the given points. Thinned, it is the scene's bed to 0.1 l0.
    let text = std::fs::read_to_string("cases/breaking_wave.toml").expect("the scene");
    let bed = [[-0.06, 0.0], [0.2, 0.0], [1.5, 0.13], [1.5, 0.2]];
    let mut traced = vec![bed[0]];
    let n = 5200;
    for k in 1..n {
        let x = -0.06 + 0.26 * k as f64 / n as f64;
        traced.push([x, if k % 2 == 0 { 8e-5 } else { -8e-5 }]);
    }
    traced.extend_from_slice(&bed[1..]);
    let jittery = text.replace(&toml_points(&bed), &toml_points(&traced));
    let coarse = Scene::parse(&text, Path::new("breaking_wave.toml")).unwrap();
    let jittery = Scene::parse(&jittery, Path::new("jittery.toml")).unwrap();
    assert_eq!(
        thinned(&jittery),
        vec![("wall[1].points".to_string(), n + 3, 4)]
    );
    // The kept path is the bed's within the tolerance (a traced point next
    // to the toe may stand in for it), and so are the particles.
    let (a, b) = (
        coarse.build_particles().unwrap(),
        jittery.build_particles().unwrap(),
    );
    assert_eq!((a.len(), &a.kind), (b.len(), &b.kind));
    let moved = (0..a.len())
        .map(|i| (a.position[i] - b.position[i]).norm())
        .fold(0.0, f64::max);
    assert!(
        moved <= 0.1 * coarse.spacing,
        "a particle moved by {moved} m"
    );
}

#[test]
fn a_curved_bed_sampled_finely_gets_its_wall_layers_a_spacing_apart() {
    // A bowl: a half circle of radius 0.1 m, solid below, given as 20,001
    // points (0.016 mm apart at l0 = 4 mm), with water in it.
    let (radius, l0) = (0.1, 0.004);
    let n = 20_000;
    let bowl: Vec<[f64; 2]> = (0..=n)
        .map(|k| {
            // From the left rim down and round to the right: the solid is on
            // the right-hand side going that way, outside the circle.
            let a = std::f64::consts::PI * (1.0 + k as f64 / n as f64);
            [radius * a.cos(), radius * a.sin()]
        })
        .collect();
    let text = format!(
        r#"
[domain]
min = [-0.15, -0.15]
max = [0.15, 0.05]

[particles]
spacing = {l0}

[[fluid]]
shape = "rectangle"
min = [-0.1, -0.1]
max = [0.1, -0.02]

[[wall]]
type = "polyline"
points = {points}
layers = 1
dummy_layers = 2
"#,
        points = toml_points(&bowl)
    );
    let scene = Scene::parse(&text, Path::new("bowl.toml")).unwrap();
    let thinned = thinned(&scene);
    assert_eq!(thinned.len(), 1);
    let (field, given, kept) = &thinned[0];
    assert_eq!((field.as_str(), *given), ("wall[0].points", n + 1));
    assert!(*kept > 10 && *kept < 200, "{kept} vertices kept");

    let particles = scene.build_particles().unwrap();
    // Each layer follows the circle offset (m - 1/2) l0 into the solid and
    // should hold its length over l0 points. Laid along every given vertex,
    // the layers took a point at each (0.016 mm apart) and kept those 0.5 l0
    // from each other, about twice as many (160 wall particles); laid along
    // the thinned chords (about 2.5 l0 each) with a point on every corner,
    // each chord got a whole number of spacings, a fifth too many (95).
    for (kind, layers) in [(Kind::Wall, 1..2), (Kind::Dummy, 2..4)] {
        let expected: f64 = layers
            .map(|m| std::f64::consts::PI * (radius + (m as f64 - 0.5) * l0) / l0)
            .sum();
        let count = particles.count(kind) as f64;
        assert!(
            (count / expected - 1.0).abs() < 0.03,
            "{count} {} particles where the layers' length gives {expected:.1}",
            kind.name()
        );
    }
    // And no two boundary particles closer than 0.9 l0.
    let boundary: Vec<_> = (0..particles.len())
        .filter(|&i| matches!(particles.kind[i], Kind::Wall | Kind::Dummy))
        .map(|i| particles.position[i])
        .collect();
    let closest = boundary
        .iter()
        .enumerate()
        .flat_map(|(i, p)| boundary[i + 1..].iter().map(move |q| (p - q).norm()))
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest > 0.8 * l0,
        "two boundary particles {closest} m apart"
    );
}

#[test]
fn water_in_a_finely_traced_bowl_comes_to_rest_with_hydrostatic_pressure() {
    // A bowl of radius 0.1 m traced at 20,001 points, with vertical sides
    // above its rim, water 9 cm deep at l0 = 4 mm, settled for 50 ms (the
    // lattice meets the curve at every angle); the pressure 3 l0 above the
    // wall at its bottom and where it slopes at 45 degrees. Laid along every
    // given point, the layers held 375 wall particles where their length
    // gives 213, and the settling threw a particle out through the bottom
    // at its second step. Along the thinned chords with a corner at every
    // chord (each rounding its own count, so the spacing went uneven), the
    // pressures were as close (-1.3 %, -0.6 %) but the water did not come
    // to rest: a particle at 3.7 cm/s over 0.5-1 s, twice the bound.
    let (radius, n) = (0.1, 20_000);
    let mut bowl = vec![[-radius, 0.05]];
    bowl.extend((0..=n).map(|k| {
        let a = std::f64::consts::PI * (1.0 + k as f64 / n as f64);
        [radius * a.cos(), radius * a.sin()]
    }));
    bowl.push([radius, 0.05]);
    let text = format!(
        r#"
[domain]
min = [-0.13, -0.13]
max = [0.13, 0.08]

[particles]
spacing = 0.004
settle_time = 0.05

[[fluid]]
shape = "rectangle"
min = [-0.1, -0.1]
max = [0.1, -0.01]

[[wall]]
type = "polyline"
points = {points}

[output]
end_time = 1.0

[[probe]]
name = "p_bottom"
type = "pressure"
at = [0.0, -0.0875]

[[probe]]
# 1.25 cm from the wall where it slopes at 45 degrees.
name = "p_slope"
type = "pressure"
at = [0.0619, -0.0619]
"#,
        points = toml_points(&bowl)
    );
    let scene = Scene::parse(&text, Path::new("bowl.toml")).unwrap();
    let mut solver = Solver::start(&scene).expect("the bowl settles");
    let mut fastest: f64 = 0.0;
    let probes = hydrostatic_pressure(&scene, &mut solver, (0.5, 1.0), |s| {
        if s.time >= 0.5 {
            fastest = fastest.max(s.max_speed());
        }
    })
    .expect("the water in the bowl must not diverge");
    for p in &probes {
        println!(
            "{} at y = {:.4} m: {:.1} Pa against rho g h = {:.1} Pa ({:+.2} %)",
            p.name,
            p.y,
            p.mean,
            p.expected,
            100.0 * (p.mean - p.expected) / p.expected
        );
    }
    println!("fastest particle over 0.5-1 s: {fastest:.4} m/s");
    // The still-water test's bounds: 3 % of rho g h, 2 % of sqrt(g H).
    assert_eq!(probes.len(), 2);
    for p in &probes {
        let error = p.relative_error();
        assert!(error <= 0.03, "{} off by {:.2} %", p.name, 100.0 * error);
    }
    let limit = 0.02 * (9.81 * 0.09f64).sqrt();
    assert!(
        fastest <= limit,
        "a particle at {fastest} m/s (bound {limit:.4})"
    );
}

#[test]
fn a_measured_bed_noisier_than_a_tenth_of_a_spacing_is_laid_smooth_with_thinning() {
    // The breaking wave's bed as a survey might give it: a point every 1 mm
    // (l0 / 2), each off the bed by up to +-0.5 mm (l0 / 4; a golden-ratio
    // sequence, spread evenly over that range), the corners exact. With the
    // default thinning (0.1 l0) most points stay and the wall follows the
    // noise; `thinning = 0.002` (1 l0, more than the noise's 1 mm from peak
    // to peak) lays it out along a few of the given points.
    let text = std::fs::read_to_string("cases/breaking_wave.toml").expect("the scene");
    let bed: [[f64; 2]; 4] = [[-0.06, 0.0], [0.2, 0.0], [1.5, 0.13], [1.5, 0.2]];
    let mut surveyed = Vec::new();
    for piece in bed[..3].windows(2) {
        let (a, b) = (piece[0], piece[1]);
        let n = ((b[0] - a[0]).hypot(b[1] - a[1]) / 0.001).round() as usize;
        for k in 0..n {
            let t = k as f64 / n as f64;
            let noise = if k == 0 {
                0.0
            } else {
                ((k as f64 * 0.618_033_988_749_895).fract() - 0.5) * 1e-3
            };
            surveyed.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]) + noise]);
        }
    }
    surveyed.extend_from_slice(&bed[2..]);
    let noisy = text.replace(&toml_points(&bed), &toml_points(&surveyed));
    let smoothed = text.replace(
        &toml_points(&bed),
        &format!("{}\nthinning = 0.002", toml_points(&surveyed)),
    );
    let plain = Scene::parse(&text, Path::new("breaking_wave.toml")).unwrap();
    let noisy = Scene::parse(&noisy, Path::new("noisy.toml")).unwrap();
    let smoothed = Scene::parse(&smoothed, Path::new("smoothed.toml")).unwrap();
    let l0 = plain.spacing;
    let given = surveyed.len();
    let [(_, _, kept_noisy)] = thinned(&noisy)[..] else {
        panic!("one thinned outline: {:?}", thinned(&noisy));
    };
    assert_eq!(
        thinned(&smoothed),
        vec![("wall[1].points".to_string(), given, 5)]
    );
    assert!(kept_noisy > given / 2, "{kept_noisy} of {given} kept");
    assert_eq!(smoothed.thinned_outlines()[0].tolerance, 0.002);

    // Each wall particle of the bed against the layer it should sit on,
    // (m - 1/2) l0 from the plain bed for layer m: the largest miss and the
    // wall particles in all.
    let layer_miss = |scene: &Scene| {
        let p = scene.build_particles().unwrap();
        let miss = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Wall)
            // The bed's, not the paddle's (x < 0) or the far end's.
            .filter(|&i| p.position[i].x > 0.01 && p.position[i].x < 1.45)
            .map(|i| {
                let d = distance_to_polyline(&bed, [p.position[i].x, p.position[i].y]) / l0;
                (d - 0.5).abs().min((d - 1.5).abs())
            })
            .fold(0.0, f64::max);
        (miss, p.count(Kind::Wall))
    };
    let (plain_miss, plain_walls) = layer_miss(&plain);
    let (noisy_miss, noisy_walls) = layer_miss(&noisy);
    let (smooth_miss, smooth_walls) = layer_miss(&smoothed);
    eprintln!(
        "largest miss of a layer [l0] and wall particles: plain {plain_miss:.3}, {plain_walls}; \
         noisy {noisy_miss:.3}, {noisy_walls} ({kept_noisy} of {given} points kept); thinned \
         {smooth_miss:.3}, {smooth_walls}"
    );
    assert!(
        plain_miss < 0.01,
        "plain bed: a wall particle {plain_miss} l0 off its layer"
    );
    // Laid along the noise: a jagged wall, off by more than the noise (a
    // corner at every bend), with a tenth more particles at least.
    assert!(noisy_miss > 0.25, "noisy bed: {noisy_miss} l0");
    assert!(
        noisy_walls > plain_walls * 11 / 10,
        "{noisy_walls} against {plain_walls}"
    );
    // Thinned: the kept points are given points, within the noise of the
    // bed, and so is the wall laid through them.
    assert!(smooth_miss <= 0.25, "smoothed bed: {smooth_miss} l0");
    assert!(
        smooth_walls.abs_diff(plain_walls) <= plain_walls / 100,
        "{smooth_walls} against {plain_walls}"
    );
}

/// Distance from `p` to the polyline through `points` \[m\].
fn distance_to_polyline(points: &[[f64; 2]], p: [f64; 2]) -> f64 {
    points
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (ab, ap) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
            let t =
                ((ab[0] * ap[0] + ab[1] * ap[1]) / (ab[0] * ab[0] + ab[1] * ab[1])).clamp(0.0, 1.0);
            (ap[0] - t * ab[0]).hypot(ap[1] - t * ab[1])
        })
        .fold(f64::INFINITY, f64::min)
}
