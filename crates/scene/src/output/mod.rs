//! Output writers: ParaView time series (`.vtu` frames + a `.pvd` index, the tools'
//! surfaces as `tools_NNNNN.vtu` + `tools.pvd`), the per-step `series.csv`, and
//! `summary.json`; and the reader of the frames ([`read`]) that `deform render` uses.
//!
//! Every file is written atomically: whole files go to a temporary name in the same
//! directory and are renamed into place ([`write_atomic`]), so a reader (or a run that
//! is killed) never sees half a file; `series.csv` is appended only in whole lines.

mod atomic;
mod base64;
mod pvd;
pub mod read;
mod series;
mod summary;
mod tools;
mod vtu;

use std::path::{Path, PathBuf};

use thiserror::Error;

pub use atomic::{exit_between_writes, write_atomic};
pub use pvd::PvdIndex;
pub use series::{SeriesRow, SeriesWriter, SERIES_COLUMNS};
pub use summary::{PaceSummary, StopReason, Summary};
pub use tools::{tools_vtu_bytes, ToolFrame, ToolSurfaces};
pub use vtu::{vtu_bytes, write_vtu};

use crate::Field;
use deform_core::solver::FrameData;

/// An output file could not be written.
#[derive(Debug, Error)]
pub enum OutputError {
    /// An I/O failure on a path.
    #[error("cannot write {path}: {error}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// An existing output file cannot be continued.
    #[error("cannot continue {path}: {why}")]
    Foreign {
        /// The file.
        path: PathBuf,
        /// What does not fit.
        why: String,
    },
}

impl OutputError {
    pub(crate) fn io(path: &Path, error: std::io::Error) -> Self {
        OutputError::Io {
            path: path.to_path_buf(),
            error,
        }
    }

    pub(crate) fn foreign(path: &Path, why: &str) -> Self {
        OutputError::Foreign {
            path: path.to_path_buf(),
            why: why.into(),
        }
    }
}

/// Whether `name` is one of the files a run writes into its directory.
fn is_run_file(name: &str) -> bool {
    ((name.starts_with("frame_") || name.starts_with("tools_")) && name.ends_with(".vtu"))
        || name == "frames.pvd"
        || name == "tools.pvd"
        || name == "series.csv"
        || name == "summary.json"
}

/// The `.pvd` index at `path` written by an earlier run (empty if there is none); `what`
/// names it in the error for a file deform did not write ("frame", "tool").
fn read_index(path: &Path, what: &str) -> Result<PvdIndex, OutputError> {
    match std::fs::read_to_string(path) {
        Ok(text) => PvdIndex::parse(&text).ok_or_else(|| {
            OutputError::foreign(path, &format!("not a {what} index written by deform"))
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(PvdIndex::default()),
        Err(e) => Err(OutputError::io(path, e)),
    }
}

/// The files of one run in one directory: `frame_NNNNN.vtu` + `frames.pvd`,
/// `tools_NNNNN.vtu` + `tools.pvd` (when the scene has colliders, [`RunOutput::with_tools`]),
/// `series.csv`, `summary.json`.
#[derive(Debug)]
pub struct RunOutput {
    dir: PathBuf,
    fields: Vec<Field>,
    pvd: PvdIndex,
    series: SeriesWriter,
    tools: ToolSurfaces,
    tool_frame: ToolFrame,
    tools_pvd: PvdIndex,
}

impl RunOutput {
    /// The run files already in `dir` (frames, `frames.pvd`, `series.csv`,
    /// `summary.json`), sorted; empty if there are none or `dir` does not exist.
    pub fn existing(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| is_run_file(n))
            .collect();
        names.sort();
        names
    }

    /// Creates `dir` (and parents) and the series file with its header. Frames and
    /// series files from an earlier run in the same directory are removed, so the
    /// index and the frames on disk always agree (the caller decides whether that
    /// is allowed: see [`RunOutput::existing`]).
    pub fn create(
        dir: &Path,
        fields: &[Field],
        extra_columns: &[String],
    ) -> Result<Self, OutputError> {
        std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))?;
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                if is_run_file(&e.file_name().to_string_lossy()) {
                    std::fs::remove_file(e.path())
                        .map_err(|err| OutputError::io(&e.path(), err))?;
                }
            }
        }
        let series = SeriesWriter::create(&dir.join("series.csv"), extra_columns)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            fields: fields.to_vec(),
            pvd: PvdIndex::default(),
            series,
            tools: ToolSurfaces::default(),
            tool_frame: ToolFrame::default(),
            tools_pvd: PvdIndex::default(),
        })
    }

    /// Continues the output of an earlier run in `dir` from a checkpoint taken after
    /// step `step` at simulated `time` (s): the frames at times ≤ `time` and the series
    /// rows of steps ≤ `step` are kept, later frames (their files too) and rows are
    /// removed, and what the run writes next is appended. The series header must be
    /// this scene's. Without earlier output this is [`RunOutput::create`].
    pub fn resume(
        dir: &Path,
        fields: &[Field],
        extra_columns: &[String],
        step: u64,
        time: f64,
    ) -> Result<Self, OutputError> {
        std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))?;
        let index = dir.join("frames.pvd");
        let mut pvd = read_index(&index, "frame")?;
        let series = SeriesWriter::resume(&dir.join("series.csv"), extra_columns, step)?;
        pvd.truncate_after(time);
        pvd.write(&index)?;
        let tools_index = dir.join("tools.pvd");
        let mut tools_pvd = read_index(&tools_index, "tool")?;
        tools_pvd.truncate_after(time);
        if !tools_pvd.entries().is_empty() {
            tools_pvd.write(&tools_index)?;
        }
        // Frames not in the kept index (later ones, or strays of another run) go, so
        // that the index and the frames on disk agree.
        let kept: std::collections::HashSet<&str> = pvd
            .entries()
            .iter()
            .chain(tools_pvd.entries())
            .map(|e| e.1.as_str())
            .collect();
        for name in Self::existing(dir) {
            if name.ends_with(".vtu") && !kept.contains(name.as_str()) {
                let p = dir.join(&name);
                std::fs::remove_file(&p).map_err(|e| OutputError::io(&p, e))?;
            }
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            fields: fields.to_vec(),
            pvd,
            series,
            tools: ToolSurfaces::default(),
            tool_frame: ToolFrame::default(),
            tools_pvd,
        })
    }

    /// Also writes the tools' surfaces at their poses with every frame
    /// (`tools_NNNNN.vtu`, `tools.pvd`); nothing when `tools` is empty.
    pub fn with_tools(mut self, tools: ToolSurfaces) -> Self {
        self.tools = tools;
        self
    }

    /// The output directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Number of frames written.
    pub fn frames(&self) -> usize {
        self.pvd.len()
    }

    /// Simulated time (s) of the last frame written, if any.
    pub fn last_frame_time(&self) -> Option<f64> {
        self.pvd.last_time()
    }

    /// Writes frame `frame_NNNNN.vtu` at simulated `time` (s) (and the tools'
    /// `tools_NNNNN.vtu` with `tools.pvd`), then the updated `frames.pvd`, and
    /// flushes the series rows so far.
    pub fn write_frame(&mut self, time: f64, frame: &FrameData) -> Result<(), OutputError> {
        let number = self.pvd.len();
        if !self.tools.is_empty() {
            let name = format!("tools_{number:05}.vtu");
            self.tools.at(time, &mut self.tool_frame);
            write_atomic(
                &self.dir.join(&name),
                tools_vtu_bytes(&self.tool_frame).as_bytes(),
            )?;
            self.tools_pvd.push(time, name);
            self.tools_pvd.write(&self.dir.join("tools.pvd"))?;
        }
        let name = format!("frame_{number:05}.vtu");
        write_vtu(&self.dir.join(&name), frame, &self.fields)?;
        self.pvd.push(time, name);
        self.pvd.write(&self.dir.join("frames.pvd"))?;
        self.series.flush()
    }

    /// Queues a series row (written in whole lines at the next frame or flush).
    pub fn push_row(&mut self, row: &SeriesRow) {
        self.series.push(row);
    }

    /// Writes queued series rows.
    pub fn flush(&mut self) -> Result<(), OutputError> {
        self.series.flush()
    }

    /// Flushes the series and writes `summary.json`.
    pub fn finish(&mut self, summary: &Summary) -> Result<(), OutputError> {
        self.series.flush()?;
        summary.write(&self.dir.join("summary.json"))
    }
}
