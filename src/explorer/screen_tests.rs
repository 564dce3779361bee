//! The whole screen on a tiny synthetic scene, drawn into a `TestBackend`.

use super::keys::Controls;
use super::map::{ColourMode, View};
use super::panels::{self, Screen, number};
use super::theme::Theme;
use mps::live::DisplayClass::{self, *};
use mps::live::{RunState, Snapshot};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::style::Color;

/// A 0.4 m × 0.22 m tank, 4 mm lattice (a bit under one dot at 80 × 24): a
/// liquid column on the left with a gas pocket and one reacting gas particle
/// in it, two rows of wall particles as the floor.
fn tiny_scene() -> Snapshot {
    let mut positions = Vec::new();
    let mut classes = Vec::new();
    let at = |i: i32, j: i32| [0.002 + 0.004 * i as f32, 0.002 + 0.004 * j as f32];
    for i in 0..30 {
        for j in 0..40 {
            positions.push(at(i, j));
            classes.push(match (i, j) {
                (12, 20) => ReactingGas,
                (10..=15, 18..=23) => Gas,
                _ => Liquid,
            });
        }
    }
    for i in 0..100 {
        for j in [-1, -2] {
            positions.push(at(i, j));
            classes.push(Wall);
        }
    }
    let mut s = Snapshot::of_particles("tiny", positions, classes, [[0.0, -0.02], [0.4, 0.2]]);
    s.time = 0.125;
    s.dt = 2.5e-4;
    s.step = 500;
    s.steps_per_second = 41.5;
    s.sim_per_wall = 0.0104;
    s.cg_liquid = Some(27);
    s.max_pressure = 1234.5;
    s.state = RunState::Running;
    s.history = (0..30).map(|k| k as f32 * 0.1).collect();
    s.message = Some("wrote out/tiny/frames/dump_00000500.vtu".into());
    s
}

fn controls(s: &Snapshot) -> Controls {
    Controls {
        paused: false,
        recording: false,
        beta_at: s.beta_at,
        n0_a2: s.n0_a2,
    }
}

fn draw(s: &Snapshot, controls: &Controls, theme: Theme, help: bool, size: (u16, u16)) -> Buffer {
    let mut terminal = Terminal::new(TestBackend::new(size.0, size.1)).unwrap();
    terminal
        .draw(|frame| panels::draw(frame, &screen(s, controls, &theme, &View::default(), help)))
        .unwrap();
    terminal.backend().buffer().clone()
}

/// The screen of `s` in the kind colours.
fn screen<'a>(
    s: &'a Snapshot,
    controls: &'a Controls,
    theme: &'a Theme,
    view: &'a View,
    help: bool,
) -> Screen<'a> {
    Screen {
        snapshot: s,
        view,
        mode: ColourMode::Kind,
        theme,
        controls,
        help,
    }
}

fn text(buf: &Buffer) -> Vec<String> {
    (0..buf.area.height)
        .map(|y| {
            (0..buf.area.width)
                .map(|x| buf[(x, y)].symbol())
                .collect::<String>()
        })
        .collect()
}

#[test]
fn screen_at_80_by_24() {
    let s = tiny_scene();
    let lines = text(&draw(&s, &controls(&s), Theme::new(true), false, (80, 24)));
    let expected = include_str!("screen_80x24.txt");
    let expected: Vec<&str> = expected.lines().collect();
    assert_eq!(lines, expected, "\n{}", lines.join("\n"));
}

#[test]
fn reacting_gas_cell_is_drawn_in_its_colour() {
    let s = tiny_scene();
    let theme = Theme::new(true);
    let buf = draw(&s, &controls(&s), theme, false, (80, 24));
    let colour_of = |class: DisplayClass| theme.class(class).fg.unwrap();
    let count = |c: Color| {
        buf.content()
            .iter()
            .filter(|cell| cell.fg == c && cell.symbol() != " ")
            .count()
    };
    // One cell holds the reacting particle; the gas pocket's other cells are
    // gas. The map's inside is columns 1–48, rows 1–20 at this size.
    let map_cells = |c: Color| {
        (1..21u16)
            .flat_map(|y| (1..49u16).map(move |x| (x, y)))
            .filter(|&p| buf[p].fg == c && buf[p].symbol() != " ")
            .count()
    };
    assert_eq!(map_cells(colour_of(ReactingGas)), 1);
    assert!(map_cells(colour_of(Gas)) >= 1);
    assert!(map_cells(colour_of(Liquid)) > map_cells(colour_of(Gas)));
    assert!(count(colour_of(Wall)) >= 1);
}

#[test]
fn no_colour_draws_without_any_colour() {
    let s = tiny_scene();
    let buf = draw(&s, &controls(&s), Theme::new(false), true, (80, 24));
    for cell in buf.content() {
        assert_eq!(cell.fg, Color::Reset, "at {:?}", cell.symbol());
        assert_eq!(cell.bg, Color::Reset);
    }
}

#[test]
fn panel_shows_requested_values_and_missing_stages() {
    let s = tiny_scene();
    let mut asked = controls(&s);
    asked.beta_at = 0.84;
    asked.paused = true;
    let lines = text(&draw(&s, &asked, Theme::new(true), false, (80, 24))).join("\n");
    assert!(lines.contains("β_at     0.85 → 0.84"), "{lines}");
    assert!(lines.contains("running (pausing…)"), "{lines}");
    assert!(lines.contains("CG       liquid 27  gas –"), "{lines}");
    assert!(lines.contains("reacting 1"), "{lines}");
    // 35 gas particles and the reacting one: the gas count holds both.
    assert!(lines.contains("liq/gas  1164 / 36"), "{lines}");
    // Before the first step there is no step size.
    let mut first = tiny_scene();
    first.step = 0;
    let lines = text(&draw(
        &first,
        &controls(&first),
        Theme::new(true),
        false,
        (80, 24),
    ))
    .join("\n");
    assert!(lines.contains("Δt       –"), "{lines}");
}

#[test]
fn failure_is_shown_on_screen() {
    let mut s = tiny_scene();
    s.state = RunState::Failed("particle 7 left the domain at step 500".into());
    let lines = text(&draw(&s, &controls(&s), Theme::new(true), false, (80, 24))).join("\n");
    assert!(lines.contains("the run failed"), "{lines}");
    assert!(lines.contains("particle 7 left the domain"), "{lines}");
    assert!(lines.contains("FAILED"), "{lines}");
}

#[test]
fn any_size_draws_including_tiny_ones() {
    let s = tiny_scene();
    for size in [(80, 24), (200, 60), (40, 12), (20, 5), (1, 1)] {
        let buf = draw(&s, &controls(&s), Theme::new(true), true, size);
        assert_eq!((buf.area.width, buf.area.height), size);
    }
}

#[test]
fn numbers_keep_five_significant_digits() {
    assert_eq!(number(0.0), "0");
    assert_eq!(number(0.85), "0.85");
    assert_eq!(number(1715.3345), "1715.3");
    assert_eq!(number(10.0), "10");
    assert_eq!(number(12345.6), "12346");
    assert_eq!(number(2.5e-4), "2.50e-4");
    assert_eq!(number(3.0e6), "3.00e6");
}

#[test]
fn a_long_message_takes_the_footer_and_keeps_its_end() {
    let mut s = tiny_scene();
    let path = "/home/coastal/flume/runs/2026-12-23/breaking_wave/checkpoint";
    s.message = Some(format!("checkpoint at t = 0.0650 s in {path}"));
    let lines = text(&draw(&s, &controls(&s), Theme::new(true), false, (80, 24)));
    let footer = lines.last().unwrap().trim_end();
    assert!(!footer.contains("q quit"), "{footer}");
    assert!(footer.starts_with(" checkpoint at t"), "{footer}");
    assert!(footer.ends_with("breaking_wave/checkpoint"), "{footer}");
    assert_eq!(footer.chars().count(), 80, "{footer}");
    // A short one keeps the hint beside it.
    s.message = Some("recording stopped".into());
    let lines = text(&draw(&s, &controls(&s), Theme::new(true), false, (80, 24)));
    let footer = lines.last().unwrap().trim_end();
    assert_eq!(footer, " ? help  space pause  q quit  recording stopped");
}

#[test]
fn elided_text_keeps_its_start_and_twice_as_much_of_its_end() {
    assert_eq!(panels::elided("abcdefghij", 10), "abcdefghij");
    assert_eq!(panels::elided("abcdefghij", 7), "ab…ghij");
    assert_eq!(panels::elided("abcdefghij", 1), "…");
    assert_eq!(panels::elided("abcdefghij", 0), "");
}

#[test]
fn a_short_terminal_keeps_the_thresholds_in_the_run_panel() {
    let s = tiny_scene();
    let mut asked = controls(&s);
    asked.n0_a2 = 12.0;
    let lines = text(&draw(&s, &asked, Theme::new(true), false, (40, 12))).join("\n");
    for kept in [
        "running",
        "β_at     0.85",
        "n0^a2    10 → 12",
        "t        0.1250 s",
    ] {
        assert!(lines.contains(kept), "{kept:?} missing:\n{lines}");
    }
    // The chart gives its rows to the panel rather than squeezing it.
    assert!(!lines.contains("kinetic energy"), "{lines}");
    assert!(!lines.contains("wall/dum"), "{lines}");
    // Tall enough for the whole panel: the chart comes back below it.
    let lines = text(&draw(&s, &asked, Theme::new(true), false, (80, 21))).join("\n");
    assert!(
        lines.contains("wall/dum") && lines.contains("kinetic energy"),
        "{lines}"
    );
}

#[test]
fn the_run_panel_gives_each_height_that_many_rows_in_order() {
    let s = tiny_scene();
    let controls = controls(&s);
    let (theme, view) = (Theme::new(true), View::default());
    let screen = screen(&s, &controls, &theme, &view, false);
    let label = |line: &ratatui::text::Line| line.spans[0].content.trim().to_string();
    let all: Vec<String> = panels::stats_lines(&screen, 100)
        .iter()
        .map(label)
        .collect();
    assert_eq!(all.len(), 14, "{all:?}");
    for rows in 0..=all.len() {
        let shown: Vec<String> = panels::stats_lines(&screen, rows)
            .iter()
            .map(label)
            .collect();
        assert_eq!(shown.len(), rows, "{shown:?}");
        // A subsequence of the full panel: the order never changes.
        let mut rest = all.iter();
        assert!(shown.iter().all(|l| rest.any(|a| a == l)), "{shown:?}");
    }
    let three: Vec<String> = panels::stats_lines(&screen, 3).iter().map(label).collect();
    assert_eq!(three, ["state", "β_at", "n0^a2"]);
}
