//! The screen around the map: run panel, diagnostic chart, legend, footer,
//! and the help and failure overlays.

use super::keys::{Controls, KEY_HELP};
use super::map::{ColourMode, ParticleMap, View, scale_top};
use super::theme::{SCALE_BINS, Theme};
use mps::live::{DisplayClass, RunState, Snapshot};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph, Sparkline, Wrap};

/// Width of the side panel; the map takes the rest.
const SIDE_WIDTH: u16 = 30;
/// Rows of the run panel, borders aside.
const STATS_ROWS: u16 = 14;
/// The chart's height at the least (borders and two rows of bars).
const MIN_CHART_HEIGHT: u16 = 4;

/// Everything one frame shows.
pub struct Screen<'a> {
    pub snapshot: &'a Snapshot,
    pub view: &'a View,
    pub mode: ColourMode,
    pub theme: &'a Theme,
    /// What the interface has asked for, possibly ahead of the snapshot.
    pub controls: &'a Controls,
    pub help: bool,
}

pub fn draw(frame: &mut Frame, screen: &Screen) {
    let [main, footer] =
        Layout::vertical([Constraint::Min(3), Constraint::Length(1)]).areas(frame.area());
    let [map_column, side] =
        Layout::horizontal([Constraint::Min(10), Constraint::Length(SIDE_WIDTH)]).areas(main);
    let [map_area, legend] =
        Layout::vertical([Constraint::Min(2), Constraint::Length(1)]).areas(map_column);
    // The chart only where the whole run panel fits above it: on a short
    // terminal the tunables matter more than the history.
    let panel = STATS_ROWS + 2;
    let (stats, chart) = if side.height >= panel + MIN_CHART_HEIGHT {
        let [stats, chart] =
            Layout::vertical([Constraint::Length(panel), Constraint::Min(0)]).areas(side);
        (stats, Some(chart))
    } else {
        (side, None)
    };

    draw_map(frame, screen, map_area);
    frame.render_widget(Paragraph::new(legend_line(screen)), legend);
    draw_stats(frame, screen, stats);
    if let Some(chart) = chart {
        draw_chart(frame, screen, chart);
    }
    frame.render_widget(
        Paragraph::new(footer_line(screen, footer.width as usize)),
        footer,
    );
    if let RunState::Failed(why) = &screen.snapshot.state {
        draw_failure(frame, screen, why, map_area);
    }
    if screen.help {
        draw_help(frame, screen.theme, main);
    }
}

fn draw_map(frame: &mut Frame, screen: &Screen, area: Rect) {
    let s = screen.snapshot;
    let title = format!(
        " {} · {} · zoom {:.2} ",
        s.scene,
        screen.mode.name(),
        screen.view.zoom
    );
    let block = Block::bordered().title(Span::styled(title, screen.theme.accent()));
    let inner = block.inner(area);
    frame.render_widget(block, area);
    frame.render_widget(
        ParticleMap {
            snapshot: s,
            view: screen.view,
            mode: screen.mode,
            theme: screen.theme,
        },
        inner,
    );
}

/// The colour key under the map: one sample glyph per class, or the value scale.
pub fn legend_line(screen: &Screen) -> Line<'static> {
    let theme = screen.theme;
    let mut spans = Vec::new();
    if screen.mode == ColourMode::Kind {
        for class in DisplayClass::ALL {
            spans.push(Span::styled("⣿", theme.class(class)));
            spans.push(Span::raw(format!(" {}  ", class.name())));
        }
    } else {
        let top = scale_top(screen.snapshot, screen.mode);
        spans.push(Span::raw(format!(
            "{} [{}], cell max: 0 ",
            screen.mode.name(),
            screen.mode.unit()
        )));
        for bin in 0..SCALE_BINS {
            spans.push(Span::styled("⣿", theme.scale(bin)));
        }
        spans.push(Span::raw(format!(" {}", number(top as f64))));
    }
    Line::from(spans)
}

/// A number with about five significant digits, in at most 9 characters.
pub fn number(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !(1e-2..1e5).contains(&v.abs()) {
        return format!("{v:.2e}");
    }
    let decimals = (4 - v.abs().log10().floor() as i32).max(0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

fn row(label: &str, value: String) -> Line<'static> {
    Line::from(vec![Span::raw(format!("{label:<9}")), Span::raw(value)])
}

/// The run panel's rows that fit in `rows` lines, in their order: when
/// not all fit, those of least rank stay (the state, then the two
/// thresholds the panel is there to tune, then time and the gas that
/// reacts), so that a terminal over SSH too short for the panel still
/// shows β_at and n0^a2.
pub fn stats_lines(screen: &Screen, rows: usize) -> Vec<Line<'static>> {
    let ranked = ranked_stats(screen);
    debug_assert_eq!(ranked.len(), usize::from(STATS_ROWS));
    let mut ranks: Vec<u8> = ranked.iter().map(|(rank, _)| *rank).collect();
    ranks.sort_unstable();
    let cut = ranks.get(rows).copied().unwrap_or(u8::MAX);
    ranked
        .into_iter()
        .filter(|(rank, _)| *rank < cut)
        .map(|(_, line)| line)
        .collect()
}

/// Every row of the run panel with its rank (0 is kept longest; ranks
/// are distinct).
fn ranked_stats(screen: &Screen) -> Vec<(u8, Line<'static>)> {
    let s = screen.snapshot;
    let theme = screen.theme;
    let c = screen.controls;
    let state_style = match s.state {
        RunState::Failed(_) => theme.alarm(),
        _ => theme.accent(),
    };
    let mut state = vec![
        Span::raw(format!("{:<9}", "state")),
        Span::styled(s.state.label(), state_style),
    ];
    if s.state == RunState::Running && c.paused {
        state.push(Span::raw(" (pausing…)"));
    }
    if s.recording {
        state.push(Span::styled(" ● rec", theme.alarm()));
    }
    let gas_cg = s.cg_gas.map_or("–".to_string(), |n| n.to_string());
    let liquid_cg = s.cg_liquid.map_or("–".to_string(), |n| n.to_string());
    // A request the solver will no longer apply is not shown as pending.
    let live = s.state.is_live();
    let pending = |asked: f64, now: f64| {
        if asked == now || !live {
            String::new()
        } else {
            format!(" → {}", number(asked))
        }
    };
    let n = |class| s.counts.get(class);
    vec![
        (0, Line::from(state)),
        (3, row("t", format!("{:.4} s", s.time))),
        // No step taken yet: no step size to show.
        (
            10,
            row(
                "Δt",
                if s.step == 0 {
                    "–".to_string()
                } else {
                    format!("{:.2e} s", s.dt)
                },
            ),
        ),
        (12, row("step", s.step.to_string())),
        (5, row("steps/s", format!("{:.1}", s.steps_per_second))),
        (11, row("sim/wall", format!("{:.4}", s.sim_per_wall))),
        // The gas count holds the reacting gas, the next row's part of it,
        // so that gas turning reacting does not read as gas lost.
        (
            6,
            row(
                "liq/gas",
                format!(
                    "{} / {}",
                    n(DisplayClass::Liquid),
                    n(DisplayClass::Gas) + n(DisplayClass::ReactingGas)
                ),
            ),
        ),
        (4, row("reacting", n(DisplayClass::ReactingGas).to_string())),
        (
            13,
            row(
                "wall/dum",
                format!("{} / {}", n(DisplayClass::Wall), n(DisplayClass::Dummy)),
            ),
        ),
        (7, row("CG", format!("liquid {liquid_cg}  gas {gas_cg}"))),
        (8, row("p max", format!("{} Pa", number(s.max_pressure)))),
        (
            1,
            row(
                "β_at",
                format!("{}{}", number(s.beta_at), pending(c.beta_at, s.beta_at)),
            ),
        ),
        (
            2,
            row(
                "n0^a2",
                format!("{}{}", number(s.n0_a2), pending(c.n0_a2, s.n0_a2)),
            ),
        ),
        (9, row("coupling", s.coupling.to_string())),
    ]
}

fn draw_stats(frame: &mut Frame, screen: &Screen, area: Rect) {
    let block = Block::bordered().title(" run ");
    let rows = block.inner(area).height as usize;
    frame.render_widget(Paragraph::new(stats_lines(screen, rows)).block(block), area);
}

fn draw_chart(frame: &mut Frame, screen: &Screen, area: Rect) {
    let s = screen.snapshot;
    let top = s.history.iter().copied().fold(0.0f32, f32::max);
    // The sparkline takes integers: scale to 0..=1000 of the largest value.
    let data: Vec<u64> = s
        .history
        .iter()
        .map(|&v| {
            if top > 0.0 {
                (v.max(0.0) / top * 1000.0) as u64
            } else {
                0
            }
        })
        .collect();
    let last = s.history.last().copied().unwrap_or(0.0);
    let block = Block::bordered()
        .title(format!(" {} ", s.history_label))
        .title_bottom(format!(
            " now {} max {} ",
            number(last as f64),
            number(top as f64)
        ));
    let inner = block.inner(area);
    // The newest samples at the right edge.
    let shown = &data[data.len().saturating_sub(inner.width as usize)..];
    frame.render_widget(
        Sparkline::default()
            .block(block)
            .data(shown)
            .max(1000)
            .style(screen.theme.class(DisplayClass::Liquid)),
        area,
    );
}

/// The key hint, and the run's latest message after it. A message the
/// width cannot hold with the hint takes the line alone, and one that
/// does not fit at all loses its middle, not its end (where a message
/// names the file written).
fn footer_line(screen: &Screen, width: usize) -> Line<'static> {
    const HINT: &str = " ? help  space pause  q quit ";
    let hint = Span::styled(HINT, screen.theme.muted());
    let Some(message) = &screen.snapshot.message else {
        return Line::from(hint);
    };
    let message = format!(" {message}");
    let length = message.chars().count();
    if HINT.chars().count() + length <= width {
        return Line::from(vec![hint, Span::raw(message)]);
    }
    Line::from(Span::raw(elided(&message, width)))
}

/// `text` in at most `width` characters: whole if it fits, else its start
/// and its end (twice as long) joined by "…".
pub fn elided(text: &str, width: usize) -> String {
    let chars: Vec<char> = text.chars().collect();
    if chars.len() <= width {
        return text.to_string();
    }
    if width == 0 {
        return String::new();
    }
    let head = (width - 1) / 3;
    let tail = width - 1 - head;
    let mut out: String = chars[..head].iter().collect();
    out.push('…');
    out.extend(&chars[chars.len() - tail..]);
    out
}

fn overlay(area: Rect, width: u16, height: u16) -> Rect {
    area.centered(
        Constraint::Length(width.min(area.width)),
        Constraint::Length(height.min(area.height)),
    )
}

fn draw_failure(frame: &mut Frame, screen: &Screen, why: &str, area: Rect) {
    let theme = screen.theme;
    let popup = overlay(area, 56, 10);
    let mut text = vec![
        Line::from(Span::styled(why.to_string(), Style::new())),
        Line::default(),
    ];
    if let Some(kept) = &screen.snapshot.message {
        text.push(Line::from(kept.clone()));
    }
    text.push(Line::from("v dumps the last state, q quits"));
    frame.render_widget(Clear, popup);
    frame.render_widget(
        Paragraph::new(text)
            .wrap(Wrap { trim: true })
            .block(Block::bordered().title(Span::styled(" the run failed ", theme.alarm()))),
        popup,
    );
}

fn draw_help(frame: &mut Frame, theme: &Theme, area: Rect) {
    let lines: Vec<Line> = KEY_HELP
        .iter()
        .map(|(key, what)| {
            Line::from(vec![
                Span::styled(format!(" {key:<10}"), theme.accent()),
                Span::raw(*what),
            ])
        })
        .collect();
    let popup = overlay(area, 56, lines.len() as u16 + 2);
    frame.render_widget(Clear, popup);
    frame.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" keys (? closes) ")),
        popup,
    );
}
