//! Stress tests of every built-in constitutive law (issue 6, `docs/reference-cases.md`):
//! random deformation gradients F = R₁ diag(s) R₂ᵀ with principal stretches drawn
//! log-uniformly in 10⁻³…10³, also with det F < 0 (the smallest stretch negated) and
//! at det F = 0, through every sample parameter set of `deform_materials::samples()`,
//! and every plugin law (`plugins/*`, linked statically), in `f64` and `f32`.
//!
//! What each law must give (`docs/stability.md`, `docs/materials.md`):
//!
//! * in the law's domain ([`Material::in_domain`]: J > 0, every F for an invertible law,
//!   and Ī1 − 3 < Jm for Gent): Ψ, P and dP[dF] finite (at J ≤ 0 a restoring force);
//! * outside it: either finite values, or the documented out-of-domain result Ψ = +∞
//!   with a non-finite P (the log-J laws at J ≤ 0, Gent beyond its locking stretch);
//!   never a NaN energy, never −∞, never a finite energy paired with a non-finite
//!   stress, never a panic;
//! * plastic returns (trial Fe in the elastic law's domain): the projected Fe and state are finite, the equivalent
//!   plastic strain never decreases, det Fe · det Fp is kept, an exact return lands on
//!   or inside the yield surface, a heuristic one (Bargteil) converges there when
//!   iterated; at J ≤ 0 there is no flow (`None`).
//!
//! Run: `cargo test -p deform-tests --release --test stress_materials`
//! (`PROPTEST_CASES=N` for more cases).

// `!(x <= tol)` is deliberate: a NaN must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::sync::{Arc, OnceLock};

use deform_core::material::conformance::{rotation_from_quaternion, PlasticExpectation};
use deform_core::material::Params;
use deform_core::math::{cast_mat3, Mat3, Vec3};
use deform_core::{Material, PlasticState};
use proptest::prelude::*;

/// One sample law in both precisions.
struct Law {
    label: String,
    f64: Arc<dyn Material<f64>>,
    f32: Arc<dyn Material<f32>>,
    plastic: Option<PlasticExpectation>,
}

fn laws() -> &'static [Law] {
    static LAWS: OnceLock<Vec<Law>> = OnceLock::new();
    LAWS.get_or_init(|| {
        let reg = deform_materials::registry();
        let mut out: Vec<Law> = deform_materials::samples()
            .into_iter()
            .map(|s| Law {
                f64: reg
                    .create::<f64>(s.model, s.params.clone())
                    .unwrap_or_else(|e| panic!("sample {}: {e}", s.label)),
                f32: reg
                    .create::<f32>(s.model, s.params.clone())
                    .unwrap_or_else(|e| panic!("sample {}: {e}", s.label)),
                label: s.label,
                plastic: s.plastic,
            })
            .collect();
        // The plugin laws, linked statically into `registry()` (their parameters as in
        // `tests/plugins.rs`, plus a nearly incompressible set).
        for name in ["mooney-rivlin", "generalized-mooney-rivlin", "knowles"] {
            let base = match name {
                "mooney-rivlin" => Params::new().with("c10", 30.0).with("c01", 12.0),
                "generalized-mooney-rivlin" => Params::new()
                    .with("c10", 30.0)
                    .with("c01", 12.0)
                    .with("c20", 4.0)
                    .with("c11", -1.5)
                    .with("c02", 0.8)
                    .with("c30", 0.3)
                    .with("c21", 0.1)
                    .with("c12", -0.05)
                    .with("c03", 0.02),
                _ => Params::new().with("mu", 80.0).with("b", 0.6).with("n", 2.5),
            };
            for kappa in [900.0, 1e6] {
                let p = base.clone().with("kappa", kappa);
                out.push(Law {
                    label: format!("{name}(kappa={kappa}) [plugin]"),
                    f64: reg.create::<f64>(name, p.clone()).unwrap(),
                    f32: reg.create::<f32>(name, p).unwrap(),
                    plastic: None,
                });
            }
        }
        // Stiff and nearly incompressible sets (rubber-like: E = 1e6 Pa, ν = 0.45 and
        // 0.499) of every elastic model, where λ ≫ μ stresses the volume terms.
        let builtin = [
            "linear",
            "stvk",
            "neo-hookean",
            "neo-hookean-j",
            "bounded-neo-hookean",
            "fixed-corotated",
        ];
        for model in builtin {
            for nu in [0.45, 0.499] {
                let mut p = Params::new()
                    .with("youngs_modulus", 1e6)
                    .with("poisson_ratio", nu);
                if model == "bounded-neo-hookean" {
                    p = p.with("stress_bound", 1e5);
                }
                out.push(Law {
                    label: format!("{model}(E=1e6, nu={nu})"),
                    f64: reg.create::<f64>(model, p.clone()).unwrap(),
                    f32: reg.create::<f32>(model, p).unwrap(),
                    plastic: None,
                });
            }
        }
        out
    })
}

/// F = R₁ diag(s) R₂ᵀ with s = 10^logs, the smallest negated when `invert`.
fn gradient(q1: [f64; 4], q2: [f64; 4], logs: [f64; 3], invert: bool) -> Mat3<f64> {
    let mut s = Vec3::new(
        10f64.powf(logs[0]),
        10f64.powf(logs[1]),
        10f64.powf(logs[2]),
    );
    if invert {
        let k = s.imin();
        s[k] = -s[k];
    }
    rotation_from_quaternion(q1)
        * Mat3::from_diagonal(&s)
        * rotation_from_quaternion(q2).transpose()
}

fn finite(m: &Mat3<f64>) -> bool {
    m.iter().all(|x| x.is_finite())
}

/// The elastic outcome rules of the module docs, for one law at one F (in f64).
fn check_elastic(
    label: &str,
    law: &dyn Material<f64>,
    f: &Mat3<f64>,
    df: &Mat3<f64>,
) -> Result<(), String> {
    let j = f.determinant();
    let psi = law.energy_density(f);
    let p = law.first_piola(f);
    let dp = law.first_piola_differential(f, df);
    let all_finite = psi.is_finite() && finite(&p) && finite(&dp);
    let at = || {
        format!(
            "{label} at F = {f:?} (det {j:.3e}): Ψ = {psi:e}, P finite: {}, dP finite: {}",
            finite(&p),
            finite(&dp)
        )
    };
    if psi.is_nan() || psi == f64::NEG_INFINITY {
        return Err(format!("energy is NaN or −∞: {}", at()));
    }
    if law.in_domain(f) {
        if !all_finite {
            return Err(format!("non-finite result in the valid domain: {}", at()));
        }
    } else if psi.is_finite() {
        // Outside the domain a law may stay finite (stvk), but then P must be finite too.
        if !finite(&p) {
            return Err(format!("finite energy with a non-finite stress: {}", at()));
        }
    } else if finite(&p) {
        return Err(format!("Ψ = +∞ but a finite stress: {}", at()));
    }
    Ok(())
}

/// The same rules in f32: the only difference is that f32 may overflow where f64 does
/// not, so a non-finite f32 value is accepted only if the f64 value exceeds f32's range.
fn check_elastic_f32(
    label: &str,
    law: &dyn Material<f32>,
    law64: &dyn Material<f64>,
    f: &Mat3<f64>,
    df: &Mat3<f64>,
) -> Result<(), String> {
    let f32m: Mat3<f32> = cast_mat3(f);
    let j = f32m.determinant();
    let psi = law.energy_density(&f32m);
    let p = law.first_piola(&f32m);
    let dp = law.first_piola_differential(&f32m, &cast_mat3(df));
    let fin = |m: &Mat3<f32>| m.iter().all(|x| x.is_finite());
    let at = || {
        format!(
            "{label} (f32) at F = {f:?} (det {j:.3e}): Ψ = {psi:e}, P finite: {}, dP finite: {}",
            fin(&p),
            fin(&dp)
        )
    };
    if psi.is_nan() || psi == f32::NEG_INFINITY {
        return Err(format!("energy is NaN or −∞: {}", at()));
    }
    if law.in_domain(&f32m) {
        if !(psi.is_finite() && fin(&p) && fin(&dp)) {
            // Overflow of f32 (|x| > 3.4e38) is not a defect of the law.
            let big = law64.energy_density(f).abs() > 1e37
                || law64.first_piola(f).amax() > 1e37
                || law64.first_piola_differential(f, df).amax() > 1e37;
            if !big {
                return Err(format!("non-finite result in the valid domain: {}", at()));
            }
        }
    } else if psi.is_finite() && !fin(&p) {
        return Err(format!("finite energy with a non-finite stress: {}", at()));
    }
    Ok(())
}

/// The plastic rules of the module docs for one law at one trial Fe.
fn check_plastic(
    label: &str,
    law: &dyn Material<f64>,
    expect: PlasticExpectation,
    fe: &Mat3<f64>,
    alpha: f64,
) -> Result<(), String> {
    let state = PlasticState {
        plastic_strain: alpha,
        volume_ratio: 1.0,
    };
    let j = fe.determinant();
    let ret = law.plastic_return(fe, &state);
    if j <= 0.0 {
        return match ret {
            None => Ok(()),
            Some(_) => Err(format!(
                "{label}: plastic flow at det Fe = {j:e} ≤ 0 (documented: none)"
            )),
        };
    }
    if !law.in_domain(fe) {
        // Beyond the elastic law's own limit (Gent's locking) the stress is not finite
        // and the solver stops the step before any return: nothing to require here.
        return Ok(());
    }
    let Some((mut f1, mut s1)) = ret else {
        let y = law.yield_function(fe, &state).unwrap_or(0.0);
        return if y <= 1e-9 {
            Ok(())
        } else {
            Err(format!(
                "{label}: no flow although the yield function is {y:e} at Fe = {fe:?}"
            ))
        };
    };
    let sane =
        |f: &Mat3<f64>, s: &PlasticState<f64>, s0: &PlasticState<f64>| -> Result<(), String> {
            let ok = finite(f)
                && s.plastic_strain.is_finite()
                && s.volume_ratio.is_finite()
                && s.volume_ratio > 0.0;
            if !ok {
                return Err(format!(
                    "{label}: non-finite return {f:?}, {s:?} from trial {fe:?}"
                ));
            }
            if s.plastic_strain < s0.plastic_strain {
                return Err(format!(
                    "{label}: plastic strain decreased {} → {}",
                    s0.plastic_strain, s.plastic_strain
                ));
            }
            Ok(())
        };
    sane(&f1, &s1, &state)?;
    // det Fe · det Fp kept (relative). The returns work on the singular values, but
    // det of a recomposed matrix carries the round-off ε ‖F‖³ / |J| of the cancellation
    // in its cofactor expansion; the bound allows for it.
    let total0 = j * state.volume_ratio;
    let total1 = f1.determinant() * s1.volume_ratio;
    let roundoff = 1e3 * f64::EPSILON * (fe.norm().powi(3) + f1.norm().powi(3)) / j.abs();
    if ((total1 - total0) / total0).abs() > 1e-9 + roundoff {
        return Err(format!(
            "{label}: det F not kept by the return: {total0:e} → {total1:e}"
        ));
    }
    if expect.isochoric && (s1.volume_ratio - 1.0).abs() > 1e-12 {
        return Err(format!(
            "{label}: isochoric model changed det Fp to {}",
            s1.volume_ratio
        ));
    }
    let yield_tol = 1e-6;
    if expect.exact {
        let y = law.yield_function(&f1, &s1).unwrap_or(0.0);
        if !(y <= yield_tol) {
            return Err(format!("{label}: exact return left the state outside the yield surface (f = {y:e}) from trial {fe:?}"));
        }
    } else {
        // A heuristic return: iterate; it must stay finite and converge to admissible.
        let mut y = law.yield_function(&f1, &s1).unwrap_or(0.0);
        for _ in 0..2000 {
            if y <= yield_tol {
                break;
            }
            match law.plastic_return(&f1, &s1) {
                None => break,
                Some((f2, s2)) => {
                    sane(&f2, &s2, &s1)?;
                    f1 = f2;
                    s1 = s2;
                }
            }
            y = law.yield_function(&f1, &s1).unwrap_or(0.0);
        }
        if !(y <= yield_tol) {
            return Err(format!("{label}: iterated heuristic return did not reach the yield surface (f = {y:e}) from trial {fe:?}"));
        }
    }
    Ok(())
}

fn quaternion() -> impl Strategy<Value = [f64; 4]> {
    prop::array::uniform4(-1.0f64..1.0).prop_filter("non-degenerate quaternion", |q| {
        q.iter().map(|x| x * x).sum::<f64>() > 1e-3
    })
}

fn stretches() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-3.0f64..3.0)
}

fn direction() -> impl Strategy<Value = Mat3<f64>> {
    prop::array::uniform9(-1.0f64..1.0).prop_map(|a| Mat3::from_column_slice(&a))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1024, ..ProptestConfig::default() })]

    #[test]
    fn elastic_laws_f64(q1 in quaternion(), q2 in quaternion(), s in stretches(), invert: bool, df in direction()) {
        let f = gradient(q1, q2, s, invert);
        for law in laws() {
            if let Err(e) = check_elastic(&law.label, law.f64.as_ref(), &f, &df) {
                prop_assert!(false, "{}", e);
            }
        }
    }

    #[test]
    fn elastic_laws_f32(q1 in quaternion(), q2 in quaternion(), s in stretches(), invert: bool, df in direction()) {
        let f = gradient(q1, q2, s, invert);
        for law in laws() {
            if let Err(e) = check_elastic_f32(&law.label, law.f32.as_ref(), law.f64.as_ref(), &f, &df) {
                prop_assert!(false, "{}", e);
            }
        }
    }

    #[test]
    fn plastic_returns(q1 in quaternion(), q2 in quaternion(), s in stretches(), invert: bool, alpha in 0.0f64..10.0) {
        let f = gradient(q1, q2, s, invert);
        for law in laws() {
            if let Some(expect) = law.plastic {
                if let Err(e) = check_plastic(&law.label, law.f64.as_ref(), expect, &f, alpha) {
                    prop_assert!(false, "{}", e);
                }
            }
        }
    }
}

/// Degenerate gradients: det F = 0 exactly (a collapsed direction, plane, or point),
/// repeated stretches (the SVD's worst case), and the extremes of the range.
#[test]
fn degenerate_gradients() {
    let r = rotation_from_quaternion([0.3, -0.5, 0.7, 0.1]);
    let cases: Vec<Mat3<f64>> = vec![
        Mat3::zeros(),
        Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 0.0)),
        Mat3::from_diagonal(&Vec3::new(2.0, 0.0, 0.0)),
        r * Mat3::from_diagonal(&Vec3::new(1.5, 0.7, 0.0)),
        Mat3::identity() * 1e3,
        Mat3::identity() * 1e-3,
        -Mat3::identity(),
        r * Mat3::from_diagonal(&Vec3::new(1e3, 1e3, -1e-3)),
        r * Mat3::from_diagonal(&Vec3::new(1e-3, 1e-3, 1e3)) * r.transpose(),
        Mat3::new(1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0) * 1e2,
    ];
    let df = Mat3::new(0.3, -0.2, 0.1, 0.5, 0.2, -0.4, 0.1, 0.7, -0.3);
    let mut failures = Vec::new();
    for law in laws() {
        for f in &cases {
            if let Err(e) = check_elastic(&law.label, law.f64.as_ref(), f, &df) {
                failures.push(e);
            }
            if let Err(e) =
                check_elastic_f32(&law.label, law.f32.as_ref(), law.f64.as_ref(), f, &df)
            {
                failures.push(e);
            }
            if let Some(expect) = law.plastic {
                if let Err(e) = check_plastic(&law.label, law.f64.as_ref(), expect, f, 0.0) {
                    failures.push(e);
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// A state proptest found (session 3) when von Mises first used the closed-form
/// eigenvalues alone: two nearly equal principal stretches beside a large one lost det
/// F at 3.7e-8 (the closed form loses half its digits near a double eigenvalue); the
/// return now switches to Jacobi rotations there.
#[test]
fn plastic_return_near_a_double_eigenvalue() {
    let f = gradient(
        [0.055757179609460396, 0.9474314194625659, 0.0, 0.0],
        [
            0.41033594497725256,
            0.9605685143427496,
            -0.5268244596861026,
            0.0,
        ],
        [
            -0.015584415727384313,
            0.017215774467639996,
            2.4874635974027535,
        ],
        false,
    );
    for law in laws() {
        if let Some(expect) = law.plastic {
            if let Err(e) = check_plastic(&law.label, law.f64.as_ref(), expect, &f, 0.0) {
                panic!("{e}");
            }
        }
    }
}
