//! Homogeneous test data: CSV files with the header `mode,stretch,nominal_stress`.
//!
//! `mode` is `uniaxial` (simple tension), `biaxial` (equibiaxial tension) or `planar`
//! (pure shear); `stretch` is the stretch λ > 0 in the loaded direction and
//! `nominal_stress` the force per undeformed area in that direction, Pa. The columns
//! may come in any order and other columns are ignored; blank lines and lines starting
//! with `#` are skipped. Every problem is reported with the file, line and column.

use std::path::{Path, PathBuf};

use deform_materials::curves::Mode;

use crate::FitError;

/// A homogeneous test of the data files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TestMode {
    /// Simple tension: F = diag(λ, a, b), lateral faces free.
    Uniaxial,
    /// Equibiaxial tension: F = diag(λ, λ, c).
    Biaxial,
    /// Pure shear (planar tension): F = diag(λ, 1, c).
    Planar,
}

impl TestMode {
    /// Every mode, in report order.
    pub const ALL: [TestMode; 3] = [TestMode::Uniaxial, TestMode::Biaxial, TestMode::Planar];

    /// The name in the data files.
    pub fn name(self) -> &'static str {
        match self {
            TestMode::Uniaxial => "uniaxial",
            TestMode::Biaxial => "biaxial",
            TestMode::Planar => "planar",
        }
    }

    /// The homogeneous deformation of [`deform_materials::curves`].
    pub fn curve_mode(self) -> Mode {
        match self {
            TestMode::Uniaxial => Mode::Uniaxial,
            TestMode::Biaxial => Mode::Equibiaxial,
            TestMode::Planar => Mode::Planar,
        }
    }

    /// Diagonal indices of F whose stress is zero (solved for).
    pub fn free(self) -> &'static [usize] {
        match self {
            TestMode::Uniaxial => &[1, 2],
            TestMode::Biaxial | TestMode::Planar => &[2],
        }
    }

    /// The mode named `s`, if any.
    pub fn parse(s: &str) -> Option<TestMode> {
        TestMode::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// Where a value came from: file and 1-based line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The data file.
    pub file: PathBuf,
    /// 1-based line number.
    pub line: usize,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.file.display(), self.line)
    }
}

/// One measured point.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The test.
    pub mode: TestMode,
    /// Stretch λ in the loaded direction, > 0.
    pub stretch: f64,
    /// Nominal stress in that direction, Pa.
    pub stress: f64,
    /// Where it was read.
    pub at: Location,
}

/// The required columns.
pub const COLUMNS: [&str; 3] = ["mode", "stretch", "nominal_stress"];

/// Reads one data file.
pub fn read_csv(path: &Path) -> Result<Vec<Point>, FitError> {
    let text = std::fs::read_to_string(path).map_err(|e| FitError::Io {
        file: path.to_path_buf(),
        why: e.to_string(),
    })?;
    parse_csv(path, &text)
}

/// Parses the text of a data file (`path` names it in errors).
pub fn parse_csv(path: &Path, text: &str) -> Result<Vec<Point>, FitError> {
    let at = |line: usize| Location {
        file: path.to_path_buf(),
        line,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (hline, header) = lines.next().ok_or_else(|| FitError::Data {
        at: at(1),
        column: None,
        why: format!("empty file (expected the header `{}`)", COLUMNS.join(",")),
    })?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut idx = [0usize; 3];
    for (k, want) in COLUMNS.iter().enumerate() {
        idx[k] = names
            .iter()
            .position(|n| n == want)
            .ok_or_else(|| FitError::Data {
                at: at(hline),
                column: None,
                why: format!(
                    "missing column `{want}` (the header is `{}`; expected `{}`)",
                    header.trim(),
                    COLUMNS.join(",")
                ),
            })?;
    }
    let mut out = Vec::new();
    for (n, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(FitError::Data {
                at: at(n),
                column: None,
                why: format!("{} fields, the header has {}", fields.len(), names.len()),
            });
        }
        let bad = |k: usize, why: String| FitError::Data {
            at: at(n),
            column: Some(idx[k] + 1),
            why,
        };
        let mode = TestMode::parse(fields[idx[0]]).ok_or_else(|| {
            bad(
                0,
                format!(
                    "unknown mode `{}` (expected uniaxial, biaxial or planar)",
                    fields[idx[0]]
                ),
            )
        })?;
        let number = |k: usize| -> Result<f64, FitError> {
            let f = fields[idx[k]];
            match f.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(bad(
                    k,
                    format!("`{}` is not a finite number ({})", f, COLUMNS[k]),
                )),
            }
        };
        let stretch = number(1)?;
        if !(stretch > 0.0) {
            return Err(bad(1, format!("stretch must be > 0, got {stretch}")));
        }
        let stress = number(2)?;
        out.push(Point {
            mode,
            stretch,
            stress,
            at: at(n),
        });
    }
    if out.is_empty() {
        return Err(FitError::Data {
            at: at(hline),
            column: None,
            why: "no data rows after the header".into(),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<Point>, FitError> {
        parse_csv(Path::new("t.csv"), text)
    }

    #[test]
    fn reads_columns_in_any_order() {
        let p = parse("stretch,nominal_stress,mode\n1.5,2e5,uniaxial\n\n# note\n2,3e5,planar\n")
            .unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[1].mode, TestMode::Planar);
        assert_eq!(p[1].stress, 3e5);
        assert_eq!(p[1].at.line, 5);
    }

    #[test]
    fn bad_input_is_located() {
        let e = parse("mode,stretch\nuniaxial,1.2\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:1:") && e.contains("missing column `nominal_stress`"),
            "{e}"
        );
        let e = parse("mode,stretch,nominal_stress\nuniaxial,1.2,1\nuniaxial,-1,2\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:3:2:") && e.contains("stretch must be > 0"),
            "{e}"
        );
        let e = parse("mode,stretch,nominal_stress\nuniaxial,0,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:2:2:"), "{e}");
        let e = parse("mode,stretch,nominal_stress\nshear,1.1,1\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:2:1:") && e.contains("unknown mode `shear`"),
            "{e}"
        );
        let e = parse("mode,stretch,nominal_stress\nplanar,1.1,x\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:2:3:"), "{e}");
        let e = parse("mode,stretch,nominal_stress\nplanar,1.1\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:2:") && e.contains("2 fields"), "{e}");
    }
}
