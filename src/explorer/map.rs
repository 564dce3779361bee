//! The particle map: particles rasterised onto braille dots, 2 × 4 per cell.
//!
//! A terminal cell is about twice as tall as wide, so with 2 dots across and
//! 4 down the dots are square, and one scale (metres per dot) for both axes
//! keeps the aspect ratio. A cell shows one colour: in kind mode the class
//! that wins by [`PRECEDENCE`] among the particles in it; in pressure and
//! speed modes the largest value of the fluid particles in it (peaks such as
//! an impact pressure must not be averaged away), walls keeping their kind
//! colour.

use super::theme::{SCALE_BINS, Theme};
use mps::live::{DisplayClass, Snapshot};
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::widgets::Widget;

/// Which class colours a cell holding several: the rare and interesting
/// first. Reacting gas is what the coupling acts on, gas pockets are what an
/// engineer looks for inside the liquid, and walls and dummies only frame the
/// flow.
pub const PRECEDENCE: [DisplayClass; 5] = [
    DisplayClass::ReactingGas,
    DisplayClass::Gas,
    DisplayClass::Liquid,
    DisplayClass::Wall,
    DisplayClass::Dummy,
];

/// The class that colours a cell holding the classes in `present` (bit
/// `class as u8`); `None` for an empty cell.
pub fn winning_class(present: u8) -> Option<DisplayClass> {
    PRECEDENCE
        .into_iter()
        .find(|&c| present & (1 << c as u8) != 0)
}

/// Braille bit of the dot in column `x` (0–1) and row `y` (0–3) of a cell.
const DOT_BITS: [[u8; 2]; 4] = [[0x01, 0x08], [0x02, 0x10], [0x04, 0x20], [0x40, 0x80]];

/// The braille character with the dots of `bits` raised.
pub fn braille(bits: u8) -> char {
    char::from_u32(0x2800 + bits as u32).expect("U+2800..=U+28FF are characters")
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColourMode {
    Kind,
    Pressure,
    Speed,
}

impl ColourMode {
    pub fn next(self) -> ColourMode {
        match self {
            ColourMode::Kind => ColourMode::Pressure,
            ColourMode::Pressure => ColourMode::Speed,
            ColourMode::Speed => ColourMode::Kind,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ColourMode::Kind => "kind",
            ColourMode::Pressure => "pressure",
            ColourMode::Speed => "speed",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            ColourMode::Kind => "",
            ColourMode::Pressure => "Pa",
            ColourMode::Speed => "m/s",
        }
    }

    fn values(self, snapshot: &Snapshot) -> Option<&[f32]> {
        match self {
            ColourMode::Kind => None,
            ColourMode::Pressure => Some(&snapshot.pressure),
            ColourMode::Speed => Some(&snapshot.speed),
        }
    }
}

/// The top of the value scale: the largest value over fluid particles (the
/// scale starts at 0, pressures being gauge and clamped at 0 by the solver).
pub fn scale_top(snapshot: &Snapshot, mode: ColourMode) -> f32 {
    let Some(values) = mode.values(snapshot) else {
        return 0.0;
    };
    values
        .iter()
        .zip(&snapshot.classes)
        .filter(|(_, c)| c.is_fluid())
        .map(|(&v, _)| v)
        .fold(0.0, f32::max)
}

/// Bin of `value` on a scale from 0 to `top`.
pub fn scale_bin(value: f32, top: f32) -> usize {
    if !(top > 0.0 && value > 0.0) {
        return 0;
    }
    ((value / top * SCALE_BINS as f32) as usize).min(SCALE_BINS - 1)
}

/// Zoom and pan. `offset` is the view centre's shift from the domain centre
/// in domain widths and heights, so it does not depend on the terminal size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub zoom: f32,
    pub offset: [f32; 2],
}

impl Default for View {
    fn default() -> Self {
        View {
            zoom: 1.0,
            offset: [0.0, 0.0],
        }
    }
}

impl View {
    pub const ZOOM_STEP: f32 = 1.25;
    pub const ZOOM_RANGE: (f32, f32) = (0.25, 64.0);
    /// A pan moves by this fraction of what is visible.
    pub const PAN_STEP: f32 = 0.1;

    pub fn zoom_by(&mut self, factor: f32) {
        let (lo, hi) = Self::ZOOM_RANGE;
        self.zoom = (self.zoom * factor).clamp(lo, hi);
    }

    /// Pans by `dx`, `dy` steps (right and up positive).
    pub fn pan(&mut self, dx: f32, dy: f32) {
        self.offset[0] += dx * Self::PAN_STEP / self.zoom;
        self.offset[1] += dy * Self::PAN_STEP / self.zoom;
    }
}

/// Maps metres to dots of an area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Metres at the centre of the area.
    centre: [f32; 2],
    /// Dots per metre, the same on both axes.
    scale: f32,
    /// Dots across and down.
    dots: [f32; 2],
}

impl Transform {
    pub fn new(bounds: [[f32; 2]; 2], view: &View, cols: u16, rows: u16) -> Transform {
        let [lo, hi] = bounds;
        let size = [(hi[0] - lo[0]).max(1e-9), (hi[1] - lo[1]).max(1e-9)];
        let dots = [2.0 * cols as f32, 4.0 * rows as f32];
        let fit = (dots[0] / size[0]).min(dots[1] / size[1]);
        Transform {
            centre: [
                0.5 * (lo[0] + hi[0]) + view.offset[0] * size[0],
                0.5 * (lo[1] + hi[1]) + view.offset[1] * size[1],
            ],
            scale: fit * view.zoom,
            dots,
        }
    }

    /// The dot a point falls on, if inside the area.
    #[cfg(test)]
    pub fn dot(&self, p: [f32; 2]) -> Option<(u32, u32)> {
        self.dot_shifted(p, 0.0, 0.0)
    }

    /// The dot `dx`, `dy` dots right and down of the point `p`, if inside.
    fn dot_shifted(&self, p: [f32; 2], dx: f32, dy: f32) -> Option<(u32, u32)> {
        let x = (p[0] - self.centre[0]) * self.scale + 0.5 * self.dots[0] + dx;
        let y = (self.centre[1] - p[1]) * self.scale + 0.5 * self.dots[1] + dy;
        let inside = x >= 0.0 && y >= 0.0 && x < self.dots[0] && y < self.dots[1];
        inside.then_some((x as u32, y as u32))
    }

    /// Side, in dots, of the square a particle of spacing `l0` covers: one
    /// dot when particles are denser than dots; otherwise enough dots (its
    /// spacing and [`FOOTPRINT_SLACK`], rounded up) that a lattice reads as a
    /// solid body instead of a sparse grid or a moiré, at the cost of a free
    /// surface up to one dot fatter. Capped, so drawing stays cheap at any
    /// zoom.
    pub fn footprint(&self, l0: f32) -> u32 {
        ((l0 * self.scale + FOOTPRINT_SLACK).ceil() as u32).clamp(1, MAX_FOOTPRINT)
    }
}

/// Dots added to a particle's spacing before rounding up its square: with
/// the spacing just under a dot, one dot each left holes wherever the flow
/// had moved the particles off the lattice (the dam break at 120 × 40,
/// 0.93 dots a spacing, drew its water striped).
const FOOTPRINT_SLACK: f32 = 0.3;

/// Largest side of a particle's square of dots.
const MAX_FOOTPRINT: u32 = 8;

/// The map widget for one snapshot.
pub struct ParticleMap<'a> {
    pub snapshot: &'a Snapshot,
    pub view: &'a View,
    pub mode: ColourMode,
    pub theme: &'a Theme,
}

/// Per-cell accumulation of one rasterisation.
struct Cells {
    dots: Vec<u8>,
    present: Vec<u8>,
    peak: Vec<f32>,
}

impl Cells {
    /// Lights dot (`x`, `y`) for a particle of `class` carrying `value`.
    fn mark(&mut self, x: usize, y: usize, cols: usize, class: DisplayClass, value: Option<f32>) {
        let cell = (y / 4) * cols + x / 2;
        self.dots[cell] |= DOT_BITS[y % 4][x % 2];
        self.present[cell] |= 1 << class as u8;
        if let Some(v) = value {
            self.peak[cell] = self.peak[cell].max(v);
        }
    }
}

impl Widget for ParticleMap<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        if area.is_empty() {
            return;
        }
        let (cols, rows) = (area.width as usize, area.height as usize);
        let transform = Transform::new(self.snapshot.bounds, self.view, area.width, area.height);
        let values = self.mode.values(self.snapshot);
        let mut cells = Cells {
            dots: vec![0; cols * rows],
            present: vec![0; cols * rows],
            peak: vec![f32::NEG_INFINITY; cols * rows],
        };
        let s = self.snapshot;
        let side = transform.footprint(s.spacing);
        let offsets: Vec<f32> = (0..side)
            .map(|k| k as f32 - 0.5 * (side - 1) as f32)
            .collect();
        for (i, (&p, &class)) in s.positions.iter().zip(&s.classes).enumerate() {
            let value = values.filter(|_| class.is_fluid()).map(|v| v[i]);
            for &dy in &offsets {
                for &dx in &offsets {
                    if let Some((x, y)) = transform.dot_shifted(p, dx, dy) {
                        cells.mark(x as usize, y as usize, cols, class, value);
                    }
                }
            }
        }
        let top = scale_top(s, self.mode);
        for row in 0..rows {
            for col in 0..cols {
                let i = row * cols + col;
                let Some(class) = winning_class(cells.present[i]) else {
                    continue;
                };
                let style = if cells.peak[i].is_finite() {
                    self.theme.scale(scale_bin(cells.peak[i], top))
                } else {
                    self.theme.class(class)
                };
                buf[(area.x + col as u16, area.y + row as u16)]
                    .set_char(braille(cells.dots[i]))
                    .set_style(style);
            }
        }
    }
}

#[cfg(test)]
#[path = "map_tests.rs"]
mod tests;
