//! ParaView collection (.pvd): the list of a run's frames with their times.
//!
//! The file is rewritten whole, atomically, every time a frame is added, so
//! that ParaView can open `run.pvd` at any moment of a run (and after a crash)
//! and see every frame written so far. It is small (one line per frame), so the
//! rewrite costs little. [`PvdCollection::load`] reads such a file back, to
//! resume a run.

use super::atomic::write_atomically;
use super::vtk::RoundTrip;
use super::xml;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The `run.pvd` of a run: every frame with its time, rewritten atomically
/// each time a frame is added.
#[derive(Clone, Debug)]
pub struct PvdCollection {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdCollection {
    /// A collection at `path` with no frames yet (nothing written).
    pub fn new(path: &Path) -> Self {
        PvdCollection {
            path: path.to_path_buf(),
            entries: Vec::new(),
        }
    }

    /// Reads a collection written by [`PvdCollection::add`]; further frames
    /// added to it are appended after the loaded ones.
    ///
    /// Strict: anything but `<DataSet timestep=".." group="" part="0"
    /// file=".."/>` entries in a `Collection` fails with `InvalidData`.
    pub fn load(path: &Path) -> io::Result<Self> {
        let text = std::fs::read_to_string(path)?;
        let entries = parse(&text)
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
        Ok(PvdCollection {
            path: path.to_path_buf(),
            entries,
        })
    }

    /// Adds a frame (`file` relative to the .pvd's folder) and rewrites the file.
    ///
    /// `time` must be finite and `file` free of control characters
    /// (`InvalidInput` otherwise). If the rewrite fails the frame is not
    /// kept, so the collection matches what is on disk.
    pub fn add(&mut self, time: f64, file: &str) -> io::Result<()> {
        if !time.is_finite() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("frame {file}: time {time} is not finite"),
            ));
        }
        xml::check_text(file)?;
        self.entries.push((time, file.to_string()));
        let result = self.write();
        if result.is_err() {
            self.entries.pop();
        }
        result
    }

    /// Keeps only the first `entries` frames and rewrites the file (as when
    /// resuming a run from a checkpoint taken before the later frames).
    pub fn truncate(&mut self, entries: usize) -> io::Result<()> {
        self.entries.truncate(entries);
        self.write()
    }

    /// The frames so far: `(time, file)` in the order they were added.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Where the collection is written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write(&self) -> io::Result<()> {
        let mut out = Vec::with_capacity(160 + 80 * self.entries.len());
        out.extend_from_slice(
            b"<?xml version=\"1.0\"?>\n\
              <VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n\
              <Collection>\n",
        );
        for (time, file) in &self.entries {
            write!(
                out,
                "<DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"",
                RoundTrip(*time)
            )?;
            xml::escape_into(&mut out, file);
            out.extend_from_slice(b"\"/>\n");
        }
        out.extend_from_slice(b"</Collection>\n</VTKFile>\n");
        write_atomically(&self.path, |w| w.write_all(&out))
    }
}

fn parse(text: &str) -> io::Result<Vec<(f64, String)>> {
    let root = xml::parse(text)?;
    root.expect_name("VTKFile")?;
    root.check_attrs(&["type", "version", "byte_order"])?;
    if root.require("type")? != "Collection" {
        return Err(bad("VTKFile type is not Collection"));
    }
    let coll = root.only_child("Collection")?;
    coll.check_attrs(&[])?;
    coll.no_text()?;
    coll.children
        .iter()
        .map(|d| {
            d.expect_name("DataSet")?;
            d.check_attrs(&["timestep", "group", "part", "file"])?;
            if !d.children.is_empty() {
                return Err(bad("<DataSet> has children"));
            }
            d.no_text()?;
            // Groups and parts are not used by this writer; a file that has
            // them was not written by it and would be mangled on rewrite.
            if !d.require("group")?.is_empty() || d.require("part")? != "0" {
                return Err(bad("<DataSet> with a group or a part other than 0"));
            }
            let t = d.require("timestep")?;
            let time: f64 = t
                .parse()
                .ok()
                .filter(|t: &f64| t.is_finite())
                .ok_or_else(|| bad(format!("bad timestep `{t}`")))?;
            Ok((time, d.require("file")?.to_string()))
        })
        .collect()
}

fn bad(msg: impl Into<String>) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, msg.into())
}
