//! VTK UnstructuredGrid (.vtu) frames, and a strict reader for them.
//!
//! A frame is the VTK XML serial UnstructuredGrid format (`version="1.0"`,
//! `header_type="UInt64"`): every particle is one `VTK_VERTEX` cell, points
//! are `Float64` with z = 0 (ParaView has no 2D point type), and each
//! [`PointData`] becomes one `DataArray`.
//!
//! Two encodings, chosen by [`VtkFormat`]:
//! - `Binary`: inline `format="binary"`, i.e. base64 of the raw little-endian
//!   values, preceded by a separately base64-encoded UInt64 byte count (VTK
//!   decodes the count on its own, so it must be padded on its own).
//! - `Ascii`: whitespace-separated text, every float printed with the shortest
//!   digits that read back to the same bits.
//!
//! The whole file is built in one growing `Vec<u8>` (no allocation per value)
//! and written with a single `write_all` through
//! [`write_atomically`].
//!
//! [`read_vtu`] reads back exactly what [`write_vtu`] produces (either format)
//! and rejects anything else: it is meant for tests and checkpoint tooling, not
//! as a general VTK reader.

use super::atomic::write_atomically;
use super::xml::{self, bad};
use crate::particles::Vec2;
use std::fmt;
use std::io::{self, Write};
use std::path::Path;

/// Encoding of the data arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VtkFormat {
    /// Base64-encoded raw binary (the default; compact, exact).
    Binary,
    /// Human-readable ASCII.
    Ascii,
}

/// One point-data array of a frame: a name and one value per point.
pub enum PointData<'a> {
    /// `Float64`, one component.
    Scalar(&'a str, &'a [f64]),
    /// `Float64`, three components (z written as 0).
    Vector(&'a str, &'a [Vec2]),
    /// `Int32`, one component.
    Int(&'a str, &'a [i32]),
    /// `UInt32`, one component.
    UInt(&'a str, &'a [u32]),
}

impl PointData<'_> {
    fn name(&self) -> &str {
        match self {
            PointData::Scalar(n, _)
            | PointData::Vector(n, _)
            | PointData::Int(n, _)
            | PointData::UInt(n, _) => n,
        }
    }

    fn len(&self) -> usize {
        match self {
            PointData::Scalar(_, v) => v.len(),
            PointData::Vector(_, v) => v.len(),
            PointData::Int(_, v) => v.len(),
            PointData::UInt(_, v) => v.len(),
        }
    }
}

/// `VTK_VERTEX`, the cell type of a single point.
const VTK_VERTEX: u8 = 1;

/// Writes the points as `VTK_VERTEX` cells with the given point data.
///
/// Fails with `InvalidInput` (before touching the file system) if an array's
/// length differs from `positions.len()`, two arrays share a name, or a name
/// holds a character XML cannot carry.
pub fn write_vtu(
    path: &Path,
    positions: &[Vec2],
    data: &[PointData<'_>],
    format: VtkFormat,
) -> io::Result<()> {
    VtuWriter::new().write(path, positions, data, format)
}

/// A frame writer that keeps its buffers between frames, so that a run writing
/// hundreds of frames allocates them once.
#[derive(Debug, Default)]
pub struct VtuWriter {
    /// The file being built.
    out: Vec<u8>,
    /// Raw little-endian bytes of the array being encoded (binary format).
    raw: Vec<u8>,
}

impl VtuWriter {
    /// A writer with empty buffers (they grow on first use).
    pub fn new() -> Self {
        Self::default()
    }

    /// Same as [`write_vtu`], reusing this writer's buffers.
    pub fn write(
        &mut self,
        path: &Path,
        positions: &[Vec2],
        data: &[PointData<'_>],
        format: VtkFormat,
    ) -> io::Result<()> {
        self.encode(positions, data, format)?;
        let bytes = &self.out;
        write_atomically(path, |w| w.write_all(bytes))
    }

    /// Builds the whole file into `self.out`.
    fn encode(
        &mut self,
        positions: &[Vec2],
        data: &[PointData<'_>],
        format: VtkFormat,
    ) -> io::Result<()> {
        let n = positions.len();
        for (i, d) in data.iter().enumerate() {
            if d.len() != n {
                return Err(invalid(format!(
                    "point data `{}` has {} values for {} points",
                    d.name(),
                    d.len(),
                    n
                )));
            }
            xml::check_text(d.name())?;
            if data[..i].iter().any(|e| e.name() == d.name()) {
                return Err(invalid(format!("point data `{}` given twice", d.name())));
            }
        }

        self.out.clear();
        // Rough size so that the buffer grows at most once or twice.
        let per_point = 3 * 8 + data.len() * 24 + 17;
        let guess = match format {
            VtkFormat::Binary => per_point * n * 4 / 3,
            VtkFormat::Ascii => per_point * n * 2,
        };
        self.out.reserve(guess + 1024);

        let o = &mut self.out;
        o.extend_from_slice(
            b"<?xml version=\"1.0\"?>\n\
              <VTKFile type=\"UnstructuredGrid\" version=\"1.0\" \
              byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
              <UnstructuredGrid>\n",
        );
        put(
            o,
            format_args!("<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n"),
        );
        o.extend_from_slice(b"<PointData>\n");
        for d in data {
            let (ty, comps) = match d {
                PointData::Scalar(..) => ("Float64", 1),
                PointData::Vector(..) => ("Float64", 3),
                PointData::Int(..) => ("Int32", 1),
                PointData::UInt(..) => ("UInt32", 1),
            };
            self.open_array(ty, d.name(), Some(comps), format);
            match *d {
                PointData::Scalar(_, v) => {
                    self.body(format, v, 8, |b, x| b.extend_from_slice(&x.to_le_bytes()))
                }
                PointData::Vector(_, v) => self.body(format, v, 24, |b, p| {
                    b.extend_from_slice(&p.x.to_le_bytes());
                    b.extend_from_slice(&p.y.to_le_bytes());
                    b.extend_from_slice(&0f64.to_le_bytes());
                }),
                PointData::Int(_, v) => {
                    self.body(format, v, 4, |b, x| b.extend_from_slice(&x.to_le_bytes()))
                }
                PointData::UInt(_, v) => {
                    self.body(format, v, 4, |b, x| b.extend_from_slice(&x.to_le_bytes()))
                }
            }
        }
        self.out.extend_from_slice(b"</PointData>\n<Points>\n");
        self.open_array("Float64", "Points", Some(3), format);
        self.body(format, positions, 24, |b, p| {
            b.extend_from_slice(&p.x.to_le_bytes());
            b.extend_from_slice(&p.y.to_le_bytes());
            b.extend_from_slice(&0f64.to_le_bytes());
        });
        self.out.extend_from_slice(b"</Points>\n<Cells>\n");
        // Cell i is the single point i: connectivity 0..n, offsets 1..=n.
        let ids = 0..n as i64;
        self.open_array("Int64", "connectivity", None, format);
        self.body_iter(format, ids.clone(), n, 8, |b, i| {
            b.extend_from_slice(&i.to_le_bytes())
        });
        self.open_array("Int64", "offsets", None, format);
        self.body_iter(format, ids.map(|i| i + 1), n, 8, |b, i| {
            b.extend_from_slice(&i.to_le_bytes())
        });
        self.open_array("UInt8", "types", None, format);
        self.body_iter(format, std::iter::repeat_n(VTK_VERTEX, n), n, 1, |b, t| {
            b.push(t)
        });
        self.out.extend_from_slice(
            b"</Cells>\n\
              </Piece>\n\
              </UnstructuredGrid>\n\
              </VTKFile>\n",
        );
        Ok(())
    }

    fn open_array(&mut self, ty: &str, name: &str, comps: Option<usize>, format: VtkFormat) {
        let o = &mut self.out;
        put(o, format_args!("<DataArray type=\"{ty}\" Name=\""));
        xml::escape_into(o, name);
        o.push(b'"');
        if let Some(c) = comps {
            put(o, format_args!(" NumberOfComponents=\"{c}\""));
        }
        o.extend_from_slice(match format {
            VtkFormat::Binary => b" format=\"binary\">\n",
            VtkFormat::Ascii => b" format=\"ascii\">\n",
        });
    }

    /// Writes the body of a `DataArray` of `values` and closes it; `bytes`
    /// is the size of one value's raw encoding, `raw` appends it.
    fn body<T: AsciiValue + Copy>(
        &mut self,
        format: VtkFormat,
        values: &[T],
        bytes: usize,
        raw: impl Fn(&mut Vec<u8>, T),
    ) {
        self.body_iter(format, values.iter().copied(), values.len(), bytes, raw)
    }

    fn body_iter<T: AsciiValue>(
        &mut self,
        format: VtkFormat,
        values: impl Iterator<Item = T>,
        count: usize,
        bytes: usize,
        raw: impl Fn(&mut Vec<u8>, T),
    ) {
        match format {
            VtkFormat::Binary => {
                self.raw.clear();
                self.raw.reserve(count * bytes);
                for v in values {
                    raw(&mut self.raw, v);
                }
                // The count is encoded (and padded) on its own: VTK decodes
                // the header before, and separately from, the data.
                let header = (self.raw.len() as u64).to_le_bytes();
                base64_encode(&mut self.out, &header);
                base64_encode(&mut self.out, &self.raw);
                self.out.push(b'\n');
            }
            VtkFormat::Ascii => {
                // A handful of values per line keeps the file readable.
                let per_line = T::PER_LINE;
                for (i, v) in values.enumerate() {
                    if i > 0 {
                        self.out.push(if i % per_line == 0 { b'\n' } else { b' ' });
                    }
                    v.write_ascii(&mut self.out);
                }
                if count > 0 {
                    self.out.push(b'\n');
                }
            }
        }
        self.out.extend_from_slice(b"</DataArray>\n");
    }
}

/// A value as it is printed in an ASCII `DataArray`.
trait AsciiValue {
    /// Values (tuples, for vectors) per line.
    const PER_LINE: usize;
    fn write_ascii(self, out: &mut Vec<u8>);
}

impl AsciiValue for f64 {
    const PER_LINE: usize = 6;
    fn write_ascii(self, out: &mut Vec<u8>) {
        put(out, format_args!("{}", RoundTrip(self)));
    }
}

impl AsciiValue for Vec2 {
    const PER_LINE: usize = 1;
    fn write_ascii(self, out: &mut Vec<u8>) {
        put(
            out,
            format_args!("{} {} 0", RoundTrip(self.x), RoundTrip(self.y)),
        );
    }
}

macro_rules! ascii_int {
    ($($t:ty),*) => {$(
        impl AsciiValue for $t {
            const PER_LINE: usize = 12;
            fn write_ascii(self, out: &mut Vec<u8>) {
                put(out, format_args!("{}", self));
            }
        }
    )*};
}
ascii_int!(i32, u32, i64, u8);

/// Appends formatted text to a byte buffer.
fn put(out: &mut Vec<u8>, args: fmt::Arguments<'_>) {
    // Writing into a Vec cannot fail; the formatting impls used here never
    // return an error either.
    out.write_fmt(args)
        .expect("formatting into a Vec<u8> does not fail");
}

/// Displays an `f64` so that parsing the text gives back the same value
/// (`-0` keeps its sign; non-finite values print as `nan`, `inf`, `-inf`).
///
/// Rust's `{}` and `{:e}` both print the shortest digits that round-trip;
/// plain `{}` is used for ordinary magnitudes because it reads better
/// (`0.25`, not `2.5e-1`), and `{:e}` for tiny or huge ones, where `{}` would
/// spell out hundreds of zeros.
pub(crate) struct RoundTrip(pub f64);

impl fmt::Display for RoundTrip {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x.is_nan() {
            f.write_str("nan")
        } else if x.is_infinite() {
            f.write_str(if x > 0.0 { "inf" } else { "-inf" })
        } else if x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Appends the standard (RFC 4648, padded) base64 encoding of `bytes`.
fn base64_encode(out: &mut Vec<u8>, bytes: &[u8]) {
    let full = bytes.len() / 3;
    let start = out.len();
    // Size the output once and fill it in place: pushing four bytes at a
    // time costs a capacity check per group, which is most of the time.
    out.resize(start + bytes.len().div_ceil(3) * 4, b'=');
    let dst = &mut out[start..];
    let sym = |v: u32, shift: u32| B64[((v >> shift) & 63) as usize];
    for (d, c) in dst.chunks_exact_mut(4).zip(bytes.chunks_exact(3)) {
        let v = (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]);
        d.copy_from_slice(&[sym(v, 18), sym(v, 12), sym(v, 6), sym(v, 0)]);
    }
    let tail = &bytes[full * 3..];
    if !tail.is_empty() {
        let d = &mut dst[full * 4..];
        let v = (u32::from(tail[0]) << 16) | (u32::from(*tail.get(1).unwrap_or(&0)) << 8);
        d[0] = sym(v, 18);
        d[1] = sym(v, 12);
        if tail.len() == 2 {
            d[2] = sym(v, 6);
        }
        // The rest stays `=` padding.
    }
}

/// Decodes padded base64 (length a multiple of 4, `=` only at the very end),
/// appending to `out`.
fn base64_decode(text: &[u8], out: &mut Vec<u8>) -> io::Result<()> {
    fn sextet(c: u8) -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    }
    if !text.len().is_multiple_of(4) {
        return Err(bad("base64 text length is not a multiple of 4"));
    }
    out.reserve(text.len() / 4 * 3);
    let quads = text.len() / 4;
    for (q, c) in text.chunks_exact(4).enumerate() {
        let last = q + 1 == quads;
        let pad = match (c[2], c[3]) {
            (b'=', b'=') if last => 2,
            (_, b'=') if last => 1,
            _ => 0,
        };
        let mut v = 0u32;
        for &ch in &c[..4 - pad] {
            let s = sextet(ch).ok_or_else(|| bad("invalid character in base64 data"))?;
            v = (v << 6) | s;
        }
        v <<= 6 * pad as u32;
        let b = v.to_be_bytes();
        out.extend_from_slice(&b[1..4 - pad]);
    }
    Ok(())
}

/// A frame read back by [`read_vtu`].
#[derive(Clone, Debug, PartialEq)]
pub struct VtuFrame {
    /// Point positions (z, which must be 0 in the file, dropped).
    pub positions: Vec<Vec2>,
    /// Point-data arrays in file order, with their names.
    pub arrays: Vec<(String, VtuArray)>,
}

/// The values of one point-data array read back, by the [`PointData`] variant
/// that wrote it.
#[derive(Clone, Debug, PartialEq)]
pub enum VtuArray {
    Scalar(Vec<f64>),
    Vector(Vec<Vec2>),
    Int(Vec<i32>),
    UInt(Vec<u32>),
}

impl VtuFrame {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the frame has no points.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The array called `name`.
    pub fn array(&self, name: &str) -> Option<&VtuArray> {
        self.arrays.iter().find(|(n, _)| n == name).map(|(_, a)| a)
    }

    /// The `Float64` one-component array called `name`.
    pub fn scalar(&self, name: &str) -> Option<&[f64]> {
        match self.array(name)? {
            VtuArray::Scalar(v) => Some(v),
            _ => None,
        }
    }

    /// The vector array called `name`.
    pub fn vector(&self, name: &str) -> Option<&[Vec2]> {
        match self.array(name)? {
            VtuArray::Vector(v) => Some(v),
            _ => None,
        }
    }

    /// The `Int32` array called `name`.
    pub fn int(&self, name: &str) -> Option<&[i32]> {
        match self.array(name)? {
            VtuArray::Int(v) => Some(v),
            _ => None,
        }
    }

    /// The `UInt32` array called `name`.
    pub fn uint(&self, name: &str) -> Option<&[u32]> {
        match self.array(name)? {
            VtuArray::UInt(v) => Some(v),
            _ => None,
        }
    }
}

/// Reads a frame written by [`write_vtu`] (binary or ASCII).
///
/// Strict: malformed XML, an unknown element or attribute, compression,
/// appended data, big-endian data, cells other than one vertex per point,
/// a nonzero z, or a count that does not match all fail with `InvalidData`.
pub fn read_vtu(path: &Path) -> io::Result<VtuFrame> {
    let text = std::fs::read_to_string(path)?;
    parse_vtu(&text).map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}

/// Parses the text of a .vtu file; see [`read_vtu`].
pub fn parse_vtu(text: &str) -> io::Result<VtuFrame> {
    let root = xml::parse(text)?;
    root.expect_name("VTKFile")?;
    root.check_attrs(&["type", "version", "byte_order", "header_type"])?;
    if root.require("type")? != "UnstructuredGrid" {
        return Err(bad("VTKFile type is not UnstructuredGrid"));
    }
    if !matches!(root.require("version")?, "0.1" | "1.0") {
        return Err(bad("unsupported VTKFile version"));
    }
    if root.require("byte_order")? != "LittleEndian" {
        return Err(bad("byte_order is not LittleEndian"));
    }
    let header = match root.attr("header_type") {
        None | Some("UInt32") => Header::U32,
        Some("UInt64") => Header::U64,
        Some(_) => return Err(bad("unsupported header_type")),
    };
    let grid = root.only_child("UnstructuredGrid")?;
    grid.check_attrs(&[])?;
    let piece = grid.only_child("Piece")?;
    piece.check_attrs(&["NumberOfPoints", "NumberOfCells"])?;
    piece.no_text()?;
    let n: usize = parse_num(piece.require("NumberOfPoints")?)?;
    let cells: usize = parse_num(piece.require("NumberOfCells")?)?;
    if cells != n {
        return Err(bad("NumberOfCells differs from NumberOfPoints"));
    }

    let (mut point_data, mut points, mut cells) = (None, None, None);
    for child in &piece.children {
        let slot = match child.name.as_str() {
            "PointData" => &mut point_data,
            "Points" => &mut points,
            "Cells" => &mut cells,
            other => return Err(bad(format!("unexpected element <{other}> in <Piece>"))),
        };
        if slot.replace(child).is_some() {
            return Err(bad(format!("<{}> given twice", child.name)));
        }
    }

    let mut frame = VtuFrame {
        positions: Vec::new(),
        arrays: Vec::new(),
    };

    let points = points.ok_or_else(|| bad("missing <Points>"))?;
    points.check_attrs(&[])?;
    let p = points.only_child("DataArray")?;
    frame.positions = read_vectors(p, header, n)?;

    if let Some(pd) = point_data {
        pd.check_attrs(&[])?;
        pd.no_text()?;
        for a in &pd.children {
            a.expect_name("DataArray")?;
            let name = a.require("Name")?.to_string();
            if frame.array(&name).is_some() {
                return Err(bad(format!("point data `{name}` given twice")));
            }
            let comps: usize = parse_num(a.attr("NumberOfComponents").unwrap_or("1"))?;
            let values = match (a.require("type")?, comps) {
                ("Float64", 1) => match read_array(a, header, n)? {
                    Raw::F64(v) => VtuArray::Scalar(v),
                    _ => unreachable!("type checked above"),
                },
                ("Float64", 3) => VtuArray::Vector(read_vectors(a, header, n)?),
                ("Int32", 1) => match read_array(a, header, n)? {
                    Raw::I32(v) => VtuArray::Int(v),
                    _ => unreachable!("type checked above"),
                },
                ("UInt32", 1) => match read_array(a, header, n)? {
                    Raw::U32(v) => VtuArray::UInt(v),
                    _ => unreachable!("type checked above"),
                },
                (t, c) => {
                    return Err(bad(format!("point data `{name}`: unsupported {t} x {c}")));
                }
            };
            frame.arrays.push((name, values));
        }
    }

    let cells = cells.ok_or_else(|| bad("missing <Cells>"))?;
    cells.check_attrs(&[])?;
    cells.no_text()?;
    let (mut conn, mut offs, mut types) = (None, None, None);
    for a in &cells.children {
        a.expect_name("DataArray")?;
        let slot = match a.require("Name")? {
            "connectivity" => &mut conn,
            "offsets" => &mut offs,
            "types" => &mut types,
            other => return Err(bad(format!("unexpected cell array `{other}`"))),
        };
        if a.attr("NumberOfComponents").is_some_and(|c| c != "1") {
            return Err(bad("cell arrays must have one component"));
        }
        if slot.replace(read_array(a, header, n)?).is_some() {
            return Err(bad("cell array given twice"));
        }
    }
    match conn {
        Some(Raw::I64(v)) if v.iter().enumerate().all(|(i, &c)| c == i as i64) => {}
        Some(_) => return Err(bad("connectivity is not Int64 0..n")),
        None => return Err(bad("missing connectivity")),
    }
    match offs {
        Some(Raw::I64(v)) if v.iter().enumerate().all(|(i, &c)| c == i as i64 + 1) => {}
        Some(_) => return Err(bad("offsets are not Int64 1..=n")),
        None => return Err(bad("missing offsets")),
    }
    match types {
        Some(Raw::U8(v)) if v.iter().all(|&t| t == VTK_VERTEX) => {}
        Some(_) => return Err(bad("cell types are not all UInt8 VTK_VERTEX")),
        None => return Err(bad("missing types")),
    }
    Ok(frame)
}

#[derive(Clone, Copy)]
enum Header {
    U32,
    U64,
}

/// Values of one `DataArray`, by its `type`.
enum Raw {
    F64(Vec<f64>),
    I64(Vec<i64>),
    I32(Vec<i32>),
    U32(Vec<u32>),
    U8(Vec<u8>),
}

/// Reads a `Float64` three-component array whose z are all 0.
fn read_vectors(a: &xml::Element, header: Header, n: usize) -> io::Result<Vec<Vec2>> {
    if a.require("type")? != "Float64" || a.attr("NumberOfComponents") != Some("3") {
        return Err(bad("vector arrays must be Float64 with 3 components"));
    }
    let Raw::F64(v) = read_array(a, header, 3 * n)? else {
        unreachable!("type checked above")
    };
    v.chunks_exact(3)
        .map(|c| {
            // Exact comparison: the writer puts a literal 0 there. A
            // negative zero would be a different file, so compare bits.
            if c[2].to_bits() != 0 {
                return Err(bad("nonzero z component"));
            }
            Ok(Vec2::new(c[0], c[1]))
        })
        .collect()
}

/// Reads a `DataArray` that must hold exactly `count` values of its type.
fn read_array(a: &xml::Element, header: Header, count: usize) -> io::Result<Raw> {
    a.check_attrs(&["type", "Name", "NumberOfComponents", "format"])?;
    if !a.children.is_empty() {
        return Err(bad("<DataArray> has child elements"));
    }
    let ty = a.require("type")?;
    let body = a.text.trim_ascii();
    macro_rules! decode {
        ($variant:ident, $t:ty) => {{
            let v: Vec<$t> = match a.require("format")? {
                "ascii" => body
                    .split_ascii_whitespace()
                    .map(|s| {
                        s.parse::<$t>()
                            .map_err(|_| bad(format!("bad {ty} value `{s}`")))
                    })
                    .collect::<io::Result<_>>()?,
                "binary" => {
                    let bytes = decode_binary(body.as_bytes(), header)?;
                    const SIZE: usize = std::mem::size_of::<$t>();
                    if !bytes.len().is_multiple_of(SIZE) {
                        return Err(bad("binary data is not a whole number of values"));
                    }
                    bytes
                        .chunks_exact(SIZE)
                        .map(|c| <$t>::from_le_bytes(c.try_into().expect("chunk of SIZE")))
                        .collect()
                }
                other => return Err(bad(format!("unsupported format `{other}`"))),
            };
            if v.len() != count {
                return Err(bad(format!(
                    "array `{}` has {} values, expected {count}",
                    a.attr("Name").unwrap_or(""),
                    v.len()
                )));
            }
            Raw::$variant(v)
        }};
    }
    Ok(match ty {
        "Float64" => decode!(F64, f64),
        "Int64" => decode!(I64, i64),
        "Int32" => decode!(I32, i32),
        "UInt32" => decode!(U32, u32),
        "UInt8" => decode!(U8, u8),
        other => return Err(bad(format!("unsupported DataArray type `{other}`"))),
    })
}

/// Splits inline binary data into its separately encoded byte-count header
/// and the data, checking the count.
fn decode_binary(text: &[u8], header: Header) -> io::Result<Vec<u8>> {
    let hlen = match header {
        Header::U32 => 8,  // 4 bytes -> 8 base64 characters
        Header::U64 => 12, // 8 bytes -> 12 base64 characters
    };
    if text.len() < hlen {
        return Err(bad("binary data shorter than its header"));
    }
    let mut h = Vec::with_capacity(9);
    base64_decode(&text[..hlen], &mut h)?;
    let declared = match header {
        Header::U32 => u64::from(u32::from_le_bytes(
            h[..4].try_into().map_err(|_| bad("bad header"))?,
        )),
        Header::U64 => u64::from_le_bytes(h[..8].try_into().map_err(|_| bad("bad header"))?),
    };
    let mut data = Vec::new();
    base64_decode(&text[hlen..], &mut data)?;
    if data.len() as u64 != declared {
        return Err(bad(format!(
            "binary header declares {declared} bytes, data has {}",
            data.len()
        )));
    }
    Ok(data)
}

fn parse_num<T: std::str::FromStr>(s: &str) -> io::Result<T> {
    s.parse().map_err(|_| bad(format!("bad number `{s}`")))
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}
