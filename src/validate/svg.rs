//! The chart `error_vs_time.svg`, written by hand: one panel per case,
//! error against wall time on log–log axes, a marker per run (shape by
//! variant; a diverged run is a cross on the panel's top edge), and the
//! Pareto front of the runs joined by a line with its members ringed.

use super::analysis::pareto_front;
use super::{RunRecord, VARIANTS};
use std::fmt::Write;

const PANEL_W: f64 = 300.0;
const PANEL_H: f64 = 220.0;
/// Margins inside a panel: left (tick labels), right, top (title), bottom.
const MARGIN: (f64, f64, f64, f64) = (52.0, 12.0, 26.0, 38.0);
const COLUMNS: usize = 3;
const LEGEND_H: f64 = 30.0;
/// Marker colour of each variant, in the order of [`VARIANTS`].
const COLOURS: [&str; 3] = ["#1f77b4", "#d62728", "#2ca02c"];

/// A decade range [10^lo, 10^hi] covering the positive finite values.
fn decades(values: impl Iterator<Item = f64>) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v.log10());
        hi = hi.max(v.log10());
    }
    if !lo.is_finite() {
        return (-1, 0);
    }
    let (lo, hi) = (lo.floor() as i32, hi.ceil() as i32);
    if hi > lo { (lo, hi) } else { (lo, lo + 1) }
}

/// One panel's mapping from data to pixels.
struct Axes {
    left: f64,
    top: f64,
    width: f64,
    height: f64,
    x: (i32, i32),
    y: (i32, i32),
}

impl Axes {
    fn px(&self, t: f64) -> f64 {
        let f = (t.log10() - self.x.0 as f64) / (self.x.1 - self.x.0) as f64;
        self.left + f * self.width
    }
    fn py(&self, e: f64) -> f64 {
        let f = (e.log10() - self.y.0 as f64) / (self.y.1 - self.y.0) as f64;
        self.top + (1.0 - f) * self.height
    }
}

fn variant_index(name: &str) -> usize {
    VARIANTS.iter().position(|v| v.name == name).unwrap_or(0)
}

/// A marker for a run of variant `k` at (x, y) px.
fn marker(out: &mut String, k: usize, x: f64, y: f64, title: &str) {
    let colour = COLOURS[k % COLOURS.len()];
    let _ = match k {
        0 => write!(
            out,
            r#"<circle class="run" cx="{x:.1}" cy="{y:.1}" r="4" fill="{colour}"><title>{title}</title></circle>"#
        ),
        1 => write!(
            out,
            r#"<rect class="run" x="{:.1}" y="{:.1}" width="8" height="8" fill="{colour}"><title>{title}</title></rect>"#,
            x - 4.0,
            y - 4.0
        ),
        _ => write!(
            out,
            r#"<path class="run" d="M{x:.1},{:.1} l5,9 h-10 z" fill="{colour}"><title>{title}</title></path>"#,
            y - 5.0
        ),
    };
    out.push('\n');
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// One case's panel with its top-left corner at (x0, y0) px.
fn panel(out: &mut String, case: &str, runs: &[&RunRecord], x0: f64, y0: f64) {
    let axes = Axes {
        left: x0 + MARGIN.0,
        top: y0 + MARGIN.2,
        width: PANEL_W - MARGIN.0 - MARGIN.1,
        height: PANEL_H - MARGIN.2 - MARGIN.3,
        x: decades(runs.iter().map(|r| r.wall_s)),
        y: decades(runs.iter().filter_map(|r| r.error())),
    };
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" font-weight="bold">{}</text>"#,
        axes.left,
        y0 + 16.0,
        escape(case)
    );
    let _ = writeln!(
        out,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="#444"/>"##,
        axes.left, axes.top, axes.width, axes.height
    );
    for k in axes.x.0..=axes.x.1 {
        let x = axes.px(10f64.powi(k));
        let _ = writeln!(
            out,
            r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">1e{k}</text>"##,
            axes.top,
            axes.top + axes.height,
            axes.top + axes.height + 14.0
        );
    }
    for k in axes.y.0..=axes.y.1 {
        let y = axes.py(10f64.powi(k));
        let _ = writeln!(
            out,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">1e{k}</text>"##,
            axes.left,
            axes.left + axes.width,
            axes.left - 4.0,
            y + 4.0
        );
    }
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">wall time [s]</text>"#,
        axes.left + 0.5 * axes.width,
        y0 + PANEL_H - 6.0
    );
    let _ = writeln!(
        out,
        r#"<text transform="translate({:.1},{:.1}) rotate(-90)" text-anchor="middle">relative error</text>"#,
        x0 + 12.0,
        axes.top + 0.5 * axes.height
    );
    let points: Vec<(f64, f64)> = runs
        .iter()
        .map(|r| (r.wall_s, r.error().unwrap_or(f64::NAN)))
        .collect();
    let front = pareto_front(&points);
    if !front.is_empty() {
        let path: Vec<String> = front
            .iter()
            .map(|&i| format!("{:.1},{:.1}", axes.px(points[i].0), axes.py(points[i].1)))
            .collect();
        let _ = writeln!(
            out,
            r##"<polyline class="pareto" points="{}" fill="none" stroke="#ff7f0e" stroke-width="1.5"/>"##,
            path.join(" ")
        );
        for &i in &front {
            let _ = writeln!(
                out,
                r##"<circle class="front" cx="{:.1}" cy="{:.1}" r="7" fill="none" stroke="#ff7f0e" stroke-width="1.5"/>"##,
                axes.px(points[i].0),
                axes.py(points[i].1)
            );
        }
    }
    for run in runs {
        let title = format!(
            "{} l0 = {:.3} mm: {}",
            run.variant,
            1e3 * run.l0,
            run.error()
                .map_or_else(|| "diverged".to_string(), |e| format!("{e:.3e}"))
        );
        let x = axes.px(run.wall_s.max(10f64.powi(axes.x.0)));
        match run.error().filter(|e| e.is_finite() && *e > 0.0) {
            Some(e) => marker(out, variant_index(run.variant), x, axes.py(e), &title),
            None => {
                let y = axes.top + 6.0;
                let _ = writeln!(
                    out,
                    r##"<path class="run diverged" d="M{:.1},{:.1} l8,8 m0,-8 l-8,8" stroke="{}" stroke-width="2"><title>{title}</title></path>"##,
                    x - 4.0,
                    y - 4.0,
                    COLOURS[variant_index(run.variant) % COLOURS.len()]
                );
            }
        }
    }
}

/// The whole chart: one panel per case, in the order the cases first
/// appear in `records`.
pub fn chart(records: &[RunRecord]) -> String {
    let mut cases: Vec<&str> = Vec::new();
    for r in records {
        if !cases.contains(&r.case) {
            cases.push(r.case);
        }
    }
    let rows = cases.len().div_ceil(COLUMNS).max(1);
    let (width, height) = (COLUMNS as f64 * PANEL_W, rows as f64 * PANEL_H + LEGEND_H);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (k, case) in cases.iter().enumerate() {
        let runs: Vec<&RunRecord> = records.iter().filter(|r| r.case == *case).collect();
        let (col, row) = (k % COLUMNS, k / COLUMNS);
        panel(
            &mut out,
            case,
            &runs,
            col as f64 * PANEL_W,
            row as f64 * PANEL_H,
        );
    }
    let y = rows as f64 * PANEL_H + 18.0;
    let mut x = 20.0;
    for (k, v) in VARIANTS.iter().enumerate() {
        let _ = writeln!(
            out,
            r#"<g class="legend"><text x="{:.1}" y="{y:.1}">{}</text></g>"#,
            x + 10.0,
            v.name
        );
        // The legend's swatches are drawn without the "run" class.
        let swatch = match k {
            0 => format!(
                r#"<circle cx="{x:.1}" cy="{:.1}" r="4" fill="{}"/>"#,
                y - 4.0,
                COLOURS[0]
            ),
            1 => format!(
                r#"<rect x="{:.1}" y="{:.1}" width="8" height="8" fill="{}"/>"#,
                x - 4.0,
                y - 8.0,
                COLOURS[1]
            ),
            _ => format!(
                r#"<path d="M{x:.1},{:.1} l5,9 h-10 z" fill="{}"/>"#,
                y - 9.0,
                COLOURS[2]
            ),
        };
        let _ = writeln!(out, "{swatch}");
        x += 110.0;
    }
    let _ = writeln!(
        out,
        r##"<text x="{x:.1}" y="{y:.1}">orange line and rings: Pareto front (no run both faster and more accurate); x at the top: diverged</text>"##
    );
    out.push_str("</svg>\n");
    out
}
