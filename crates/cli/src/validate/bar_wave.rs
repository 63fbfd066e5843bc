//! Bar wave (`docs/reference-cases.md`): a fixed–free bar, ν = 0, released from a uniform
//! pre-strain ε₀. The free end's displacement is a triangle wave of amplitude ε₀ L and
//! period 4L/c, c = sqrt(E/ρ); as a series, at material point X,
//! u(X, t) = Σₙ 8 ε₀ L (−1)ⁿ⁺¹ sin(kₙ X) cos(ωₙ t) / ((2n−1)² π²),
//! kₙ = (2n−1) π / (2L), ωₙ = c kₙ (at X = L this is the issue's
//! Σ 8 ε₀ L cos(ωₙ t) / ((2n−1)² π²)).
//!
//! The 5 m bar: L = 5 m, E = 100 Pa, ρ = 100 kg/m³ (c = 1 m/s, period 20 s),
//! ε₀ = 0.002. The cross-section is 2 × 2 cells (with ν = 0 the 1D answer does not
//! depend on it), 2 particles per cell per axis; the root is a sticky half-space
//! collider at the bar's end. Error measure: the RMS over one period of the free end
//! layer's displacement minus the series, relative to ε₀ L.

use std::sync::Arc;
use std::time::Instant;

use deform_core::solver::{run_until, Solver};
use deform_core::Real;
use deform_materials::elastic::fixed_corotated::FixedCorotated;
use deform_mpm::{
    Body, Collider, Kernel, MaterialGroup, MpmParams, MpmSolver, Shape, Transfer, Volume, Wall,
};

use super::{observed_order, CaseResult, Plot, Report};

/// Bar length L, m.
pub const L: f64 = 5.0;
/// Young's modulus, Pa.
pub const E: f64 = 100.0;
/// Density, kg/m³.
pub const RHO: f64 = 100.0;
/// Pre-strain.
pub const EPS0: f64 = 0.002;

/// The series displacement at material point `x` (m) and time `t` (s), 400 terms.
pub fn series(x: f64, t: f64) -> f64 {
    let c = (E / RHO).sqrt();
    let pi = std::f64::consts::PI;
    (1..=400)
        .map(|n| {
            let m = (2 * n - 1) as f64;
            let k = m * pi / (2.0 * L);
            let sign = if n % 2 == 1 { 1.0 } else { -1.0 };
            8.0 * EPS0 * L * sign * (k * x).sin() * (c * k * t).cos() / (m * m * pi * pi)
        })
        .sum()
}

/// One configuration of the bar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BarConfig {
    /// Cells along L.
    pub cells: usize,
    /// Kernel.
    pub kernel: Kernel,
    /// Transfer.
    pub transfer: Transfer,
    /// f32 instead of f64.
    pub f32: bool,
    /// Threads (`None`: the global pool).
    pub threads: Option<usize>,
}

impl BarConfig {
    /// `quadratic APIC f64` etc.
    pub fn variant(&self) -> String {
        format!(
            "{} {} {}",
            match self.kernel {
                Kernel::Quadratic => "quadratic",
                Kernel::Cubic => "cubic",
            },
            match self.transfer {
                Transfer::Apic => "APIC",
                Transfer::PicFlip => "PIC/FLIP",
            },
            if self.f32 { "f32" } else { "f64" }
        )
    }
}

/// Result of one bar run.
#[derive(Clone, Debug)]
pub struct BarRun {
    /// Relative RMS error over one period.
    pub error: f64,
    /// Wall time of the stepping, s.
    pub wall_s: f64,
    /// Particles.
    pub particles: usize,
    /// Steps.
    pub steps: usize,
    /// (t, u) of the free end.
    pub series: Vec<(f64, f64)>,
    /// (t, u) of the analytic answer at the same times.
    pub exact: Vec<(f64, f64)>,
    /// Step error, if the run failed.
    pub failure: Option<String>,
}

fn run_t<T: Real>(cfg: &BarConfig) -> BarRun {
    let dx = L / cfg.cells as f64;
    let h = dx / 2.0;
    let x0 = 4.0 * dx;
    let mut params = MpmParams::new(
        [0.0; 3],
        [x0 + L * (1.0 + 2.0 * EPS0) + 4.0 * dx, 6.0 * dx, 6.0 * dx],
        dx,
    );
    params.gravity = [0.0; 3];
    params.wall = Wall::None;
    params.kernel = cfg.kernel;
    params.transfer = cfg.transfer;
    params.threads = cfg.threads;
    let law = Arc::new(FixedCorotated::<T>::new(E / 2.0, 0.0));
    let materials = vec![MaterialGroup {
        name: "bar".into(),
        law,
        density: RHO,
    }];
    let nx = (L / h).round() as usize;
    let mut positions = Vec::with_capacity(nx * 16);
    for i in 0..nx {
        for j in 0..4 {
            for k in 0..4 {
                let xr = (i as f64 + 0.5) * h;
                positions.push([
                    x0 + xr * (1.0 + EPS0),
                    2.0 * dx + (j as f64 + 0.5) * h,
                    2.0 * dx + (k as f64 + 0.5) * h,
                ]);
            }
        }
    }
    let mut body = Body::new(0, positions, Volume::Uniform(h * h * h));
    body.deformation_gradient = [[1.0 + EPS0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let root = Collider::new_static(
        "root",
        Shape::HalfSpace {
            normal: [1.0, 0.0, 0.0],
        },
        [x0, 0.0, 0.0],
    );
    let fail = |e: String| BarRun {
        error: f64::INFINITY,
        wall_s: 0.0,
        particles: 0,
        steps: 0,
        series: vec![],
        exact: vec![],
        failure: Some(e),
    };
    let mut s = match MpmSolver::<T>::new(params, materials, vec![body], vec![root], vec![]) {
        Ok(s) => s,
        Err(e) => return fail(e.to_string()),
    };
    let c = (E / RHO).sqrt();
    let period = 4.0 * L / c;
    let x_tip = (nx as f64 - 0.5) * h;
    let tip_first = (nx - 1) * 16;
    let tip = |s: &MpmSolver<T>| {
        let p = s.particles();
        let mut sum = 0.0;
        for (k, &id) in p.ids().iter().enumerate() {
            if id as usize >= tip_first {
                sum += p.positions()[k].x.to_f64();
            }
        }
        sum / 16.0 - x0 - x_tip
    };
    let mut out = vec![(0.0, tip(&s))];
    let mut exact = vec![(0.0, series(x_tip, 0.0))];
    let t0 = Instant::now();
    let mut steps = 0;
    let run = run_until(
        &mut s,
        period,
        0.0,
        |s| s.stable_dt().min(period - s.time() + 1e-12),
        |s| {
            steps += 1;
            out.push((s.time(), tip(s)));
            exact.push((s.time(), series(x_tip, s.time())));
        },
    );
    let failure = run.err().map(|e| e.to_string());
    let wall_s = t0.elapsed().as_secs_f64();
    // RMS over time, weighted by the step lengths (trapezoid).
    let mut num = 0.0;
    let mut den = 0.0;
    for k in 1..out.len() {
        let w = out[k].0 - out[k - 1].0;
        let e0 = out[k - 1].1 - exact[k - 1].1;
        let e1 = out[k].1 - exact[k].1;
        num += 0.5 * w * (e0 * e0 + e1 * e1);
        den += w;
    }
    let error = if failure.is_some() || den <= 0.0 {
        f64::INFINITY
    } else {
        (num / den).sqrt() / (EPS0 * L)
    };
    BarRun {
        error,
        wall_s,
        particles: s.particle_count(),
        steps,
        series: out,
        exact,
        failure,
    }
}

/// Runs the bar in one configuration for one period at dt = stable_dt (CFL 0.5).
pub fn run(cfg: &BarConfig) -> BarRun {
    if cfg.f32 {
        run_t::<f32>(cfg)
    } else {
        run_t::<f64>(cfg)
    }
}

/// The validation rows: a resolution study per variant, the observed order, and the
/// trajectory plot of the finest run against the series.
pub fn validate(quick: bool, r: &mut Report) {
    let cells: &[usize] = if quick {
        &[20, 40, 80]
    } else {
        &[20, 40, 80, 160, 320]
    };
    let variants = [
        (Kernel::Quadratic, Transfer::Apic),
        (Kernel::Cubic, Transfer::Apic),
        (Kernel::Quadratic, Transfer::PicFlip),
        (Kernel::Cubic, Transfer::PicFlip),
    ];
    // Tolerance of the finest run of each study, and the least observed order.
    let tol = if quick { 0.05 } else { 0.02 };
    let mut conv_curves = Vec::new();
    for (kernel, transfer) in variants {
        let mut pts = Vec::new();
        let mut last = None;
        for (i, &n) in cells.iter().enumerate() {
            let cfg = BarConfig {
                cells: n,
                kernel,
                transfer,
                f32: false,
                threads: None,
            };
            let run = run(&cfg);
            if let Some(f) = &run.failure {
                r.notes
                    .push(format!("bar wave {} {n} cells: {f}", cfg.variant()));
            }
            let res = format!("{n} cells along L, {} particles", run.particles);
            let row = if i + 1 == cells.len() {
                CaseResult::below(
                    "bar-wave",
                    "mpm",
                    &cfg.variant(),
                    res,
                    "RMS(u − series) / (ε₀ L), one period",
                    run.error,
                    tol,
                    run.wall_s,
                )
            } else {
                CaseResult::info(
                    "bar-wave",
                    "mpm",
                    &cfg.variant(),
                    res,
                    "RMS(u − series) / (ε₀ L), one period",
                    run.error,
                    run.wall_s,
                )
            };
            r.results.push(row);
            pts.push((L / n as f64, run.error));
            last = Some((cfg, run));
        }
        let p = observed_order(&pts);
        let (cfg, run) = last.expect("at least one resolution");
        r.results.push(CaseResult {
            case: "bar-wave".into(),
            solver: "mpm".into(),
            variant: cfg.variant(),
            resolution: format!("{}…{} cells", cells[0], cells[cells.len() - 1]),
            measure: "observed order (log–log slope of error vs dx)".into(),
            error: p,
            tolerance: "≥ 0.5".into(),
            wall_s: 0.0,
            pass: p >= 0.5,
        });
        r.notes.push(format!(
            "bar wave {}: observed order {p:.2} over {:?} cells",
            cfg.variant(),
            cells
        ));
        conv_curves.push((format!("{} (order {p:.2})", cfg.variant()), pts, true));
        if kernel == Kernel::Quadratic && transfer == Transfer::Apic {
            let stride = (run.series.len() / 400).max(1);
            r.plots.push(Plot {
                file: "bar_wave.svg".into(),
                title: format!(
                    "bar wave: free-end displacement, {} cells, {}",
                    cfg.cells,
                    cfg.variant()
                ),
                x_label: "t (s)".into(),
                y_label: "u(L, t) (m)".into(),
                log: false,
                curves: vec![
                    ("series".into(), run.exact.clone(), true),
                    (
                        "MPM".into(),
                        run.series.iter().step_by(stride).cloned().collect(),
                        false,
                    ),
                ],
            });
        }
    }
    r.plots.push(Plot {
        file: "bar_wave_convergence.svg".into(),
        title: "bar wave: error vs grid spacing".into(),
        x_label: "dx (m)".into(),
        y_label: "RMS error / (ε₀ L)".into(),
        log: true,
        curves: conv_curves,
    });
}
