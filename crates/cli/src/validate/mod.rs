//! The validation cases of `deform validate` and the sweeps of `deform bench`, one file
//! per case (`docs/reference-cases.md`, `docs/validation.md`). Each case runs a solver
//! through its public API, compares with a closed form, and returns table rows and
//! plots; [`report`] writes `validation.md`, `validation.json` and the SVGs.

pub mod bar_wave;
pub mod bench_cube;
pub mod compression;
pub mod conservation;
pub mod free_fall;
pub mod gpu_bench;
pub mod homogeneous_stretch;
pub mod plot;
pub mod report;
pub mod rubber_rings;
pub mod scaling;
pub mod signal;
pub mod sph_analytic;
pub mod sph_bench;
pub mod sph_hourglass;
pub mod sph_studies;
pub mod two_discretisations;

use serde::Serialize;

/// One row of the validation table.
#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    /// Case name (`free-fall`, `bar-wave`, …).
    pub case: String,
    /// Solver (`mpm`, `sph`).
    pub solver: String,
    /// Variant (kernel, transfer, precision…).
    pub variant: String,
    /// Resolution (cells along the reference length, particles).
    pub resolution: String,
    /// What `error` measures.
    pub measure: String,
    /// The measured error (or order, for convergence rows).
    pub error: f64,
    /// The tolerance, as text (`< 1e-9`, `≥ 0.8`, `—` for information).
    pub tolerance: String,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Whether the row passes.
    pub pass: bool,
}

impl CaseResult {
    /// A row that passes when `error < tol`.
    pub fn below(
        case: &str,
        solver: &str,
        variant: &str,
        resolution: impl Into<String>,
        measure: &str,
        error: f64,
        tol: f64,
        wall_s: f64,
    ) -> Self {
        Self::info(case, solver, variant, resolution, measure, error, wall_s)
            .judged(format!("< {}", tolerance_text(tol)), error < tol)
    }

    /// The same row judged by another criterion: `tolerance` as text, and whether the
    /// row passes.
    pub fn judged(self, tolerance: impl Into<String>, pass: bool) -> Self {
        Self {
            tolerance: tolerance.into(),
            pass,
            ..self
        }
    }

    /// An informative row (no tolerance; always passes unless the value is not finite).
    pub fn info(
        case: &str,
        solver: &str,
        variant: &str,
        resolution: impl Into<String>,
        measure: &str,
        error: f64,
        wall_s: f64,
    ) -> Self {
        Self {
            case: case.into(),
            solver: solver.into(),
            variant: variant.into(),
            resolution: resolution.into(),
            measure: measure.into(),
            error,
            tolerance: "—".into(),
            wall_s,
            pass: error.is_finite(),
        }
    }
}

/// A tolerance as users read it: plain decimals from 1e-3 up (`0.15`, `0.02`), powers
/// of ten below (`1e-9`).
fn tolerance_text(tol: f64) -> String {
    if (1e-3..1e4).contains(&tol.abs()) {
        format!("{tol}")
    } else {
        format!("{tol:.0e}")
    }
}

/// A named curve: (name, points, drawn as a line (true) or as points (false)).
pub type Curve = (String, Vec<(f64, f64)>, bool);

/// A plot to write: named curves on linear or log–log axes.
#[derive(Clone, Debug, Serialize)]
pub struct Plot {
    /// File name (`*.svg`) in the output folder.
    pub file: String,
    /// Title.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// Log–log axes.
    pub log: bool,
    /// The curves.
    pub curves: Vec<Curve>,
}

/// Everything a validation run produced.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Report {
    /// Table rows.
    pub results: Vec<CaseResult>,
    /// Plots.
    #[serde(skip)]
    pub plots: Vec<Plot>,
    /// Free-text notes (observed orders, what was compared).
    pub notes: Vec<String>,
}

/// Least-squares slope of log(error) against log(h): the observed order.
pub fn observed_order(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(h, e)| *h > 0.0 && *e > 0.0)
        .map(|(h, e)| (h.ln(), e.ln()))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return f64::NAN;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Runs every validation case (`quick`: the CI subset).
pub fn run_all(quick: bool, progress: &mut dyn FnMut(&str)) -> Report {
    let mut r = Report::default();
    progress("free fall (bench-cube, exact discrete answer)");
    free_fall::run(quick, &mut r);
    progress("bar wave (fixed-free bar vs the series)");
    bar_wave::validate(quick, &mut r);
    progress("conservation (free spinning cube)");
    conservation::run(quick, &mut r);
    progress("compression of a cube to 10 % height and release");
    compression::run(quick, &mut r);
    progress("homogeneous stretch by slip plates vs deform curves");
    homogeneous_stretch::run(quick, &mut r);
    if !quick {
        // The energy row fails (see rubber_rings.rs): full run only, reported.
        progress("colliding rubber rings (Gray, Monaghan & Swift 2001)");
        rubber_rings::run(quick, &mut r);
    }
    progress("one scene, two discretisations (20 N bar: SPH vs MPM vs 1D reference)");
    two_discretisations::run(quick, &mut r);
    progress("SPH: 8-node bar, cantilever (full: 4000-particle bar wave, clamped bar)");
    sph_analytic::run(quick, &mut r);
    if !quick {
        progress("SPH hourglass control on/off (clamped bar in bending)");
        sph_hourglass::run(quick, &mut r);
    }
    r
}

#[cfg(test)]
mod tests {
    #[test]
    fn order_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [0.1, 0.05, 0.025]
            .iter()
            .map(|&h| (h, 3.0 * h * h))
            .collect();
        assert!((super::observed_order(&pts) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn tolerances_read_as_written() {
        assert_eq!(super::tolerance_text(0.15), "0.15");
        assert_eq!(super::tolerance_text(0.05), "0.05");
        assert_eq!(super::tolerance_text(1e-9), "1e-9");
        assert_eq!(super::tolerance_text(1e-12), "1e-12");
    }
}
