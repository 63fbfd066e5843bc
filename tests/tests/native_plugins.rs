//! Material plugins written in C, C++ and Fortran (`docs/plugins.md`): the C header is
//! generated from the Rust ABI definitions, and the C and C++ plugins of
//! `plugins/native` load through the ABI, pass the conformance suite of the built-ins
//! and give the curves of their closed forms.

use std::path::Path;
use std::sync::Arc;

use deform_core::material::conformance::{check_material, ConformanceOptions};
use deform_core::material::{MaterialRegistry, Params};
use deform_core::math::{Mat3, Vec3};
use deform_core::Material;
use deform_scene::plugin::LoadPlugins;

type Law = Arc<dyn Material<f64>>;
/// A law, its W'(Ī1) written independently, and its κ.
type Case = (&'static str, Law, fn(f64) -> f64, f64);

/// Loads a native plugin library into a fresh registry and builds its law.
fn load(path: &Path, model: &str, params: Params) -> Arc<dyn Material<f64>> {
    let mut r = MaterialRegistry::new();
    let name = r.load_plugin(path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(name, model);
    let info = r.get(model).unwrap().info();
    assert_eq!(info.origin, path.display().to_string());
    assert!(!info.energy.is_empty() && !info.source.is_empty());
    r.create::<f64>(model, params)
        .unwrap_or_else(|e| panic!("{e}"))
}

const GENT: (f64, f64, f64) = (40.0, 50.0, 900.0); // mu, jm, kappa (Pa, 1, Pa)
const YEOH: (f64, f64, f64, f64) = (20.0, -1.5, 0.4, 900.0); // c10, c20, c30, kappa (Pa)

fn gent() -> Arc<dyn Material<f64>> {
    let (mu, jm, kappa) = GENT;
    let p = Params::new()
        .with("mu", mu)
        .with("jm", jm)
        .with("kappa", kappa);
    load(deform_native_plugins::gent_c(), "gent-c", p)
}

fn yeoh() -> Arc<dyn Material<f64>> {
    let (c10, c20, c30, kappa) = YEOH;
    let p = Params::new()
        .with("c10", c10)
        .with("c20", c20)
        .with("c30", c30)
        .with("kappa", kappa);
    load(deform_native_plugins::yeoh_cpp(), "yeoh-cpp", p)
}

/// W'(Ī1) of each law, written here independently of the C and C++ sources.
fn gent_w1(x: f64) -> f64 {
    let (mu, jm, _) = GENT;
    0.5 * mu / (1.0 - x / jm)
}
fn yeoh_w1(x: f64) -> f64 {
    let (c10, c20, c30, _) = YEOH;
    c10 + 2.0 * c20 * x + 3.0 * c30 * x * x
}

/// The conformance suite of the built-ins (rest state, P = ∂Ψ/∂F and dP = ∂P/∂F by
/// central differences, tangent, objectivity, isotropy, small-strain limit against the
/// linear law with μ and λ = κ − 2μ/3) on the C and the C++ law through the ABI.
#[test]
fn c_and_cpp_plugins_pass_the_conformance_suite() {
    let cases = [
        ("gent-c", gent(), GENT.0, GENT.2),
        ("yeoh-cpp", yeoh(), 2.0 * YEOH.0, YEOH.3),
    ];
    for (name, law, mu, kappa) in cases {
        let opts = ConformanceOptions {
            samples: 300,
            lame: Some((mu, kappa - 2.0 * mu / 3.0)),
            ..ConformanceOptions::default()
        };
        let sum = check_material(law.as_ref(), &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            sum.stress < 1e-6 && sum.differential < 1e-6,
            "{name}: {sum:?}"
        );
        assert_eq!(law.p_wave_modulus(), kappa + 4.0 / 3.0 * mu, "{name}");
        assert!(!law.invertible() && !law.has_plasticity());
    }
}

/// Closed forms. Principal stretch F = diag(λ, 1, 1): J = λ, Ī1 = λ^(−2/3)(λ² + 2) and
/// P11 = W'(Ī1) (4/3)(λ^(1/3) − λ^(−5/3)) + κ (λ − 1), P22 = P33 = W'(Ī1) λ^(−2/3) (2 −
/// (2/3)(λ² + 2)) + κ (λ − 1) λ. Incompressible uniaxial tension (κ → ∞):
/// P11 = 2 (λ − λ⁻²) W'(λ² + 2/λ), approached at a rate O(μ/κ).
#[test]
fn c_and_cpp_plugins_give_their_closed_form_curves() {
    let laws: [Case; 2] = [
        ("gent-c", gent(), gent_w1, GENT.2),
        ("yeoh-cpp", yeoh(), yeoh_w1, YEOH.3),
    ];
    for (name, law, w1, kappa) in &laws {
        for k in 0..=60 {
            let l = 0.5 + 2.0 * k as f64 / 60.0;
            let x = l.powf(-2.0 / 3.0) * (l * l + 2.0) - 3.0;
            let p11 =
                w1(x) * 4.0 / 3.0 * (l.powf(1.0 / 3.0) - l.powf(-5.0 / 3.0)) + kappa * (l - 1.0);
            let p22 = w1(x) * l.powf(-2.0 / 3.0) * (2.0 - 2.0 / 3.0 * (l * l + 2.0))
                + kappa * (l - 1.0) * l;
            let p = law.first_piola(&Mat3::from_diagonal(&Vec3::new(l, 1.0, 1.0)));
            let scale = p11.abs().max(p22.abs()).max(1.0);
            assert!(
                (p[(0, 0)] - p11).abs() < 1e-10 * scale,
                "{name} λ = {l}: {} vs {p11}",
                p[(0, 0)]
            );
            assert!(
                (p[(1, 1)] - p22).abs() < 1e-10 * scale && (p[(2, 2)] - p22).abs() < 1e-10 * scale
            );
        }
    }
    // Incompressible limit, through the ABI with κ = 1e9 Pa.
    let stiff_gent = load(
        deform_native_plugins::gent_c(),
        "gent-c",
        Params::new()
            .with("mu", GENT.0)
            .with("jm", GENT.1)
            .with("kappa", 1e9),
    );
    let stiff_yeoh = load(
        deform_native_plugins::yeoh_cpp(),
        "yeoh-cpp",
        Params::new()
            .with("c10", YEOH.0)
            .with("c20", YEOH.1)
            .with("c30", YEOH.2)
            .with("kappa", 1e9),
    );
    for (name, law, w1) in [
        ("gent-c", stiff_gent, gent_w1 as fn(f64) -> f64),
        ("yeoh-cpp", stiff_yeoh, yeoh_w1),
    ] {
        for l in [0.7, 1.3, 2.0, 3.0] {
            let p = uniaxial(law.as_ref(), l);
            let want = 2.0 * (l - l.powi(-2)) * w1(l * l + 2.0 / l - 3.0);
            assert!(
                (p - want).abs() < 1e-5 * want.abs(),
                "{name} λ = {l}: {p} vs {want}"
            );
        }
    }
}

/// Uniaxial tension by λ: lateral stretch t with P22(diag(λ, t, t)) = 0 by bisection,
/// returns P11.
fn uniaxial(law: &dyn Material<f64>, l: f64) -> f64 {
    let p22 = |t: f64| law.first_piola(&Mat3::from_diagonal(&Vec3::new(l, t, t)))[(1, 1)];
    let (mut lo, mut hi) = (0.05, 5.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if p22(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let t = 0.5 * (lo + hi);
    law.first_piola(&Mat3::from_diagonal(&Vec3::new(l, t, t)))[(0, 0)]
}

/// Bad parameters are the plugin's own located message, never a crash; a C++ exception
/// does not unwind into deform.
#[test]
fn native_plugins_reject_bad_parameters_with_their_message() {
    let mut r = MaterialRegistry::new();
    r.load_plugin(deform_native_plugins::gent_c()).unwrap();
    r.load_plugin(deform_native_plugins::yeoh_cpp()).unwrap();
    let e = r
        .create::<f64>(
            "gent-c",
            Params::new().with("mu", 40.0).with("kappa", 900.0),
        )
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("jm"), "{e}");
    let e = r
        .create::<f64>(
            "yeoh-cpp",
            Params::new().with("c10", -1.0).with("kappa", 900.0),
        )
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("c10"), "{e}");
    // Beyond Gent's chain-locking limit (Ī1 − 3 ≥ Jm at J = 1) the C law returns NaN
    // and the host turns it into an error naming the library.
    let law = gent();
    let f = Mat3::from_diagonal(&Vec3::new(9.0, 1.0 / 3.0, 1.0 / 3.0));
    assert!(law.first_piola(&f)[(0, 0)].is_nan());
    let e = law
        .take_error()
        .expect("the host records the failure")
        .to_string();
    assert!(
        e.contains("non-finite")
            && e.contains(&deform_native_plugins::gent_c().display().to_string()),
        "{e}"
    );
}

/// The Fortran UMATs, or a skip notice where no Fortran compiler was found at build
/// time. CI (`.ci/run`) installs gfortran, so there a missing UMAT fails.
fn umat_path(lib: Option<&'static Path>, name: &str) -> Option<&'static Path> {
    if lib.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "{name} was not built: gfortran is missing on a CI machine (.ci/run installs it)"
        );
        eprintln!("skipped: {name} not built (no gfortran at build time)");
    }
    lib
}

const NH_MU: f64 = 80.0;
const NH_LAMBDA: f64 = 300.0;

fn umat_law(path: &Path, props: &[f64]) -> Result<Arc<dyn Material<f64>>, String> {
    let mut r = MaterialRegistry::new();
    let name = deform_scene::plugin::umat::load_umat(&mut r, path).map_err(|e| e.to_string())?;
    let mut p = Params::new();
    for (k, v) in props.iter().enumerate() {
        p.insert(&deform_scene::plugin::umat::prop_key(k + 1), *v);
    }
    r.create::<f64>(&name, p).map_err(|e| e.to_string())
}

/// The neo-Hookean UMAT (Fortran) against the built-in `neo-hookean` (same log-J
/// energy): P and Ψ agree to 1e−10 relative over random F, the principal-stretch and
/// uniaxial curves too, and the UMAT law passes the conformance suite (its dP is a
/// difference quotient, so that check is one of consistency, the others are real).
#[test]
fn neo_hookean_umat_equals_the_built_in_law() {
    let Some(path) = umat_path(
        deform_native_plugins::umat_neo_hookean(),
        "neo-Hookean UMAT",
    ) else {
        return;
    };
    let umat = umat_law(path, &[NH_MU, NH_LAMBDA]).unwrap();
    let builtin = deform_materials::registry()
        .create::<f64>(
            "neo-hookean",
            Params::new().with("mu", NH_MU).with("lambda", NH_LAMBDA),
        )
        .unwrap();
    assert_eq!(umat.p_wave_modulus(), NH_LAMBDA + 2.0 * NH_MU);
    let mut rng = deform_core::material::conformance::Rng::new(5);
    let range = deform_core::material::conformance::GradientRange {
        min_stretch: 0.4,
        max_stretch: 2.5,
        min_gap: 0.0,
    };
    for _ in 0..2000 {
        let f = rng.gradient(&range, false);
        let (pu, pb) = (umat.first_piola(&f), builtin.first_piola(&f));
        assert!(
            (pu - pb).norm() <= 1e-10 * pb.norm().max(NH_MU),
            "F = {f}: {pu} vs {pb}"
        );
        let (eu, eb) = (umat.energy_density(&f), builtin.energy_density(&f));
        assert!(
            (eu - eb).abs() <= 1e-10 * eb.abs().max(NH_MU),
            "Ψ {eu} vs {eb}"
        );
    }
    for k in 0..=40 {
        let l = 0.5 + 2.0 * k as f64 / 40.0;
        let (u, b) = (uniaxial(umat.as_ref(), l), uniaxial(builtin.as_ref(), l));
        assert!(
            (u - b).abs() <= 1e-10 * b.abs().max(NH_MU),
            "uniaxial λ = {l}: {u} vs {b}"
        );
    }
    let opts = ConformanceOptions {
        samples: 100,
        lame: Some((NH_MU, NH_LAMBDA)),
        ..ConformanceOptions::default()
    };
    check_material(umat.as_ref(), &opts).unwrap_or_else(|e| panic!("UMAT: {e}"));
}

/// A UMAT that writes NaN, or asks for PNEWDT < 1, is an error naming the routine, the
/// library and the particle; a fractional or huge `nstatv` and f32 are refused with the
/// reason.
#[test]
fn faulty_umats_are_clear_errors() {
    let Some(path) = umat_path(deform_native_plugins::umat_faulty(), "faulty UMAT") else {
        return;
    };
    let stretched: Vec<Mat3<f64>> = (0..4)
        .map(|i| Mat3::from_diagonal(&Vec3::new(1.0 + 0.05 * i as f64, 1.0, 1.0)))
        .collect();
    for (mode, expect) in [(1.0, "non-finite STRESS"), (2.0, "PNEWDT = 0.5 < 1")] {
        let law = umat_law(path, &[mode, 500.0]).unwrap();
        let mut p = vec![Mat3::zeros(); 4];
        law.first_piola_batch(&stretched, &mut p);
        assert!(p[..3].iter().all(|m| m.iter().all(|x| x.is_finite())));
        assert!(
            p[3].iter().all(|x| x.is_nan()),
            "the failing particle's P is NaN"
        );
        let e = law
            .take_error()
            .expect("the failure is recorded")
            .to_string();
        assert!(
            e.contains(expect)
                && e.contains("UMAT `umat_`")
                && e.contains("particle 4")
                && e.contains(&path.display().to_string()),
            "{e}"
        );
    }
    // With state variables the same routine is a history-dependent law whose rows hold
    // F_n, σ_n, SSE and the four STATEV.
    let mut r = MaterialRegistry::new();
    let name = deform_scene::plugin::umat::load_umat(&mut r, path).unwrap();
    let law = r
        .create::<f64>(
            &name,
            Params::new()
                .with("nstatv", 4.0)
                .with("props[1]", 1.0)
                .with("props[2]", 500.0),
        )
        .unwrap();
    let h = law.history().expect("nstatv > 0 gives a history");
    assert_eq!(h.len(), deform_scene::plugin::umat::ROW_STATEV + 4);
    for bad in [2.5, 1e9] {
        let e = r
            .create::<f64>(
                &name,
                Params::new()
                    .with("nstatv", bad)
                    .with("props[1]", 1.0)
                    .with("props[2]", 500.0),
            )
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains("nstatv") && e.contains("whole number"), "{e}");
    }
    let e = r
        .create::<f32>(
            &name,
            Params::new().with("props[1]", 1.0).with("props[2]", 500.0),
        )
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("double precision"), "{e}");
    // A library without a UMAT symbol.
    let e = deform_scene::plugin::umat::load_umat(&mut r, deform_native_plugins::gent_c())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no symbol `umat_`"), "{e}");
}

fn umat_law_with(
    path: &Path,
    props: &[f64],
    nstatv: usize,
) -> Result<Arc<dyn Material<f64>>, String> {
    let mut r = MaterialRegistry::new();
    let name = deform_scene::plugin::umat::load_umat(&mut r, path).map_err(|e| e.to_string())?;
    let mut p = Params::new().with("nstatv", nstatv as f64);
    for (k, v) in props.iter().enumerate() {
        p.insert(&deform_scene::plugin::umat::prop_key(k + 1), *v);
    }
    r.create::<f64>(&name, p).map_err(|e| e.to_string())
}

/// μ, λ, σ_y, H of the von Mises comparisons (Pa).
const VM: [f64; 4] = [1.0e4, 3.0e4, 1.0e3, 2.0e3];

/// The built-in `fixed-corotated` + `plasticity = "von-mises"` with [`VM`].
fn von_mises_builtin() -> Arc<dyn Material<f64>> {
    deform_materials::registry()
        .create::<f64>(
            "fixed-corotated",
            Params::new()
                .with("mu", VM[0])
                .with("lambda", VM[1])
                .with("plasticity", "von-mises")
                .with("yield_stress", VM[2])
                .with("hardening", VM[3]),
        )
        .unwrap()
}

/// A rotation by `angle` about the fixed axis n = (1, 2, 3)/√14 (Rodrigues:
/// I + sin θ K + (1 − cos θ) K², K the cross-product matrix of n).
fn rotation(angle: f64) -> Mat3<f64> {
    let n = Vec3::new(1.0, 2.0, 3.0).normalize();
    let k = Mat3::new(0.0, -n.z, n.y, n.z, 0.0, -n.x, -n.y, n.x, 0.0);
    Mat3::identity() + k * angle.sin() + k * k * (1.0 - angle.cos())
}

/// The von Mises UMAT with state variables (Fortran) against the built-in law and
/// return, state by state along a homogeneous path driven as the MPM solver drives both
/// (built-in: Fe ← F_{k+1} F_k⁻¹ Fe, then the return; UMAT: DFGRD1 = F_{k+1}): a
/// rotating uniaxial stretch to λ = 1.25 (far beyond yield, ε_y ≈ 0.03), an unload to
/// λ = 0.95 through compressive yield, and a shear, 1200 increments. Cauchy stress,
/// α and the energy agree to round-off at every increment; the path really flowed in
/// both senses and the elastic stretches of the unload kept α.
#[test]
fn von_mises_umat_matches_the_built_in_return_state_by_state() {
    let Some(path) = umat_path(deform_native_plugins::umat_von_mises(), "von Mises UMAT") else {
        return;
    };
    let umat = umat_law_with(path, &VM, 10).unwrap();
    let builtin = von_mises_builtin();
    assert_eq!(umat.p_wave_modulus(), VM[1] + 2.0 * VM[0]);
    let hist = umat.history().expect("nstatv = 10 gives a history");
    let w = hist.len();
    assert_eq!(w, deform_scene::plugin::umat::ROW_STATEV + 10);
    // The path: F(s) for s in [0, 3].
    let path_f = |s: f64| -> Mat3<f64> {
        let (l, g) = if s <= 1.0 {
            (1.0 + 0.25 * s, 0.0)
        } else if s <= 2.0 {
            (1.25 - 0.30 * (s - 1.0), 0.0)
        } else {
            (0.95, 0.4 * (s - 2.0))
        };
        let mut u = Mat3::from_diagonal(&Vec3::new(l, 1.0 / l.sqrt(), 1.0 / l.sqrt()));
        u[(0, 1)] = g;
        rotation(0.7 * s) * u
    };
    let n = 1200;
    let dt = 1e-3;
    let mut row = vec![0.0; w];
    hist.init(&Mat3::identity(), 0, &mut row);
    assert!(umat.take_error().is_none());
    assert_eq!(&row[..9], Mat3::<f64>::identity().as_slice());
    assert_eq!(
        hist.state_variables(&row)[..9],
        *Mat3::<f64>::identity().as_slice()
    );
    let mut fe = Mat3::<f64>::identity();
    let mut state = deform_core::PlasticState::default();
    let (mut worst_s, mut worst_a, mut worst_e) = (0.0f64, 0.0f64, 0.0f64);
    let mut alpha_at = Vec::new();
    for k in 0..n {
        let (s0, s1) = (3.0 * k as f64 / n as f64, 3.0 * (k + 1) as f64 / n as f64);
        let (f0, f1) = (path_f(s0), path_f(s1));
        let trial = f1 * f0.try_inverse().unwrap() * fe;
        match builtin.plastic_return(&trial, &state) {
            Some((f2, s2)) => {
                fe = f2;
                state = s2;
            }
            None => fe = trial,
        }
        let inc = deform_core::material::Increment {
            time: k as f64 * dt,
            dt,
            number: k as u64 + 1,
        };
        hist.advance_batch(&[f1], &mut row, &[0], &inc);
        assert!(umat.take_error().is_none(), "increment {k}");
        let mut tau = [Mat3::zeros()];
        hist.kirchhoff_batch(&[f1], &row, &mut tau);
        let sigma_u = tau[0] / f1.determinant();
        let sigma_b = builtin.first_piola(&fe) * fe.transpose() / fe.determinant();
        let alpha_u = hist.state_variables(&row)[9];
        let mut psi_u = [0.0];
        hist.energy_density_batch(&[f1], &row, &mut psi_u);
        let psi_b = builtin.energy_density(&fe);
        worst_s = worst_s.max((sigma_u - sigma_b).norm() / VM[2]);
        worst_a = worst_a.max((alpha_u - state.plastic_strain).abs());
        worst_e = worst_e.max((psi_u[0] - psi_b).abs() / (VM[2] * VM[2] / VM[0]));
        // The stored F_n is DFGRD1 of this increment, bit for bit.
        assert_eq!(&row[..9], f1.as_slice());
        alpha_at.push(state.plastic_strain);
    }
    println!(
        "largest differences: |Δσ|/σ_y {worst_s:e}, |Δα| {worst_a:e}, |ΔΨ|/(σ_y²/μ) {worst_e:e}; final α {}",
        state.plastic_strain
    );
    assert!(worst_s < 1e-10, "stress differs by {worst_s:e} σ_y");
    assert!(worst_a < 1e-12, "α differs by {worst_a:e}");
    assert!(worst_e < 1e-10, "energy differs by {worst_e:e}");
    // It flowed in tension, stayed elastic for a while after the turn, then flowed in
    // compression and in shear.
    let a = |s: f64| alpha_at[((s / 3.0) * n as f64) as usize - 1];
    assert!(a(1.0) > 0.1, "tension: α = {}", a(1.0));
    assert_eq!(a(1.05), a(1.0), "the unload starts elastic");
    assert!(a(2.0) > a(1.05) + 0.05, "compressive yield");
    assert!(a(3.0) > a(2.0) + 0.05, "shear yield");
}

/// The state-variable UMAT's size and behaviour errors: the wrong `nstatv` (the von
/// Mises routine checks NSTATV = 10 and says no with a NaN tangent), a routine writing
/// past STATEV(NSTATV), and PNEWDT < 1 in an increment, each named with the routine,
/// the sizes or the particle and increment.
#[test]
fn state_variable_umat_errors_are_clear() {
    let Some(vm) = umat_path(deform_native_plugins::umat_von_mises(), "von Mises UMAT") else {
        return;
    };
    for nstatv in [0, 3, 11] {
        let e = umat_law_with(vm, &VM, nstatv).map(|_| ()).unwrap_err();
        assert!(
            e.contains(&format!("NSTATV = {nstatv}")) && e.contains("NPROPS = 4"),
            "{e}"
        );
    }
    let e = umat_law_with(vm, &VM[..3], 10).map(|_| ()).unwrap_err();
    assert!(e.contains("NPROPS = 3"), "{e}");
    // plastic_strain_statev must name one of the state variables.
    let mut r = MaterialRegistry::new();
    let name = deform_scene::plugin::umat::load_umat(&mut r, vm).unwrap();
    let mut p = Params::new()
        .with("nstatv", 10.0)
        .with("plastic_strain_statev", 11.0);
    for (k, v) in VM.iter().enumerate() {
        p.insert(&deform_scene::plugin::umat::prop_key(k + 1), *v);
    }
    let e = r
        .create::<f64>(&name, p)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("plastic_strain_statev") && e.contains("1 to nstatv = 10"),
        "{e}"
    );
    let Some(faulty) = umat_path(deform_native_plugins::umat_faulty(), "faulty UMAT") else {
        return;
    };
    let stretched = Mat3::from_diagonal(&Vec3::new(1.2, 1.0, 1.0));
    let inc = deform_core::material::Increment {
        time: 0.5,
        dt: 1e-4,
        number: 7,
    };
    for (mode, expect) in [
        (3.0, "wrote past STATEV(2)"),
        (2.0, "PNEWDT × dt = 5e-5 s"),
        (1.0, "non-finite STRESS"),
    ] {
        let law = umat_law_with(faulty, &[mode, 500.0], 2).unwrap();
        let h = law.history().unwrap();
        let mut rows = vec![0.0; 2 * h.len()];
        for (k, r) in rows.chunks_exact_mut(h.len()).enumerate() {
            h.init(&Mat3::identity(), k as u32, r);
        }
        assert!(law.take_error().is_none());
        h.advance_batch(&[Mat3::identity(), stretched], &mut rows, &[11, 41], &inc);
        let e = law
            .take_error()
            .expect("the failure is recorded")
            .to_string();
        assert!(
            e.contains(expect)
                && e.contains("particle 42 (NOEL")
                && e.contains("increment 7")
                && e.contains(&faulty.display().to_string()),
            "{e}"
        );
        let (good, bad) = rows.split_at(h.len());
        assert!(
            good.iter().all(|x| x.is_finite()),
            "the other particle is kept"
        );
        assert!(
            bad.iter().all(|x| x.is_nan()),
            "the failing particle's row is NaN"
        );
    }
}
