//! The ParaView collection file (`.pvd`) that makes the frames a time series.

use std::fmt::Write;
use std::path::Path;

use super::{write_atomic, OutputError};

/// The frames written so far: (simulated time in s, file name relative to the index).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PvdIndex {
    entries: Vec<(f64, String)>,
}

impl PvdIndex {
    /// Time (s) of the last frame added.
    pub fn last_time(&self) -> Option<f64> {
        self.entries.last().map(|e| e.0)
    }

    /// Adds a frame.
    pub fn push(&mut self, time: f64, file: String) {
        self.entries.push((time, file));
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether no frame has been added.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The XML text.
    pub fn to_xml(&self) -> String {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, f) in &self.entries {
            let _ = writeln!(
                s,
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>"
            );
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        s
    }

    /// Writes the index atomically.
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        write_atomic(path, self.to_xml().as_bytes())
    }
}
