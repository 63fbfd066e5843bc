//! The least-squares problem: a registered law, its fixed parameters, the free ones, and
//! the data; its residuals and Jacobian.
//!
//! For each data point the law's nominal stress P₁₁ is evaluated in the point's
//! homogeneous deformation, the lateral stretches solved so that the lateral stresses
//! vanish (`deform_materials::curves::deformation`, sweeping each mode's points outwards
//! from λ = 1 so each solve starts from its neighbour). The residual is
//! rᵢ = wₘ (P₁₁ − Pᵢ) (absolute, Pa) or rᵢ = wₘ (P₁₁ − Pᵢ)/|Pᵢ| (relative), wₘ the weight
//! of the point's mode.
//!
//! **Jacobian.** Where the law gives its parameter sensitivities
//! (`deform_materials::sensitivity`), dP₁₁/dθ = ∂ψ₁/∂θ − H₁f H_ff⁻¹ ∂ψ_f/∂θ (f the free
//! lateral indices, H = ∂²ψ/∂σ² from the law's tangent): the total derivative with the
//! lateral stretches kept in equilibrium. Otherwise central finite differences of the
//! residuals, step 10⁻⁶ of the parameter's scale.

use std::collections::BTreeMap;
use std::sync::Arc;

use deform_core::material::{MaterialFactory, Params};
use deform_core::math::{Mat3, Vec3};
use deform_core::Material;
use deform_materials::curves::{deformation, PointFailure};
use deform_materials::sensitivity::{stress_sensitivity, StressSensitivity};

use crate::data::{Point, TestMode};
use crate::param::FreeParam;
use crate::FitError;

/// Absolute or relative residuals.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Residual {
    /// P₁₁ − P, Pa.
    Absolute,
    /// (P₁₁ − P)/|P|.
    Relative,
}

impl Residual {
    /// The name users type.
    pub fn name(self) -> &'static str {
        match self {
            Residual::Absolute => "absolute",
            Residual::Relative => "relative",
        }
    }
}

/// How the Jacobian is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JacobianKind {
    /// From the law's parameter sensitivities.
    Analytic,
    /// Central finite differences.
    FiniteDifference,
}

impl JacobianKind {
    /// Name in the fit's report files (`fit.md`, `fit.json`).
    pub fn name(self) -> &'static str {
        match self {
            JacobianKind::Analytic => "analytic",
            JacobianKind::FiniteDifference => "finite-difference",
        }
    }
}

/// Why a parameter vector could not be evaluated.
#[derive(Debug)]
pub enum EvalFailure {
    /// The model refused the table.
    Model(String),
    /// A point has no value (index into the data).
    Point(usize, PointFailure),
}

/// The model's predictions at one parameter vector.
pub struct Prediction {
    /// P₁₁ per data point, Pa.
    pub stress: Vec<f64>,
    /// The principal stretches of each point's deformation.
    pub stretches: Vec<Vec3<f64>>,
    /// The law.
    pub law: Arc<dyn Material<f64>>,
}

/// A fit problem (built and checked by [`Problem::new`]).
pub struct Problem {
    /// The model's name.
    pub model: String,
    factory: Arc<dyn MaterialFactory>,
    base: Params,
    /// The free parameters.
    pub free: Vec<FreeParam>,
    /// The fixed parameters (`--fix`).
    pub fixed: Vec<(String, f64)>,
    /// The data.
    pub points: Vec<Point>,
    /// Residual kind.
    pub residual: Residual,
    weights: Vec<f64>,
    /// Per mode, the point indices in sweep order (outwards from λ = 1).
    order: Vec<(TestMode, Vec<usize>)>,
    /// The Jacobian in use.
    pub jacobian: JacobianKind,
}

impl Problem {
    /// Checks the names against the model's schema (unknown parameter: an error) and
    /// builds the problem. Bounds are the intersection of the given ones with the
    /// parameter's own allowed range.
    pub fn new(
        factory: Arc<dyn MaterialFactory>,
        mut free: Vec<FreeParam>,
        fixed: Vec<(String, f64)>,
        points: Vec<Point>,
        residual: Residual,
        weights: &BTreeMap<TestMode, f64>,
    ) -> Result<Problem, FitError> {
        let info = factory.info().clone();
        let model = info.name.clone();
        let accepted: Vec<&str> = info.params.iter().map(|s| s.name).collect();
        let unknown = |arg: &str, name: &str| FitError::UnknownParameter {
            arg: arg.to_string(),
            name: name.to_string(),
            model: model.clone(),
            accepted: accepted.join(", "),
        };
        let mut base = Params::new();
        for (name, v) in &fixed {
            if !accepted.contains(&name.as_str()) {
                return Err(unknown(&format!("--fix {name}={v}"), name));
            }
            base.insert(name, *v);
        }
        if free.is_empty() {
            return Err(FitError::Argument {
                arg: "--param".into(),
                why: "give at least one parameter to fit (NAME=START[:MIN:MAX])".into(),
            });
        }
        for k in 0..free.len() {
            if free[..k].iter().any(|q| q.name == free[k].name) {
                return Err(FitError::Argument {
                    arg: free[k].arg.clone(),
                    why: format!("`{}` is given twice", free[k].name),
                });
            }
        }
        for p in free.iter_mut() {
            let spec = info
                .params
                .iter()
                .find(|s| s.name == p.name)
                .ok_or_else(|| unknown(&p.arg, &p.name))?;
            if fixed.iter().any(|(n, _)| *n == p.name) {
                return Err(FitError::Argument {
                    arg: p.arg.clone(),
                    why: format!("`{}` is both fitted and fixed", p.name),
                });
            }
            p.min = p.min.max(spec.min);
            p.max = p.max.min(spec.max);
            if !(p.start > p.min || (spec.min_inclusive && p.start >= p.min))
                || !(p.start < p.max || (spec.max_inclusive && p.start <= p.max))
            {
                return Err(FitError::Argument {
                    arg: p.arg.clone(),
                    why: format!("START is outside the allowed range {}", spec.range_text()),
                });
            }
        }
        let weights = points
            .iter()
            .map(|p| weights.get(&p.mode).copied().unwrap_or(1.0))
            .collect();
        if residual == Residual::Relative {
            if let Some(p) = points.iter().find(|p| p.stress == 0.0) {
                return Err(FitError::Data {
                    at: p.at.clone(),
                    column: None,
                    why: "a relative residual needs a nonzero stress".into(),
                });
            }
        }
        let mut order = Vec::new();
        for mode in TestMode::ALL {
            let mut idx: Vec<usize> = (0..points.len())
                .filter(|&i| points[i].mode == mode)
                .collect();
            if idx.is_empty() {
                continue;
            }
            idx.sort_by(|&a, &b| points[a].stretch.total_cmp(&points[b].stretch));
            let centre = (0..idx.len())
                .min_by(|&a, &b| {
                    points[idx[a]]
                        .stretch
                        .ln()
                        .abs()
                        .total_cmp(&points[idx[b]].stretch.ln().abs())
                })
                .unwrap_or(0);
            let mut sweep: Vec<usize> = idx[centre..].to_vec();
            sweep.extend(idx[..centre].iter().rev());
            order.push((mode, sweep));
        }
        let mut problem = Problem {
            model,
            factory,
            base,
            free,
            fixed,
            points,
            residual,
            weights,
            order,
            jacobian: JacobianKind::FiniteDifference,
        };
        // Analytic when the law gives sensitivities for every free parameter.
        let start = problem.start();
        if let Ok(Some(s)) = stress_sensitivity(&problem.model, &problem.table(&start)) {
            let names = s.names();
            if problem
                .free
                .iter()
                .all(|p| names.contains(&p.name.as_str()))
            {
                problem.jacobian = JacobianKind::Analytic;
            }
        }
        Ok(problem)
    }

    /// The start vector.
    pub fn start(&self) -> Vec<f64> {
        self.free.iter().map(|p| p.start).collect()
    }

    /// The full parameter table at the free values `x`.
    pub fn table(&self, x: &[f64]) -> Params {
        let mut p = self.base.clone();
        for (f, v) in self.free.iter().zip(x) {
            p.insert(&f.name, *v);
        }
        p
    }

    /// Every parameter by name (fixed and free at `x`).
    pub fn named(&self, x: &[f64]) -> BTreeMap<String, f64> {
        let mut m: BTreeMap<String, f64> = self.fixed.iter().cloned().collect();
        for (f, v) in self.free.iter().zip(x) {
            m.insert(f.name.clone(), *v);
        }
        m
    }

    /// The law at `x`.
    pub fn law(&self, x: &[f64]) -> Result<Arc<dyn Material<f64>>, EvalFailure> {
        self.factory
            .create_f64(self.table(x))
            .map_err(|e| EvalFailure::Model(e.to_string()))
    }

    /// P₁₁ at every data point.
    pub fn predict(&self, x: &[f64]) -> Result<Prediction, EvalFailure> {
        let law = self.law(x)?;
        let n = self.points.len();
        let mut stress = vec![0.0; n];
        let mut stretches = vec![Vec3::zeros(); n];
        for (mode, sweep) in &self.order {
            let cm = mode.curve_mode();
            let mut lateral = guess(*mode, self.points[sweep[0]].stretch);
            let mut centre = lateral;
            let mut turned = false;
            for (k, &i) in sweep.iter().enumerate() {
                let s = self.points[i].stretch;
                // The sweep turns back at the centre: continue from its solution.
                if k > 0 && !turned && s < self.points[sweep[0]].stretch {
                    lateral = centre;
                    turned = true;
                }
                let f = match deformation(law.as_ref(), cm, s, &mut lateral) {
                    Ok(f) => f,
                    Err(_) => {
                        lateral = guess(*mode, s);
                        deformation(law.as_ref(), cm, s, &mut lateral)
                            .map_err(|e| EvalFailure::Point(i, e))?
                    }
                };
                let p = law.first_piola(&f)[(0, 0)];
                if !p.is_finite() {
                    return Err(EvalFailure::Point(i, PointFailure::NonFinite));
                }
                stress[i] = p;
                stretches[i] = f.diagonal();
                if k == 0 {
                    centre = lateral;
                }
            }
        }
        Ok(Prediction {
            stress,
            stretches,
            law,
        })
    }

    /// Residuals of a prediction.
    pub fn residuals(&self, pred: &[f64]) -> Vec<f64> {
        self.points
            .iter()
            .zip(pred)
            .zip(&self.weights)
            .map(|((p, y), w)| match self.residual {
                Residual::Absolute => w * (y - p.stress),
                Residual::Relative => w * (y - p.stress) / p.stress.abs(),
            })
            .collect()
    }

    /// Residual scale factor of point `i` (∂rᵢ/∂P₁₁).
    fn scale(&self, i: usize) -> f64 {
        match self.residual {
            Residual::Absolute => self.weights[i],
            Residual::Relative => self.weights[i] / self.points[i].stress.abs(),
        }
    }

    /// ∂r/∂x (rows: points, columns: free parameters) at `x`, by [`Problem::jacobian`].
    pub fn jacobian_at(&self, x: &[f64]) -> Result<Vec<Vec<f64>>, EvalFailure> {
        match self.jacobian {
            JacobianKind::Analytic => self.analytic_jacobian(x),
            JacobianKind::FiniteDifference => self.fd_jacobian(x),
        }
    }

    /// The analytic Jacobian (only when [`JacobianKind::Analytic`] is available).
    pub fn analytic_jacobian(&self, x: &[f64]) -> Result<Vec<Vec<f64>>, EvalFailure> {
        let pred = self.predict(x)?;
        let sens = stress_sensitivity(&self.model, &self.table(x))
            .map_err(|e| EvalFailure::Model(e.to_string()))?
            .ok_or_else(|| EvalFailure::Model("no analytic sensitivities".into()))?;
        let names = sens.names();
        let cols: Vec<usize> = self
            .free
            .iter()
            .map(|p| {
                names
                    .iter()
                    .position(|n| *n == p.name)
                    .unwrap_or(usize::MAX)
            })
            .collect();
        let mut jac = vec![vec![0.0; x.len()]; self.points.len()];
        for (i, row) in jac.iter_mut().enumerate() {
            let d = total_sensitivity(
                pred.law.as_ref(),
                sens.as_ref(),
                self.points[i].mode,
                &pred.stretches[i],
            );
            for (k, &c) in cols.iter().enumerate() {
                row[k] = if c == usize::MAX {
                    0.0
                } else {
                    d[c] * self.scale(i)
                };
            }
        }
        Ok(jac)
    }

    /// Central finite differences of the residuals (one-sided at a bound).
    pub fn fd_jacobian(&self, x: &[f64]) -> Result<Vec<Vec<f64>>, EvalFailure> {
        let mut jac = vec![vec![0.0; x.len()]; self.points.len()];
        for k in 0..x.len() {
            let p = &self.free[k];
            let scale = if x[k] != 0.0 {
                x[k].abs()
            } else if p.start != 0.0 {
                p.start.abs()
            } else {
                1.0
            };
            let h = 1e-6 * scale;
            let (lo, hi) = (x[k] - h, x[k] + h);
            let (a, b) = (
                if lo > p.min { lo } else { x[k] },
                if hi < p.max { hi } else { x[k] },
            );
            let eval = |v: f64| -> Result<Vec<f64>, EvalFailure> {
                let mut y = x.to_vec();
                y[k] = v;
                Ok(self.predict(&y)?.stress)
            };
            let (pa, pb) = (eval(a)?, eval(b)?);
            for i in 0..self.points.len() {
                jac[i][k] = (pb[i] - pa[i]) / (b - a) * self.scale(i);
            }
        }
        Ok(jac)
    }
}

/// dP₁₁/dθ for every sensitivity parameter at the equilibrium stretches `s` of `mode`.
fn total_sensitivity(
    law: &dyn Material<f64>,
    sens: &dyn StressSensitivity,
    mode: TestMode,
    s: &Vec3<f64>,
) -> Vec<f64> {
    let f = Mat3::from_diagonal(s);
    let free = mode.free();
    // H_ij = ∂²ψ/∂σᵢ∂σⱼ = dP[eⱼ eⱼᵀ]_ii at a diagonal F.
    let h = |i: usize, j: usize| {
        let mut df = Mat3::zeros();
        df[(j, j)] = 1.0;
        law.first_piola_differential(&f, &df)[(i, i)]
    };
    let d = sens.dstress(s);
    d.iter()
        .map(|g| match free {
            [a] => g[0] - h(0, *a) * g[*a] / h(*a, *a),
            [a, b] => {
                let (haa, hab, hba, hbb) = (h(*a, *a), h(*a, *b), h(*b, *a), h(*b, *b));
                let det = haa * hbb - hab * hba;
                let ya = (hbb * g[*a] - hab * g[*b]) / det;
                let yb = (-hba * g[*a] + haa * g[*b]) / det;
                g[0] - h(0, *a) * ya - h(0, *b) * yb
            }
            _ => g[0],
        })
        .collect()
}

/// The incompressible guess of the lateral stretches at `s`.
pub fn guess(mode: TestMode, s: f64) -> [f64; 2] {
    let g = match mode {
        TestMode::Uniaxial => s.powf(-0.5),
        TestMode::Biaxial => s.powi(-2),
        TestMode::Planar => 1.0 / s,
    };
    [g, g]
}
