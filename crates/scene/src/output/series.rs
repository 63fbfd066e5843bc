//! `series.csv`: one row of scalar diagnostics per step (or per `series_every` steps).

use std::io::Write;
use std::path::{Path, PathBuf};

use super::{write_atomic, OutputError};

/// The fixed leading columns, in order.
pub const SERIES_COLUMNS: [&str; 11] = [
    "step",
    "time",
    "dt",
    "kinetic_energy",
    "elastic_energy",
    "momentum_x",
    "momentum_y",
    "momentum_z",
    "com_x",
    "com_y",
    "com_z",
];

/// The values of one row: the fixed columns, then the extra columns (collider
/// forces, probe readings) in header order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SeriesRow {
    /// Steps taken.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// The step's dt, s.
    pub dt: f64,
    /// Kinetic energy, J.
    pub kinetic_energy: f64,
    /// Elastic energy, J.
    pub elastic_energy: f64,
    /// Linear momentum, kg m/s.
    pub momentum: [f64; 3],
    /// Centre of mass, m.
    pub com: [f64; 3],
    /// Extra columns, in header order.
    pub extra: Vec<f64>,
}

/// A number in the shortest text that reads back to the same `f64`.
pub(crate) fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The header line (with its newline).
fn header(extra_columns: &[String]) -> String {
    let mut header = SERIES_COLUMNS.join(",");
    for c in extra_columns {
        header.push(',');
        header.push_str(c);
    }
    header.push('\n');
    header
}

/// Appends rows in whole lines: the header is written atomically at creation, rows
/// are queued in memory and appended with one `write_all` per flush, so the file
/// only ever ends at a line boundary.
#[derive(Debug)]
pub struct SeriesWriter {
    path: PathBuf,
    columns: usize,
    pending: String,
}

impl SeriesWriter {
    /// Creates (truncates) the file with its header.
    pub fn create(path: &Path, extra_columns: &[String]) -> Result<Self, OutputError> {
        write_atomic(path, header(extra_columns).as_bytes())?;
        Ok(Self {
            path: path.to_path_buf(),
            columns: SERIES_COLUMNS.len() + extra_columns.len(),
            pending: String::new(),
        })
    }

    /// Continues the file of an earlier run: its header must be this one; the rows of
    /// steps ≤ `last_step` are kept (rewritten atomically), later rows and a trailing
    /// partial line are dropped, and new rows are appended after them. A missing file is
    /// created with its header.
    pub fn resume(
        path: &Path,
        extra_columns: &[String],
        last_step: u64,
    ) -> Result<Self, OutputError> {
        let head = header(extra_columns);
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Self::create(path, extra_columns)
            }
            Err(e) => return Err(OutputError::io(path, e)),
        };
        if !text.starts_with(&head) {
            return Err(OutputError::foreign(
                path,
                "its columns are not this scene's (another scene's output?)",
            ));
        }
        let mut kept = head.clone();
        for line in text[head.len()..].split_inclusive('\n') {
            let step = line.split(',').next().and_then(|c| c.parse::<u64>().ok());
            match step {
                Some(s) if s <= last_step && line.ends_with('\n') => kept.push_str(line),
                Some(_) => break,
                None => {
                    return Err(OutputError::foreign(
                        path,
                        "a row does not start with a step number",
                    ))
                }
            }
        }
        if kept.len() != text.len() {
            write_atomic(path, kept.as_bytes())?;
        }
        Ok(Self {
            path: path.to_path_buf(),
            columns: SERIES_COLUMNS.len() + extra_columns.len(),
            pending: String::new(),
        })
    }

    /// Queues a row. Missing extra values are written as empty cells, surplus ones dropped.
    pub fn push(&mut self, r: &SeriesRow) {
        let mut cells = vec![
            r.step.to_string(),
            num(r.time),
            num(r.dt),
            num(r.kinetic_energy),
            num(r.elastic_energy),
        ];
        cells.extend(r.momentum.iter().chain(&r.com).map(|&x| num(x)));
        for i in 0..self.columns - SERIES_COLUMNS.len() {
            cells.push(r.extra.get(i).map_or(String::new(), |&x| num(x)));
        }
        self.pending.push_str(&cells.join(","));
        self.pending.push('\n');
    }

    /// Appends the queued rows.
    pub fn flush(&mut self) -> Result<(), OutputError> {
        if self.pending.is_empty() {
            return Ok(());
        }
        // Whole lines: an exit waits for the append (`exit_between_writes`).
        super::atomic::between_writes(|| {
            let mut f = std::fs::OpenOptions::new()
                .append(true)
                .open(&self.path)
                .map_err(|e| OutputError::io(&self.path, e))?;
            f.write_all(self.pending.as_bytes())
                .and_then(|_| f.flush())
                .map_err(|e| OutputError::io(&self.path, e))
        })?;
        self.pending.clear();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for x in [
            0.0,
            1.0,
            -1.4905,
            0.437712975,
            1e-7,
            3.3e20,
            -2.5e-12,
            123456.789,
        ] {
            assert_eq!(num(x).parse::<f64>().unwrap(), x, "{}", num(x));
        }
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(1e-7), "1e-7");
    }

    #[test]
    fn header_and_rows() {
        let dir = std::env::temp_dir().join(format!("deform-series-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("series.csv");
        let mut w = SeriesWriter::create(
            &p,
            &["plate_fx".into(), "plate_fy".into(), "plate_fz".into()],
        )
        .unwrap();
        w.push(&SeriesRow {
            step: 1,
            time: 1e-4,
            dt: 1e-4,
            extra: vec![1.0, 2.0, 3.0],
            ..Default::default()
        });
        w.flush().unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(
            lines[0],
            "step,time,dt,kinetic_energy,elastic_energy,momentum_x,momentum_y,momentum_z,com_x,com_y,com_z,plate_fx,plate_fy,plate_fz"
        );
        assert_eq!(lines[1], "1,0.0001,0.0001,0,0,0,0,0,0,0,0,1,2,3");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
