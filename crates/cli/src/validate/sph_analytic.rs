//! The analytic cases of `docs/reference-cases.md` on the SPH solver (issues 4 and 6):
//! the 8-node bar (free-face force E A Δx / L and ω = √(k/m), explicit and
//! implicit), the cantilever under gravity against Euler–Bernoulli, and (full run only)
//! the 4000-particle bar against the triangle-wave series and the clamped bar of
//! `docs/reference-cases.md` against its reference frequencies. The studies themselves live in
//! `super::sph_studies` (and `crates/sph/tests/`); this file runs them for the table.

use std::time::Instant;

use super::signal::period_upward;
use super::sph_studies::{bar4000, cantilever_static_with, clamped_bar_with, BeamSetup};
use deform_core::solver::{run_until, ProbeReading, Solver};
use deform_sph::Integrator;
use deform_sph::{SphParams, SphSolver};

use super::{CaseResult, Report};

/// The 8-node bar (`deform_sph::cases::eight_node_bar`) of fixed corotated E = 100 Pa,
/// ν = 0, the free face stretched by `stretch` L.
fn bar8(stretch: f64, integrator: Integrator) -> Result<SphSolver, String> {
    let law = deform_materials::registry()
        .create::<f64>(
            "fixed-corotated",
            deform_core::material::Params::new()
                .with("youngs_modulus", 100.0)
                .with("poisson_ratio", 0.0),
        )
        .map_err(|e| e.to_string())?;
    let params = SphParams {
        integrator,
        ..Default::default()
    };
    deform_sph::cases::eight_node_bar(law, stretch, params).map_err(|e| e.to_string())
}

/// ω of the 8-node bar's free end over 0.5 s, and the amplitude at the end over the
/// initial one.
fn bar8_omega(integrator: Integrator, dt: f64) -> Result<(f64, f64), String> {
    let mut s = bar8(0.002, integrator)?;
    let mut r: Vec<ProbeReading> = Vec::new();
    let (mut t, mut x) = (vec![0.0], Vec::new());
    s.probe_readings(&mut r);
    x.push(r[0].position[0]);
    run_until(
        &mut s,
        0.5,
        1e-12,
        |_| dt,
        |s| {
            s.probe_readings(&mut r);
            t.push(s.time());
            x.push(r[0].position[0]);
        },
    )
    .map_err(|e| e.to_string())?;
    let p = period_upward(&t, &x);
    let tail = &x[x.len() * 9 / 10..];
    let amp_end = tail.iter().map(|v| (v - 0.01).abs()).fold(0.0, f64::max);
    Ok((2.0 * std::f64::consts::PI / p, amp_end / 2e-5))
}

/// Runs the SPH analytic cases (the long ones without `quick`).
pub fn run(quick: bool, r: &mut Report) {
    let note = |r: &mut Report, case: &str, e: String| r.notes.push(format!("{case} (sph): {e}"));
    // The 8-node bar: force.
    let t0 = Instant::now();
    match bar8(0.002, Integrator::SymplecticEuler) {
        Ok(s) => {
            let mut p: Vec<ProbeReading> = Vec::new();
            s.probe_readings(&mut p);
            r.results.push(CaseResult::below(
                "bar8-force",
                "sph",
                "cubic spline, fixed corotated",
                "8 particles",
                "abs(free-face force / (−E A Δx / L) − 1), E A Δx / L = 2e-5 N",
                (p[0].force[0] / -2e-5 - 1.0).abs(),
                0.01,
                t0.elapsed().as_secs_f64(),
            ));
        }
        Err(e) => note(r, "bar8-force", e),
    }
    // The 8-node bar: frequency.
    let omega = (1.0f64 / (4.0 * 100.0 * 1e-6 / 8.0)).sqrt();
    for (name, integrator, dt) in [
        ("explicit dt = 1e-4 s", Integrator::SymplecticEuler, 1e-4),
        ("Newmark dt = 2e-3 s", Integrator::Newmark, 2e-3),
    ] {
        let t0 = Instant::now();
        match bar8_omega(integrator, dt) {
            Ok((w, amp)) => {
                let wall = t0.elapsed().as_secs_f64();
                r.results.push(CaseResult::below(
                    "bar8-frequency",
                    "sph",
                    name,
                    "8 particles",
                    "abs(ω / √(k/m) − 1), √(k/m) = 141.42 rad/s",
                    (w / omega - 1.0).abs(),
                    0.01,
                    wall,
                ));
                r.results.push(CaseResult::info(
                    "bar8-frequency",
                    "sph",
                    name,
                    "8 particles",
                    "amplitude after 0.5 s (11 periods) / initial",
                    amp,
                    wall,
                ));
            }
            Err(e) => note(r, "bar8-frequency", e),
        }
    }
    // Cantilever vs Euler–Bernoulli, second-order discretisation.
    let across: &[usize] = if quick { &[3, 4] } else { &[3, 4, 5] };
    for &n in across {
        let t0 = Instant::now();
        match cantilever_static_with(1.0, 0.1, n, &BeamSetup::second_order(0.1)) {
            Ok((d, eb)) => r.results.push(CaseResult::below(
                "cantilever",
                "sph",
                "second order (quadratic MLS, corrected quadrature), damped to rest",
                format!("{n} particles across"),
                "abs(tip deflection / Euler–Bernoulli − 1)",
                (d / eb - 1.0).abs(),
                0.05,
                t0.elapsed().as_secs_f64(),
            )),
            Err(e) => note(r, "cantilever", e.to_string()),
        }
    }
    if quick {
        return;
    }
    // The 4000-particle bar, 0.2 N, against the series over two periods.
    let t0 = Instant::now();
    match bar4000(0.002, Integrator::SymplecticEuler, None, 40.0, false) {
        Ok((dp, da, _, _, steps)) => {
            let wall = t0.elapsed().as_secs_f64();
            let res = format!("40 × 10 × 10 = 4000 particles, {steps} steps");
            r.results.push(CaseResult::below(
                "bar-wave",
                "sph",
                "cubic spline, explicit, 0.2 N",
                res.clone(),
                "abs(period / (4L/c) − 1), two periods",
                dp.abs(),
                0.03,
                wall,
            ));
            r.results.push(CaseResult::below(
                "bar-wave",
                "sph",
                "cubic spline, explicit, 0.2 N",
                res,
                "abs(amplitude / (ε₀ L) − 1)",
                da.abs(),
                0.05,
                wall,
            ));
        }
        Err(e) => note(r, "bar-wave", e.to_string()),
    }
    // The clamped bar of docs/reference-cases.md (5 across): longitudinal and bending.
    for (bending, reference, what) in [(false, 15.855, "longitudinal"), (true, 1.0182, "bending")] {
        let t0 = Instant::now();
        match clamped_bar_with(bending, 5e-5, &BeamSetup::second_order(0.1)) {
            Ok(f) => r.results.push(CaseResult::below(
                "clamped-bar",
                "sph",
                &format!("second order, explicit dt = 5e-5 s, {what}"),
                "5 particles across",
                &format!("abs(frequency / {reference} Hz − 1)"),
                (f / reference - 1.0).abs(),
                0.01,
                t0.elapsed().as_secs_f64(),
            )),
            Err(e) => note(r, "clamped-bar", e.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    /// The quick SPH rows, as CI runs them.
    #[test]
    fn quick_sph_cases_pass() {
        let mut r = super::Report::default();
        super::run(true, &mut r);
        for row in &r.results {
            println!(
                "{} {} {} = {:.4e} ({})",
                row.case, row.variant, row.resolution, row.error, row.tolerance
            );
        }
        assert!(r.notes.is_empty(), "{:?}", r.notes);
        assert_eq!(r.results.len(), 1 + 4 + 2);
        assert!(r.results.iter().all(|x| x.pass), "{:?}", r.results);
    }
}
