//! Running a fit: the identifiability check at the start, Levenberg–Marquardt (the
//! `levenberg-marquardt` crate, a port of MINPACK's `lmder`) on the bounded internal
//! variables of [`crate::param`], standard errors and per-mode errors at the solution,
//! and the stability check.

use std::collections::BTreeMap;
use std::time::Instant;

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use lm_nalgebra::{DMatrix, DVector, Dyn, Owned};
use serde::Serialize;

use crate::data::TestMode;
use crate::param::Transform;
use crate::problem::{EvalFailure, Problem};
use crate::stability::{drucker, ModeStability};
use crate::FitError;

/// Errors of one mode at the solution.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModeError {
    /// Root-mean-square of P₁₁ − P, Pa.
    pub rms: f64,
    /// Mean of |P₁₁ − P|/|P|.
    pub mean_rel: f64,
    /// Number of points.
    pub points: usize,
}

/// The result of a fit (the body of `fit.json`).
#[derive(Clone, Debug, Serialize)]
pub struct FitReport {
    /// The model.
    pub model: String,
    /// Every parameter given (fitted and fixed), name → value.
    pub params: BTreeMap<String, f64>,
    /// The fitted parameters' names.
    pub fitted: Vec<String>,
    /// Standard errors of the fitted parameters (s² (JᵀJ)⁻¹ with s² = SSR/(m − n)); null
    /// when there are no more points than parameters.
    pub std_errors: BTreeMap<String, Option<f64>>,
    /// Per-mode errors.
    pub errors: BTreeMap<String, ModeError>,
    /// Whether the tangent is positive along every mode (see `stability`).
    pub stable: bool,
    /// The stability check per mode.
    pub stability: Vec<ModeStability>,
    /// `absolute` or `relative`.
    pub residual: &'static str,
    /// Per-mode weights used.
    pub weights: BTreeMap<String, f64>,
    /// `analytic` or `finite-difference`.
    pub jacobian: &'static str,
    /// ½ Σ r² at the solution (in the residual's units squared).
    pub objective: f64,
    /// Residual evaluations of the solver.
    pub evaluations: usize,
    /// Why the solver stopped.
    pub termination: String,
    /// Wall time of the fit, s.
    pub wall_time_s: f64,
}

/// The solver's view of a [`Problem`]: internal variables u, x = T(u).
struct Adapter<'a> {
    problem: &'a Problem,
    transforms: Vec<Transform>,
    u: DVector<f64>,
    /// Residual of a parameter vector the law cannot evaluate (larger than any real
    /// one, so the solver shrinks its step).
    penalty: f64,
}

impl Adapter<'_> {
    fn x(&self) -> Vec<f64> {
        self.transforms
            .iter()
            .zip(self.u.iter())
            .map(|(t, u)| t.external(*u))
            .collect()
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Adapter<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &DVector<f64>) {
        self.u.copy_from(u);
    }
    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }
    fn residuals(&self) -> Option<DVector<f64>> {
        let m = self.problem.points.len();
        Some(match self.problem.predict(&self.x()) {
            Ok(p) => DVector::from_vec(self.problem.residuals(&p.stress)),
            Err(_) => DVector::from_element(m, self.penalty),
        })
    }
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let x = self.x();
        let j = self.problem.jacobian_at(&x).ok()?;
        let (m, n) = (j.len(), x.len());
        Some(DMatrix::from_fn(m, n, |i, k| {
            j[i][k] * self.transforms[k].derivative(self.u[k])
        }))
    }
}

/// Singular values (descending) and right singular vectors of a column-normalised
/// matrix, to tell which parameters the data leave undetermined.
fn check_determined(problem: &Problem, jac: &[Vec<f64>]) -> Result<(), FitError> {
    let (m, n) = (jac.len(), problem.free.len());
    if m < n {
        return Err(FitError::Undetermined {
            param: problem.free[m.min(n - 1)].name.clone(),
            why: format!("{m} data point(s) cannot determine {n} parameters"),
        });
    }
    let mut a = nalgebra::DMatrix::<f64>::zeros(m, n);
    for k in 0..n {
        let norm = jac.iter().map(|r| r[k] * r[k]).sum::<f64>().sqrt();
        if !(norm > 0.0) || !norm.is_finite() {
            return Err(FitError::Undetermined {
                param: problem.free[k].name.clone(),
                why: "it has no effect on any data point at the start values (fix it with --fix, or start it where it matters)".into(),
            });
        }
        for i in 0..m {
            a[(i, k)] = jac[i][k] / norm;
        }
    }
    let svd = a.svd(false, true);
    let v_t = svd.v_t.expect("requested");
    let (kmin, smin) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(k, s)| (k, *s))
        .expect("n ≥ 1");
    let smax = svd.singular_values.max();
    if smin <= 1e-7 * smax {
        let v = v_t.row(kmin);
        let (worst, _) = v
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .expect("n ≥ 1");
        let with: Vec<String> = v
            .iter()
            .enumerate()
            .filter(|(k, c)| *k != worst && c.abs() > 0.1)
            .map(|(k, _)| format!("`{}`", problem.free[k].name))
            .collect();
        return Err(FitError::Undetermined {
            param: problem.free[worst].name.clone(),
            why: format!(
                "its effect on the data cannot be told apart from that of {} at the start values (Jacobian columns dependent, condition {:.1e})",
                if with.is_empty() { "the others".to_string() } else { with.join(", ") },
                smax / smin.max(f64::MIN_POSITIVE)
            ),
        });
    }
    Ok(())
}

/// Fits `problem`; `weights` are reported as given.
pub fn run(problem: &Problem, weights: &BTreeMap<TestMode, f64>) -> Result<FitReport, FitError> {
    let t0 = Instant::now();
    let x0 = problem.start();
    // The start must be evaluable at every point, and determine every parameter.
    let start = problem.predict(&x0).map_err(|e| start_error(problem, e))?;
    let jac0 = problem
        .jacobian_at(&x0)
        .map_err(|e| start_error(problem, e))?;
    check_determined(problem, &jac0)?;
    let r0 = problem.residuals(&start.stress);
    let penalty = 1e3 * (1.0 + r0.iter().map(|r| r.abs()).fold(0.0, f64::max));

    let transforms: Vec<Transform> = problem
        .free
        .iter()
        .map(|p| Transform::new(p.min, p.max, p.start))
        .collect();
    let u0 = DVector::from_iterator(
        x0.len(),
        transforms.iter().zip(&x0).map(|(t, x)| t.internal(*x)),
    );
    let adapter = Adapter {
        problem,
        transforms,
        u: u0,
        penalty,
    };
    let (adapter, report) = LevenbergMarquardt::new()
        .with_ftol(1e-14)
        .with_xtol(1e-14)
        .with_gtol(1e-15)
        .with_patience(400)
        .minimize(adapter);
    if report.termination.was_usage_issue() {
        return Err(FitError::Solver(format!("{:?}", report.termination)));
    }
    let x = adapter.x();
    let pred = problem.predict(&x).map_err(|e| match e {
        EvalFailure::Model(m) => FitError::Solver(format!("the solution is invalid: {m}")),
        EvalFailure::Point(i, f) => FitError::Solver(format!(
            "the solution cannot evaluate {}: {f}",
            problem.points[i].at
        )),
    })?;
    let r = problem.residuals(&pred.stress);

    // Standard errors from the Jacobian in the parameters themselves.
    let (m, n) = (r.len(), x.len());
    let mut std_errors = BTreeMap::new();
    let jac = problem.jacobian_at(&x).ok();
    let cov = jac.and_then(|j| {
        if m <= n {
            return None;
        }
        let a = nalgebra::DMatrix::from_fn(m, n, |i, k| j[i][k]);
        let s2 = r.iter().map(|v| v * v).sum::<f64>() / (m - n) as f64;
        (a.transpose() * &a).try_inverse().map(|c| c * s2)
    });
    for (k, p) in problem.free.iter().enumerate() {
        let se = cov.as_ref().map(|c| c[(k, k)].max(0.0).sqrt());
        std_errors.insert(p.name.clone(), se.filter(|v| v.is_finite()));
    }

    // Per-mode errors, always in Pa and relative, whatever the residual.
    let mut errors = BTreeMap::new();
    let mut lmax = Vec::new();
    for mode in TestMode::ALL {
        let idx: Vec<usize> = (0..m).filter(|&i| problem.points[i].mode == mode).collect();
        if idx.is_empty() {
            continue;
        }
        let d = |i: usize| pred.stress[i] - problem.points[i].stress;
        let rms = (idx.iter().map(|&i| d(i) * d(i)).sum::<f64>() / idx.len() as f64).sqrt();
        let mean_rel = idx
            .iter()
            .map(|&i| (d(i) / problem.points[i].stress).abs())
            .sum::<f64>()
            / idx.len() as f64;
        errors.insert(
            mode.name().to_string(),
            ModeError {
                rms,
                mean_rel,
                points: idx.len(),
            },
        );
        lmax.push((
            mode,
            idx.iter()
                .map(|&i| problem.points[i].stretch)
                .fold(1.0, f64::max),
        ));
    }
    let stability = drucker(pred.law.as_ref(), &lmax);
    Ok(FitReport {
        model: problem.model.clone(),
        params: problem.named(&x),
        fitted: problem.free.iter().map(|p| p.name.clone()).collect(),
        std_errors,
        errors,
        stable: stability.iter().all(|s| s.stable),
        stability,
        residual: problem.residual.name(),
        weights: TestMode::ALL
            .iter()
            .map(|m| (m.name().to_string(), weights.get(m).copied().unwrap_or(1.0)))
            .collect(),
        jacobian: problem.jacobian.name(),
        objective: 0.5 * r.iter().map(|v| v * v).sum::<f64>(),
        evaluations: report.number_of_evaluations,
        termination: format!("{:?}", report.termination),
        wall_time_s: t0.elapsed().as_secs_f64(),
    })
}

fn start_error(problem: &Problem, e: EvalFailure) -> FitError {
    match e {
        EvalFailure::Model(why) => FitError::Model {
            model: problem.model.clone(),
            why,
        },
        EvalFailure::Point(i, f) => {
            let p = &problem.points[i];
            FitError::Unevaluable {
                at: p.at.clone(),
                model: problem.model.clone(),
                mode: p.mode.name(),
                stretch: p.stretch,
                why: f.to_string(),
            }
        }
    }
}
