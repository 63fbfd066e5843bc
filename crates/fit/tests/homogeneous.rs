//! Fits of laws to their own curves, the Jacobian against finite differences, bounds,
//! and every kind of bad input.

use std::collections::BTreeMap;
use std::path::Path;

use deform_core::material::Params;
use deform_fit::data::{parse_csv, Point, TestMode};
use deform_fit::param::parse_free;
use deform_fit::problem::JacobianKind;
use deform_fit::{FitError, Problem, Residual};
use deform_materials::curves::{curve, StressMeasure};

/// Synthetic data of `model` with `truth`: every mode at stretches 1.1 … 3.
fn synthetic(model: &str, truth: &[(&str, f64)]) -> Vec<Point> {
    let mut p = Params::new();
    for (k, v) in truth {
        p.insert(k, *v);
    }
    let law = deform_materials::registry()
        .create::<f64>(model, p)
        .unwrap();
    let s: Vec<f64> = (1..=20).map(|k| 1.0 + 0.1 * k as f64).collect();
    let mut text = String::from("mode,stretch,nominal_stress\n");
    for mode in TestMode::ALL {
        for (x, y) in s.iter().zip(curve(
            law.as_ref(),
            mode.curve_mode(),
            StressMeasure::Nominal,
            &s,
        )) {
            text.push_str(&format!("{},{x},{:e}\n", mode.name(), y.unwrap()));
        }
    }
    parse_csv(Path::new("synthetic.csv"), &text).unwrap()
}

fn problem(
    model: &str,
    free: &[&str],
    fixed: &[(&str, f64)],
    points: Vec<Point>,
    residual: Residual,
) -> Result<Problem, FitError> {
    let reg = deform_materials::registry();
    Problem::new(
        reg.get(model).unwrap().clone(),
        free.iter().map(|a| parse_free(a).unwrap()).collect(),
        fixed.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        points,
        residual,
        &BTreeMap::new(),
    )
}

/// Fits `model` to its own curves from starts 30 % off and checks the recovery.
fn recovers(model: &str, truth: &[(&str, f64)], fit: &[&str], kind: JacobianKind) {
    let points = synthetic(model, truth);
    let free: Vec<String> = truth
        .iter()
        .filter(|(n, _)| fit.contains(n))
        .enumerate()
        .map(|(k, (n, v))| format!("{n}={}", v * if k % 2 == 0 { 1.3 } else { 0.7 }))
        .collect();
    let fixed: Vec<(&str, f64)> = truth
        .iter()
        .filter(|(n, _)| !fit.contains(n))
        .copied()
        .collect();
    let free: Vec<&str> = free.iter().map(String::as_str).collect();
    for residual in [Residual::Absolute, Residual::Relative] {
        let p = problem(model, &free, &fixed, points.clone(), residual).unwrap();
        assert_eq!(p.jacobian, kind, "{model}");
        let r = deform_fit::run(&p, &BTreeMap::new()).unwrap();
        for (n, v) in truth {
            let got = r.params[*n];
            assert!(
                ((got - v) / v).abs() < 1e-6,
                "{model} ({residual:?}): {n} = {got}, truth {v} ({})",
                r.termination
            );
        }
        for e in r.errors.values() {
            assert!(e.mean_rel < 1e-6, "{model}: {e:?}");
        }
        println!(
            "{model} {residual:?}: {} evaluations, {:.3} s",
            r.evaluations, r.wall_time_s
        );
    }
}

#[test]
fn fits_recover_their_own_parameters() {
    let k = 5e7;
    recovers(
        "ogden",
        &[
            ("mu1", 4e5),
            ("alpha1", 1.8),
            ("mu2", 2e3),
            ("alpha2", 5.0),
            ("kappa", k),
        ],
        &["mu1", "alpha1", "mu2", "alpha2"],
        JacobianKind::Analytic,
    );
    recovers(
        "yeoh",
        &[("c10", 2e5), ("c20", -2e3), ("c30", 50.0), ("kappa", k)],
        &["c10", "c20", "c30"],
        JacobianKind::Analytic,
    );
    recovers(
        "gent",
        &[("mu", 3e5), ("jm", 80.0), ("kappa", k)],
        &["mu", "jm"],
        JacobianKind::Analytic,
    );
    recovers(
        "arruda-boyce",
        &[("mu", 3e5), ("lambda_m", 4.0), ("kappa", k)],
        &["mu", "lambda_m"],
        JacobianKind::Analytic,
    );
    // A plugin law without sensitivities: finite differences.
    recovers(
        "mooney-rivlin",
        &[("c10", 1.6e5), ("c01", 1.5e4), ("kappa", k)],
        &["c10", "c01"],
        JacobianKind::FiniteDifference,
    );
}

#[test]
fn analytic_jacobian_matches_finite_differences() {
    let k = 5e6;
    let cases: [(&str, Vec<(&str, f64)>); 4] = [
        (
            "ogden",
            vec![
                ("mu1", 4e5),
                ("alpha1", 1.8),
                ("mu2", 2e3),
                ("alpha2", 5.0),
                ("mu3", -1e4),
                ("alpha3", -2.0),
                ("kappa", k),
            ],
        ),
        (
            "yeoh",
            vec![("c10", 2e5), ("c20", -2e3), ("c30", 50.0), ("kappa", k)],
        ),
        ("gent", vec![("mu", 3e5), ("jm", 30.0), ("kappa", k)]),
        (
            "arruda-boyce",
            vec![("mu", 3e5), ("lambda_m", 3.0), ("kappa", k)],
        ),
    ];
    for (model, truth) in cases {
        let points = synthetic(model, &truth);
        let free: Vec<String> = truth.iter().map(|(n, v)| format!("{n}={v}")).collect();
        let free: Vec<&str> = free.iter().map(String::as_str).collect();
        let p = problem(model, &free, &[], points, Residual::Absolute).unwrap();
        let x = p.start();
        let a = p.analytic_jacobian(&x).unwrap();
        let f = p.fd_jacobian(&x).unwrap();
        for k in 0..x.len() {
            let norm = f.iter().map(|r| r[k] * r[k]).sum::<f64>().sqrt();
            let err = a
                .iter()
                .zip(&f)
                .map(|(ra, rf)| (ra[k] - rf[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(
                err <= 1e-5 * norm,
                "{model} ∂/∂{}: |analytic − fd| = {err:e}, |fd| = {norm:e}",
                truth[k].0
            );
        }
    }
}

#[test]
fn bounds_are_respected() {
    // The truth c10 = 2e5 lies outside [1e4, 1.5e5]: the fit stops on the bound.
    let points = synthetic("yeoh", &[("c10", 2e5), ("c20", -2e3), ("kappa", 5e7)]);
    let p = problem(
        "yeoh",
        &["c10=1e5:1e4:1.5e5", "c20=0:-1e3:1e3"],
        &[("kappa", 5e7)],
        points,
        Residual::Absolute,
    )
    .unwrap();
    let r = deform_fit::run(&p, &BTreeMap::new()).unwrap();
    let (c10, c20) = (r.params["c10"], r.params["c20"]);
    assert!((1e4..=1.5e5).contains(&c10), "c10 = {c10}");
    assert!((-1e3..=1e3).contains(&c20), "c20 = {c20}");
    assert!(
        c10 > 1.49e5,
        "the best fit within the bounds presses on c10's bound: {c10}"
    );
}

#[test]
fn every_bad_input_is_a_located_error() {
    let points = synthetic("gent", &[("mu", 3e5), ("jm", 80.0), ("kappa", 5e7)]);
    let fixed = [("kappa", 5e7)];
    // An unknown parameter.
    let e = problem(
        "gent",
        &["mu=3e5", "mu2=1"],
        &fixed,
        points.clone(),
        Residual::Absolute,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.contains("`mu2=1`") && e.contains("unknown parameter `mu2` of model `gent`"),
        "{e}"
    );
    let e = problem(
        "gent",
        &["mu=3e5"],
        &[("jn", 1.0)],
        points.clone(),
        Residual::Absolute,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("unknown parameter `jn`"), "{e}");
    // A mode the law cannot evaluate: with Jm = 2 the chains lock before λ = 3.
    let p = problem(
        "gent",
        &["mu=3e5"],
        &[("jm", 2.0), ("kappa", 5e7)],
        points.clone(),
        Residual::Absolute,
    )
    .unwrap();
    let e = deform_fit::run(&p, &BTreeMap::new()).unwrap_err();
    assert!(
        matches!(e, FitError::Unevaluable { .. }) && e.is_input(),
        "{e}"
    );
    let e = e.to_string();
    assert!(
        e.starts_with("synthetic.csv:") && e.contains("cannot evaluate mode `uniaxial`"),
        "{e}"
    );
    // Data that do not determine a parameter: fewer points than parameters …
    let two = points[..1].to_vec();
    let p = problem(
        "gent",
        &["mu=3e5", "jm=50"],
        &fixed,
        two,
        Residual::Absolute,
    )
    .unwrap();
    let e = deform_fit::run(&p, &BTreeMap::new())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("do not determine") && e.contains("1 data point(s)"),
        "{e}"
    );
    // … a parameter without effect (μ₂ = 0 makes α₂ irrelevant) …
    let op = synthetic("ogden", &[("mu1", 4e5), ("alpha1", 2.0), ("kappa", 5e7)]);
    let p = problem(
        "ogden",
        &["mu1=3e5", "alpha2=3"],
        &[("alpha1", 2.0), ("kappa", 5e7)],
        op.clone(),
        Residual::Absolute,
    )
    .unwrap();
    let e = deform_fit::run(&p, &BTreeMap::new())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("do not determine `alpha2`") && e.contains("no effect"),
        "{e}"
    );
    // … and two parameters with the same effect (α₁ = α₂: μ₁ and μ₂ trade off).
    let p = problem(
        "ogden",
        &["mu1=2e5", "mu2=2e5"],
        &[("alpha1", 2.0), ("alpha2", 2.0), ("kappa", 5e7)],
        op,
        Residual::Absolute,
    )
    .unwrap();
    let e = deform_fit::run(&p, &BTreeMap::new())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("do not determine `mu") && e.contains("cannot be told apart"),
        "{e}"
    );
    // A start outside the law's range, and a malformed --param.
    let e = problem(
        "gent",
        &["mu=-1"],
        &fixed,
        points.clone(),
        Residual::Absolute,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.contains("`mu=-1`") && e.contains("outside the allowed range"),
        "{e}"
    );
    assert!(parse_free("mu=1:2").is_err());
}

#[test]
fn stability_check_flags_a_softening_law() {
    // Yeoh with a strongly negative C20 and no C30 softens: dP/dλ < 0 at large stretch.
    let law = deform_materials::registry()
        .create::<f64>(
            "yeoh",
            Params::new()
                .with("c10", 1e5)
                .with("c20", -2e4)
                .with("kappa", 5e7),
        )
        .unwrap();
    let s = deform_fit::stability::drucker(law.as_ref(), &[(TestMode::Uniaxial, 4.0)]);
    let uni = &s[0];
    assert_eq!(uni.mode, "uniaxial");
    assert!(!uni.stable && !uni.fails_at.is_empty(), "{uni:?}");
    let good = deform_materials::registry()
        .create::<f64>(
            "gent",
            Params::new()
                .with("mu", 3e5)
                .with("jm", 80.0)
                .with("kappa", 5e7),
        )
        .unwrap();
    let s = deform_fit::stability::drucker(good.as_ref(), &[(TestMode::Uniaxial, 4.0)]);
    assert!(s.iter().all(|m| m.stable), "{s:?}");
}
