//! Homogeneous curves against closed forms derived by hand (here, independently of the
//! library's Newton solver: lateral stretches come from scalar equations solved by
//! bisection, or explicitly).

use deform_core::material::Params;
use deform_materials::curves::{curve, Mode, StressMeasure, StretchRange};

const MU: f64 = 100.0;
const LAMBDA: f64 = 27.78;

fn law(name: &str) -> std::sync::Arc<dyn deform_core::Material<f64>> {
    deform_materials::registry()
        .create::<f64>(name, Params::new().with("mu", MU).with("lambda", LAMBDA))
        .unwrap()
}

/// Root of a continuous `g` with a sign change on [lo, hi], to round-off.
fn bisect(g: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let glo = g(lo);
    assert!(glo * g(hi) < 0.0, "no bracket");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if (g(mid) > 0.0) == (glo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn stretches() -> Vec<f64> {
    "0.3:3.0:0.05".parse::<StretchRange>().unwrap().values()
}

fn assert_curve(name: &str, mode: Mode, measure: StressMeasure, closed: impl Fn(f64) -> f64) {
    let s = stretches();
    let got = curve(law(name).as_ref(), mode, measure, &s);
    for (x, g) in s.iter().zip(&got) {
        let want = closed(*x);
        let g = g.unwrap_or_else(|e| panic!("{name} {mode:?} at {x}: {e}"));
        let scale = want.abs().max(1e-300);
        // At s = 1 both are zero up to round-off: compare absolutely against μ there.
        let err = if want == 0.0 {
            g.abs() / MU
        } else {
            (g - want).abs() / scale
        };
        assert!(
            err < 1e-9,
            "{name} {mode:?} at stretch {x}: {g} vs closed form {want} (rel {err:e})"
        );
    }
}

// Principal: F = diag(s, 1, 1), J = s.

#[test]
fn principal_neo_hookean() {
    // P11 = μ(s − 1/s) + λ ln s / s.
    assert_curve(
        "neo-hookean",
        Mode::Principal,
        StressMeasure::Nominal,
        |s| MU * (s - 1.0 / s) + LAMBDA * s.ln() / s,
    );
}

#[test]
fn principal_stvk() {
    // E11 = (s² − 1)/2, S11 = (λ + 2μ) E11, P11 = s S11.
    assert_curve("stvk", Mode::Principal, StressMeasure::Nominal, |s| {
        s * (LAMBDA + 2.0 * MU) * (s * s - 1.0) / 2.0
    });
}

#[test]
fn principal_fixed_corotated() {
    // R = I, 2μ(s − 1) + λ(J − 1) cof11 with cof11 = 1.
    assert_curve(
        "fixed-corotated",
        Mode::Principal,
        StressMeasure::Nominal,
        |s| (2.0 * MU + LAMBDA) * (s - 1.0),
    );
}

#[test]
fn principal_cauchy_is_nominal_times_stretch_over_j() {
    // σ11 = P11 s / J = P11 for F = diag(s, 1, 1).
    assert_curve("neo-hookean", Mode::Principal, StressMeasure::Cauchy, |s| {
        MU * (s - 1.0 / s) + LAMBDA * s.ln() / s
    });
}

// Uniaxial: F = diag(s, a, a), P22 = 0.

#[test]
fn uniaxial_neo_hookean() {
    // P22 = μ(a − 1/a) + λ ln(s a²)/a = 0 ⇔ μ(x − 1) + λ ln(s x) = 0 with x = a²
    // (increasing in x); then P11 = μ(s − 1/s) + λ ln(s x)/s = μ(s − x/s).
    assert_curve("neo-hookean", Mode::Uniaxial, StressMeasure::Nominal, |s| {
        let x = bisect(|x| MU * (x - 1.0) + LAMBDA * (s * x).ln(), 1e-6, 1e3);
        MU * (s - x / s)
    });
}

#[test]
fn uniaxial_neo_hookean_cauchy() {
    // σ11 = P11 s / J = P11 / a².
    assert_curve("neo-hookean", Mode::Uniaxial, StressMeasure::Cauchy, |s| {
        let x = bisect(|x| MU * (x - 1.0) + LAMBDA * (s * x).ln(), 1e-6, 1e3);
        MU * (s - x / s) / x
    });
}

#[test]
fn uniaxial_stvk() {
    // S22 = 2μ E22 + λ(E11 + 2 E22) = 0 ⇒ E22 = −ν E11, ν = λ/(2(λ + μ)); then
    // S11 = E_Y E11 with E_Y = μ(3λ + 2μ)/(λ + μ) and P11 = s E_Y (s² − 1)/2.
    let e_young = MU * (3.0 * LAMBDA + 2.0 * MU) / (LAMBDA + MU);
    assert_curve("stvk", Mode::Uniaxial, StressMeasure::Nominal, |s| {
        s * e_young * (s * s - 1.0) / 2.0
    });
}

#[test]
fn uniaxial_fixed_corotated() {
    // cof F = diag(a², s a, s a); P22 = 2μ(a − 1) + λ(s a² − 1) s a = 0 (a cubic with one
    // root in (0, 1/√s]… bracketed on (0, 2]); P11 = 2μ(s − 1) + λ(s a² − 1) a².
    assert_curve(
        "fixed-corotated",
        Mode::Uniaxial,
        StressMeasure::Nominal,
        |s| {
            let a = bisect(
                |a| 2.0 * MU * (a - 1.0) + LAMBDA * (s * a * a - 1.0) * s * a,
                1e-9,
                2.0,
            );
            2.0 * MU * (s - 1.0) + LAMBDA * (s * a * a - 1.0) * a * a
        },
    );
}

// Equibiaxial and planar for the Neo-Hookean law.

#[test]
fn equibiaxial_and_planar_neo_hookean() {
    // Equibiaxial diag(s, s, c): P33 = μ(c − 1/c) + λ ln(s² c)/c = 0 ⇔ μ(c² − 1) + λ ln(s² c) = 0;
    // P11 = μ(s − 1/s) + λ ln(s² c)/s.
    assert_curve(
        "neo-hookean",
        Mode::Equibiaxial,
        StressMeasure::Nominal,
        |s| {
            let c = bisect(
                |c| MU * (c * c - 1.0) + LAMBDA * (s * s * c).ln(),
                1e-9,
                1e3,
            );
            MU * (s - 1.0 / s) + LAMBDA * (s * s * c).ln() / s
        },
    );
    // Planar diag(s, 1, c): μ(c² − 1) + λ ln(s c) = 0; P11 = μ(s − 1/s) + λ ln(s c)/s.
    assert_curve("neo-hookean", Mode::Planar, StressMeasure::Nominal, |s| {
        let c = bisect(|c| MU * (c * c - 1.0) + LAMBDA * (s * c).ln(), 1e-9, 1e3);
        MU * (s - 1.0 / s) + LAMBDA * (s * c).ln() / s
    });
}

#[test]
fn bounded_neo_hookean_principal_is_clamped_neo_hookean() {
    let b = 150.0;
    let m = deform_materials::registry()
        .create::<f64>(
            "bounded-neo-hookean",
            Params::new()
                .with("mu", MU)
                .with("lambda", LAMBDA)
                .with("stress_bound", b),
        )
        .unwrap();
    let s = stretches();
    let got = curve(m.as_ref(), Mode::Principal, StressMeasure::Nominal, &s);
    for (x, g) in s.iter().zip(got) {
        let want = (MU * (x - 1.0 / x) + LAMBDA * x.ln() / x).clamp(-b, b);
        let g = g.unwrap();
        assert!(
            (g - want).abs() <= 1e-9 * want.abs().max(MU),
            "at {x}: {g} vs {want}"
        );
    }
}

#[test]
fn f32_and_f64_agree() {
    let registry = deform_materials::registry();
    let s = stretches();
    let mut worst: f64 = 0.0;
    for sample in deform_materials::samples()
        .iter()
        .filter(|s| s.plastic.is_none())
    {
        let m64 = registry
            .create::<f64>(sample.model, sample.params.clone())
            .unwrap();
        let m32 = registry
            .create::<f32>(sample.model, sample.params.clone())
            .unwrap();
        for mode in Mode::ALL {
            let c64 = curve(m64.as_ref(), mode, StressMeasure::Nominal, &s);
            let c32 = curve(m32.as_ref(), mode, StressMeasure::Nominal, &s);
            for ((x, a), b) in s.iter().zip(&c64).zip(&c32) {
                match (a, b) {
                    (Ok(a), Ok(b)) => {
                        // Relative to the stress, floored at 1e-3 of the modulus near s = 1.
                        let err = (a - b).abs() / a.abs().max(1e-3 * m64.p_wave_modulus());
                        worst = worst.max(err);
                        assert!(
                            err < 1e-5,
                            "{} {mode:?} at {x}: f64 {a} vs f32 {b} (rel {err:e})",
                            sample.label
                        );
                    }
                    (Err(_), Err(_)) => {}
                    _ => panic!("{} {mode:?} at {x}: f64 {a:?} vs f32 {b:?}", sample.label),
                }
            }
        }
    }
    println!("worst f32/f64 relative difference: {worst:e}");
}

#[test]
fn points_outside_the_domain_are_failures_not_numbers() {
    // The linear law in uniaxial compression: fine everywhere. StVK in uniaxial tension
    // has no positive lateral stretch once ν (s² − 1) ≥ 1, i.e. s ≥ √(1 + 1/ν) ≈ 3.2.
    let m = law("stvk");
    let s = [1.0, 2.0, 3.0, 3.5, 5.0];
    let c = curve(m.as_ref(), Mode::Uniaxial, StressMeasure::Nominal, &s);
    assert!(c[0].is_ok() && c[1].is_ok() && c[2].is_ok());
    assert!(c[3].is_err() && c[4].is_err(), "{c:?}");
}

// The rubber laws. Principal: F = diag(s, 1, 1), J = s, λ̄ = (s^(2/3), s^(−1/3), s^(−1/3)),
// Ī1 = s^(−2/3)(s² + 2), dĪ1/ds = (4/3)(s^(1/3) − s^(−5/3)); P11 = dψ/ds of the 1-D energy.

fn assert_rubber(
    name: &str,
    params: Params,
    mode: Mode,
    closed: impl Fn(f64) -> f64,
    tol: impl Fn(f64) -> f64,
) {
    let m = deform_materials::registry()
        .create::<f64>(name, params)
        .unwrap();
    let s = "0.5:3.0:0.05".parse::<StretchRange>().unwrap().values();
    let got = curve(m.as_ref(), mode, StressMeasure::Nominal, &s);
    for (x, g) in s.iter().zip(got) {
        let want = closed(*x);
        let g = g.unwrap_or_else(|e| panic!("{name} {mode:?} at {x}: {e}"));
        let err = (g - want).abs() / want.abs().max(MU);
        assert!(
            err < tol(want),
            "{name} {mode:?} at {x}: {g} vs {want} ({err:e})"
        );
    }
}

const KAPPA: f64 = 500.0;
const OGDEN: [(f64, f64); 3] = [(100.0, 1.5), (5.0, 5.0), (-12.5, -2.0)];

fn ogden_params(kappa: f64) -> Params {
    let mut p = Params::new().with("kappa", kappa);
    for (k, (mu, a)) in OGDEN.iter().enumerate() {
        p.insert(&format!("mu{}", k + 1), *mu);
        p.insert(&format!("alpha{}", k + 1), *a);
    }
    p
}

fn di1(s: f64) -> (f64, f64) {
    (
        s.powf(-2.0 / 3.0) * (s * s + 2.0),
        4.0 / 3.0 * (s.powf(1.0 / 3.0) - s.powf(-5.0 / 3.0)),
    )
}

#[test]
fn principal_rubber_laws_are_the_derivative_of_their_1d_energy() {
    // Ogden: ψ(s) = Σ μ/α (s^(2α/3) + 2 s^(−α/3) − 3) + κ/2 (s − 1)².
    assert_rubber(
        "ogden",
        ogden_params(KAPPA),
        Mode::Principal,
        |s| {
            OGDEN
                .iter()
                .map(|(mu, a)| {
                    mu * 2.0 / 3.0 * (s.powf(2.0 * a / 3.0 - 1.0) - s.powf(-a / 3.0 - 1.0))
                })
                .sum::<f64>()
                + KAPPA * (s - 1.0)
        },
        |_| 1e-9,
    );
    // Yeoh: W₁ = C10 + 2 C20 x + 3 C30 x², x = Ī1 − 3.
    let (c1, c2, c3) = (50.0, -2.0, 0.3);
    assert_rubber(
        "yeoh",
        Params::new()
            .with("c10", c1)
            .with("c20", c2)
            .with("c30", c3)
            .with("kappa", KAPPA),
        Mode::Principal,
        |s| {
            let (i1, d) = di1(s);
            let x = i1 - 3.0;
            (c1 + 2.0 * c2 * x + 3.0 * c3 * x * x) * d + KAPPA * (s - 1.0)
        },
        |_| 1e-9,
    );
    // Gent: W₁ = μ/2 / (1 − x/Jm).
    let jm = 20.0;
    assert_rubber(
        "gent",
        Params::new()
            .with("mu", MU)
            .with("jm", jm)
            .with("kappa", KAPPA),
        Mode::Principal,
        |s| {
            let (i1, d) = di1(s);
            0.5 * MU / (1.0 - (i1 - 3.0) / jm) * d + KAPPA * (s - 1.0)
        },
        |_| 1e-9,
    );
    // Arruda–Boyce: W₁ = μ Σ i Cᵢ Ī1^(i−1) / λm^(2i−2).
    let lm = 3.0f64;
    let c = [0.5, 0.05, 11.0 / 1050.0, 19.0 / 7000.0, 519.0 / 673750.0];
    assert_rubber(
        "arruda-boyce",
        Params::new()
            .with("mu", MU)
            .with("lambda_m", lm)
            .with("kappa", KAPPA),
        Mode::Principal,
        |s| {
            let (i1, d) = di1(s);
            let w1: f64 = (0..5)
                .map(|i| MU * c[i] * (i + 1) as f64 * i1.powi(i as i32) / lm.powi(2 * i as i32))
                .sum();
            w1 * d + KAPPA * (s - 1.0)
        },
        |_| 1e-9,
    );
}

#[test]
fn nearly_incompressible_ogden_approaches_the_incompressible_closed_forms() {
    // Incompressible Ogden (Ogden 1972): uniaxial P = Σ μ (λ^(α−1) − λ^(−α/2−1)),
    // equibiaxial P = Σ μ (λ^(α−1) − λ^(−2α−1)), planar P = Σ μ (λ^(α−1) − λ^(−α−1)).
    // With κ = 10⁶ μ₀ the compressible law differs by O(|P|/κ): J − 1 is of that order.
    // Measured: at most 1.0 |P|/κ (equibiaxial compression to 0.5); asserted 3 |P|/κ.
    let kappa = 1e8;
    let p = ogden_params(kappa);
    let tol = |want: f64| 3.0 * (want.abs() + MU) / kappa;
    let sum = |f: &dyn Fn(f64, f64) -> f64| OGDEN.iter().map(|(m, a)| f(*m, *a)).sum::<f64>();
    assert_rubber(
        "ogden",
        p.clone(),
        Mode::Uniaxial,
        |l| sum(&|m, a| m * (l.powf(a - 1.0) - l.powf(-a / 2.0 - 1.0))),
        tol,
    );
    assert_rubber(
        "ogden",
        p.clone(),
        Mode::Equibiaxial,
        |l| sum(&|m, a| m * (l.powf(a - 1.0) - l.powf(-2.0 * a - 1.0))),
        tol,
    );
    assert_rubber(
        "ogden",
        p,
        Mode::Planar,
        |l| sum(&|m, a| m * (l.powf(a - 1.0) - l.powf(-a - 1.0))),
        tol,
    );
}
