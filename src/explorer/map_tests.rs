use super::*;
use mps::live::DisplayClass::{self, *};
use ratatui::buffer::Buffer;

fn snapshot(particles: &[([f32; 2], DisplayClass)], bounds: [[f32; 2]; 2]) -> Snapshot {
    Snapshot::of_particles(
        "test",
        particles.iter().map(|p| p.0).collect(),
        particles.iter().map(|p| p.1).collect(),
        bounds,
    )
}

fn render(s: &Snapshot, view: &View, mode: ColourMode, cols: u16, rows: u16) -> Buffer {
    let area = Rect::new(0, 0, cols, rows);
    let mut buf = Buffer::empty(area);
    let theme = Theme::new(true);
    ParticleMap {
        snapshot: s,
        view,
        mode,
        theme: &theme,
    }
    .render(area, &mut buf);
    buf
}

#[test]
fn braille_patterns_start_at_u2800() {
    assert_eq!(braille(0), '\u{2800}');
    assert_eq!(braille(0xff), '⣿');
    assert_eq!(braille(0x01 | 0x80), '⢁');
}

#[test]
fn each_dot_of_a_cell_lights_its_own_bit() {
    // A 2 m × 4 m box on one cell: one metre per dot.
    let bounds = [[0.0, 0.0], [2.0, 4.0]];
    let corners = snapshot(&[([0.5, 3.5], Liquid), ([1.5, 0.5], Liquid)], bounds);
    let buf = render(&corners, &View::default(), ColourMode::Kind, 1, 1);
    assert_eq!(buf[(0, 0)].symbol(), "⢁", "top-left and bottom-right dots");
    let column = snapshot(
        &[
            ([0.5, 3.5], Liquid),
            ([0.5, 2.5], Liquid),
            ([0.5, 1.5], Liquid),
            ([0.5, 0.5], Liquid),
        ],
        bounds,
    );
    let buf = render(&column, &View::default(), ColourMode::Kind, 1, 1);
    assert_eq!(buf[(0, 0)].symbol(), "⡇", "the left column of dots");
}

#[test]
fn tiny_scene_snapshot() {
    // A 4 m × 2 m box on 8 × 2 cells (0.25 m per dot): liquid on a 0.25 m
    // lattice filling the lower left quarter with one gas particle in it, a
    // lid of wall particles along the top.
    let mut particles = Vec::new();
    for i in 0..8 {
        for j in 0..4 {
            let p = [0.125 + 0.25 * i as f32, 0.125 + 0.25 * j as f32];
            let class = if (i, j) == (3, 2) { Gas } else { Liquid };
            particles.push((p, class));
        }
    }
    for i in 0..16 {
        particles.push(([0.125 + 0.25 * i as f32, 1.875], Wall));
    }
    let s = snapshot(&particles, [[0.0, 0.0], [4.0, 2.0]]);
    let buf = render(&s, &View::default(), ColourMode::Kind, 8, 2);
    let theme = Theme::new(true);
    let mut expected = Buffer::with_lines(["⠉⠉⠉⠉⠉⠉⠉⠉", "⣿⣿⣿⣿    "]);
    expected.set_style(Rect::new(0, 0, 8, 1), theme.class(Wall));
    expected.set_style(Rect::new(0, 1, 4, 1), theme.class(Liquid));
    expected.set_style(Rect::new(1, 1, 1, 1), theme.class(Gas));
    assert_eq!(buf, expected);
}

#[test]
fn aspect_ratio_is_preserved() {
    // A 1 m square, densely filled, on 40 × 10 cells (80 × 40 dots): it must
    // fill 40 × 40 dots, i.e. 20 columns and all 10 rows.
    let mut particles = Vec::new();
    for i in 0..100 {
        for j in 0..100 {
            particles.push(([0.005 + 0.01 * i as f32, 0.005 + 0.01 * j as f32], Liquid));
        }
    }
    let s = snapshot(&particles, [[0.0, 0.0], [1.0, 1.0]]);
    let buf = render(&s, &View::default(), ColourMode::Kind, 40, 10);
    let lit = |x: u16, y: u16| buf[(x, y)].symbol() != " ";
    let cols = (0..40).filter(|&x| (0..10).any(|y| lit(x, y))).count();
    let rows = (0..10).filter(|&y| (0..40).any(|x| lit(x, y))).count();
    assert_eq!((cols, rows), (20, 10));
}

#[test]
fn precedence_decides_every_pair() {
    for (rank, &a) in PRECEDENCE.iter().enumerate() {
        for &b in &PRECEDENCE[rank + 1..] {
            let mask = (1 << a as u8) | (1 << b as u8);
            assert_eq!(winning_class(mask), Some(a), "{a:?} over {b:?}");
        }
    }
    assert_eq!(winning_class(0), None);
    assert_eq!(PRECEDENCE[0], ReactingGas);
    assert_eq!(PRECEDENCE[1], Gas);
    assert_eq!(PRECEDENCE[2], Liquid);
}

#[test]
fn a_mixed_cell_takes_the_colour_of_the_winning_class() {
    // Four cells side by side (1 m wide each, 2 dots), two particles in each.
    let cases = [
        (Liquid, Gas, Gas),
        (Wall, Liquid, Liquid),
        (Gas, ReactingGas, ReactingGas),
        (Dummy, Wall, Wall),
    ];
    let mut particles = Vec::new();
    for (i, (a, b, _)) in cases.iter().enumerate() {
        let x = i as f32 + 0.25;
        particles.push(([x, 1.5], *a));
        particles.push(([x + 0.5, 0.5], *b));
    }
    let s = snapshot(&particles, [[0.0, 0.0], [4.0, 2.0]]);
    let buf = render(&s, &View::default(), ColourMode::Kind, 4, 1);
    let theme = Theme::new(true);
    for (i, (_, _, winner)) in cases.iter().enumerate() {
        let cell = &buf[(i as u16, 0)];
        assert_eq!(
            cell.fg,
            theme.class(*winner).fg.unwrap(),
            "cell {i}: {winner:?}"
        );
    }
}

#[test]
fn value_modes_colour_a_cell_by_its_largest_fluid_value() {
    let mut s = snapshot(
        &[
            ([0.25, 0.5], Liquid),
            ([0.75, 0.5], Liquid),
            ([1.5, 0.5], Liquid),
            ([2.5, 0.5], Wall),
        ],
        [[0.0, 0.0], [3.0, 1.0]],
    );
    s.pressure = vec![10.0, 100.0, 10.0, 1.0e6];
    let buf = render(&s, &View::default(), ColourMode::Pressure, 3, 1);
    let theme = Theme::new(true);
    assert_eq!(
        scale_top(&s, ColourMode::Pressure),
        100.0,
        "walls do not set the scale"
    );
    assert_eq!(buf[(0, 0)].fg, theme.scale(SCALE_BINS - 1).fg.unwrap());
    assert_eq!(buf[(1, 0)].fg, theme.scale(0).fg.unwrap());
    assert_eq!(buf[(2, 0)].fg, theme.class(Wall).fg.unwrap());
}

#[test]
fn zoom_and_pan_move_the_view() {
    let bounds = [[0.0, 0.0], [1.0, 1.0]];
    let fit = Transform::new(bounds, &View::default(), 10, 5);
    assert!(fit.dot([0.01, 0.01]).is_some());
    let mut view = View::default();
    view.zoom_by(2.0);
    let zoomed = Transform::new(bounds, &view, 10, 5);
    assert_eq!(zoomed.dot([0.01, 0.01]), None, "a corner leaves the view");
    assert_eq!(
        zoomed.dot([0.5, 0.5]),
        fit.dot([0.5, 0.5]),
        "zoom keeps the centre"
    );
    view.pan(1.0, 0.0);
    let panned = Transform::new(bounds, &view, 10, 5);
    let (x0, y0) = zoomed.dot([0.5, 0.5]).unwrap();
    let (x1, y1) = panned.dot([0.5, 0.5]).unwrap();
    assert!(x1 < x0, "panning right moves the scene left");
    assert_eq!(y1, y0);
    view.zoom_by(1e9);
    assert_eq!(view.zoom, View::ZOOM_RANGE.1);
}

#[test]
fn zoomed_in_particles_cover_their_spacing() {
    // Two particles 1 m apart with l0 = 1 m on 2 m × 1 m, 4 × 1 cells:
    // 4 dots per metre, so each particle is a 4 × 4 square of dots, and
    // together they light every dot of the map.
    let mut s = snapshot(
        &[([0.5, 0.5], Liquid), ([1.5, 0.5], Liquid)],
        [[0.0, 0.0], [2.0, 1.0]],
    );
    s.spacing = 1.0;
    let buf = render(&s, &View::default(), ColourMode::Kind, 4, 1);
    let glyphs: String = buf.content().iter().map(|c| c.symbol()).collect();
    assert_eq!(glyphs, "⣿⣿⣿⣿");
    s.spacing = 0.0;
    let buf = render(&s, &View::default(), ColourMode::Kind, 4, 1);
    let glyphs: String = buf.content().iter().map(|c| c.symbol()).collect();
    assert_eq!(glyphs, " ⠄ ⠄", "without a spacing, one dot each");
}

#[test]
fn a_disordered_lattice_just_under_a_dot_apart_leaves_no_hole() {
    // 60 × 60 particles 0.93 dots apart (the dam break at 120 × 40), each
    // moved off its lattice point by up to a quarter of a spacing, as a flow
    // moves them: the body must not be drawn with holes in it.
    let (l0, n) = (0.93f32, 60);
    let mut particles = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let k = (i * n + j) as f32;
            let jitter = |a: f32| ((k * a).fract() - 0.5) * 0.5 * l0;
            particles.push((
                [
                    (i as f32 + 0.5) * l0 + jitter(0.618_034),
                    (j as f32 + 0.5) * l0 + jitter(0.754_878),
                ],
                Liquid,
            ));
        }
    }
    // One metre per dot: 56 × 56 dots on 28 × 14 cells.
    let size = n as f32 * l0;
    let mut s = snapshot(&particles, [[0.0, 0.0], [size, size]]);
    s.spacing = l0;
    let (cols, rows) = (28u16, 14u16);
    let buf = render(&s, &View::default(), ColourMode::Kind, cols, rows);
    // Every dot a whole spacing inside the body's edge is lit.
    let dots = |x: u16, y: u16| {
        let glyph = buf[(x / 2, y / 4)].symbol().chars().next().unwrap() as u32 - 0x2800;
        glyph as u8 & DOT_BITS[(y % 4) as usize][(x % 2) as usize] != 0
    };
    let holes: Vec<(u16, u16)> = (2..2 * cols - 2)
        .flat_map(|x| (2..4 * rows - 2).map(move |y| (x, y)))
        .filter(|&(x, y)| !dots(x, y))
        .collect();
    assert!(
        holes.is_empty(),
        "{} unlit dots, first {:?}",
        holes.len(),
        holes.first()
    );
}
