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

    /// Reads back an index written by [`PvdIndex::to_xml`] (one `<DataSet … file=…/>`
    /// per line); `None` if a data set line cannot be read.
    pub fn parse(xml: &str) -> Option<Self> {
        let attr = |line: &str, key: &str| -> Option<String> {
            let at = line.find(&format!(" {key}=\""))? + key.len() + 3;
            let len = line[at..].find('"')?;
            Some(line[at..at + len].to_string())
        };
        let mut entries = Vec::new();
        for line in xml
            .lines()
            .filter(|l| l.trim_start().starts_with("<DataSet"))
        {
            let time: f64 = attr(line, "timestep")?.parse().ok()?;
            entries.push((time, attr(line, "file")?));
        }
        Some(Self { entries })
    }

    /// The frames: (simulated time in s, file name).
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Keeps the frames at times ≤ `time` (s) and returns the file names of the others.
    pub fn truncate_after(&mut self, time: f64) -> Vec<String> {
        let keep = self.entries.iter().take_while(|e| e.0 <= time).count();
        self.entries
            .split_off(keep)
            .into_iter()
            .map(|e| e.1)
            .collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_reads_back_what_to_xml_writes_and_truncates_by_time() {
        let mut p = PvdIndex::default();
        for (i, t) in [0.0, 0.1, 0.2, 0.1 + 0.2].into_iter().enumerate() {
            p.push(t, format!("frame_{i:05}.vtu"));
        }
        let mut q = PvdIndex::parse(&p.to_xml()).unwrap();
        assert_eq!(q, p);
        assert_eq!(q.truncate_after(0.2), vec!["frame_00003.vtu".to_string()]);
        assert_eq!(q.len(), 3);
        assert!(PvdIndex::parse("<DataSet timestep=\"x\" file=\"a\"/>").is_none());
    }
}
