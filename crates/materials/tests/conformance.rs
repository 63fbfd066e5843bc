//! The conformance suite of `deform_core::material::conformance` over every built-in
//! model and every plastic combination (`deform_materials::samples()`), plus property
//! tests with random F.

use deform_core::material::conformance::{self, GradientRange, Rng, Tolerances};
use deform_core::material::PlasticState;
use deform_core::math::Mat3;
use proptest::prelude::*;

#[test]
fn every_builtin_passes_the_conformance_suite() {
    let registry = deform_materials::registry();
    let samples = deform_materials::samples();
    // Every built-in model has at least one sample (the statically linked plugin crates
    // are checked through the ABI by the plugin tests).
    for info in registry.infos().filter(|i| i.origin == "built-in") {
        assert!(
            samples.iter().any(|s| s.model == info.name),
            "no sample for {}",
            info.name
        );
    }
    assert!(registry.infos().filter(|i| i.origin == "built-in").count() >= 6);
    for s in &samples {
        let m = registry
            .create::<f64>(s.model, s.params.clone())
            .unwrap_or_else(|e| panic!("{}: {e}", s.label));
        let sum = conformance::check_material(m.as_ref(), &s.conformance_options())
            .unwrap_or_else(|e| panic!("{}: {e}", s.label));
        if m.invertible() {
            assert!(sum.inverted_samples > 0, "{}", s.label);
        }
        if s.plastic.is_some() {
            assert!(sum.plastic_flows > 0, "{}: no trial state flowed", s.label);
        }
        println!("{:<36} {sum:?}", s.label);
    }
}

#[test]
fn small_strain_limit_equals_the_linear_model() {
    // The linear law itself, through the registry, with the same E and ν.
    let registry = deform_materials::registry();
    let params = deform_core::material::Params::new()
        .with("youngs_modulus", 250.0)
        .with("poisson_ratio", 0.3);
    let linear = registry.create::<f64>("linear", params.clone()).unwrap();
    let mut rng = Rng::new(5);
    for name in [
        "stvk",
        "neo-hookean",
        "neo-hookean-j",
        "fixed-corotated",
        "bounded-neo-hookean",
    ] {
        let mut p = params.clone();
        if name == "bounded-neo-hookean" {
            p.insert("stress_bound", 1e3);
        }
        let m = registry.create::<f64>(name, p).unwrap();
        for _ in 0..10 {
            let h = rng.direction();
            let eps = 1e-7;
            let f = Mat3::identity() + h * eps;
            let pl = linear.first_piola(&f);
            let pm = m.first_piola(&f);
            let err = (pl - pm).norm() / pl.norm();
            assert!(
                err < 1e-5,
                "{name}: relative difference {err:e} from linear at strain 1e-7"
            );
        }
    }
}

#[test]
fn energies_of_design_card_at_a_closed_form_point() {
    // F = diag(2, 1, 1): I1 = 6, J = 2; Ψ by hand for each model (μ = 3, λ = 5).
    let (mu, lambda) = (3.0f64, 5.0f64);
    let f = Mat3::from_diagonal(&nalgebra::Vector3::new(2.0, 1.0, 1.0));
    let l2 = 2.0f64.ln();
    let expect = [
        ("linear", mu * 1.0 + lambda / 2.0),       // ε = diag(1,0,0)
        ("stvk", mu * 2.25 + lambda / 2.0 * 2.25), // E = diag(1.5,0,0)
        (
            "neo-hookean",
            mu / 2.0 * 3.0 - mu * l2 + lambda / 2.0 * l2 * l2,
        ),
        ("neo-hookean-j", mu / 2.0 * 3.0 - mu * l2 + lambda / 2.0),
        ("fixed-corotated", mu * 1.0 + lambda / 2.0), // R = I
    ];
    let registry = deform_materials::registry();
    for (name, psi) in expect {
        let p = deform_core::material::Params::new()
            .with("mu", mu)
            .with("lambda", lambda);
        let m = registry.create::<f64>(name, p).unwrap();
        let got = m.energy_density(&f);
        assert!((got - psi).abs() < 1e-12 * psi, "{name}: {got} vs {psi}");
    }
}

#[test]
fn bounded_neo_hookean_bounds_stress_and_matches_neo_hookean_inside() {
    let registry = deform_materials::registry();
    let base = deform_core::material::Params::new()
        .with("mu", 100.0)
        .with("lambda", 27.78);
    let nh = registry.create::<f64>("neo-hookean", base.clone()).unwrap();
    let b = 80.0;
    let bnh = registry
        .create::<f64>("bounded-neo-hookean", base.with("stress_bound", b))
        .unwrap();
    assert_eq!(bnh.stress_bound(), Some(b));
    let mut rng = Rng::new(9);
    let wide = GradientRange {
        min_stretch: 0.05,
        max_stretch: 20.0,
        min_gap: 0.03,
    };
    for k in 0..300 {
        let f = rng.gradient(&wide, k % 3 == 0);
        let p = bnh.first_piola(&f);
        let s = deform_core::math::svd3(&p).sigma;
        assert!(
            s[0] <= b * (1.0 + 1e-9),
            "principal stress {} above bound at {f}",
            s[0]
        );
        assert!(bnh.energy_density(&f).is_finite());
    }
    // Inside the bound it is Neo-Hookean exactly.
    let f = Mat3::from_diagonal(&nalgebra::Vector3::new(1.2, 0.95, 1.05));
    assert!((nh.first_piola(&f) - bnh.first_piola(&f)).norm() < 1e-12 * nh.first_piola(&f).norm());
    assert!((nh.energy_density(&f) - bnh.energy_density(&f)).abs() < 1e-13 * nh.energy_density(&f));
    // Principal mode past the bound: P11 = b, and Ψ continues linearly with slope b.
    let s0 = 2.0;
    let s1 = 2.5;
    let e0 = bnh.energy_density(&Mat3::from_diagonal(&nalgebra::Vector3::new(s0, 1.0, 1.0)));
    let e1 = bnh.energy_density(&Mat3::from_diagonal(&nalgebra::Vector3::new(s1, 1.0, 1.0)));
    assert!((e1 - e0 - b * (s1 - s0)).abs() < 1e-9 * e1);
}

#[test]
fn plastic_models_by_hand() {
    let registry = deform_materials::registry();
    let base = deform_core::material::Params::new()
        .with("mu", 100.0)
        .with("lambda", 50.0);
    // Von Mises, no hardening: isochoric stretch diag(a, 1/√a, 1/√a) far past yield
    // returns to ‖2μ dev e‖ = √(2/3) σ_y, i.e. uniaxial log strain ln a' = σ_y / (3μ).
    let vm = registry
        .create::<f64>(
            "neo-hookean",
            base.clone()
                .with("plasticity", "von-mises")
                .with("yield_stress", 6.0),
        )
        .unwrap();
    assert!(vm.has_plasticity());
    let a: f64 = 1.5;
    let fe = Mat3::from_diagonal(&nalgebra::Vector3::new(a, a.powf(-0.5), a.powf(-0.5)));
    let (fe1, s1) = vm.plastic_return(&fe, &PlasticState::default()).unwrap();
    let expect = (6.0f64 / 300.0).exp();
    assert!(
        (fe1[(0, 0)] - expect).abs() < 1e-12,
        "{} vs {expect}",
        fe1[(0, 0)]
    );
    assert!((fe1.determinant() - 1.0).abs() < 1e-12);
    // α = √(2/3) Δγ with Δγ = ‖dev e‖_trial − ‖dev e‖_yield = √(3/2) (ln a − σ_y/(3μ)).
    assert!((s1.plastic_strain - (a.ln() - 6.0 / 300.0)).abs() < 1e-12);
    // Snow: diag(1.1, 0.9, 1) clamps to diag(1.0075, 0.975, 1); det Fp = 0.99 / 0.98231…
    let snow = registry
        .create::<f64>("fixed-corotated", base.clone().with("plasticity", "snow"))
        .unwrap();
    let fe = Mat3::from_diagonal(&nalgebra::Vector3::new(1.1, 0.9, 1.0));
    let (fe1, s1) = snow.plastic_return(&fe, &PlasticState::default()).unwrap();
    let s = deform_core::math::svd3(&fe1).sigma;
    assert!((s - nalgebra::Vector3::new(1.0075, 1.0, 0.975)).norm() < 1e-14);
    assert!((s1.volume_ratio - 0.99 / (1.0075 * 0.975)).abs() < 1e-14);
    // Bargteil, flow rate 1, linear stress in dev e would land on the surface; below yield: no flow.
    let bg = registry
        .create::<f64>(
            "neo-hookean",
            base.with("plasticity", "bargteil")
                .with("yield_stress", 1e3),
        )
        .unwrap();
    assert!(bg
        .plastic_return(
            &Mat3::from_diagonal(&nalgebra::Vector3::new(1.1, 0.95, 0.96)),
            &PlasticState::default()
        )
        .is_none());
    // Elastic laws report no plasticity.
    let el = deform_materials::registry()
        .create::<f64>(
            "stvk",
            deform_core::material::Params::new()
                .with("mu", 1.0)
                .with("lambda", 1.0),
        )
        .unwrap();
    assert!(!el.has_plasticity());
    assert_eq!(el.density(), Some(1000.0));
}

#[test]
fn non_invertible_laws_report_infinite_energy_at_negative_j() {
    let registry = deform_materials::registry();
    let f = Mat3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, -0.5));
    for name in ["neo-hookean", "neo-hookean-j"] {
        let m = registry
            .create::<f64>(
                name,
                deform_core::material::Params::new()
                    .with("mu", 1.0)
                    .with("lambda", 1.0),
            )
            .unwrap();
        assert!(!m.invertible());
        assert_eq!(m.energy_density(&f), f64::INFINITY);
        assert!(m.first_piola(&f).iter().all(|x| !x.is_finite()));
    }
    for name in ["fixed-corotated", "linear"] {
        let m = registry
            .create::<f64>(
                name,
                deform_core::material::Params::new()
                    .with("mu", 1.0)
                    .with("lambda", 1.0),
            )
            .unwrap();
        assert!(m.invertible());
        assert!(m.first_piola(&f).iter().all(|x| x.is_finite()));
    }
}

fn tol() -> Tolerances {
    Tolerances::default()
}

fn arb_gradient() -> impl Strategy<Value = (Mat3<f64>, bool)> {
    (any::<u64>(), any::<bool>()).prop_map(|(seed, inv)| {
        let mut rng = Rng::new(seed);
        (rng.gradient(&GradientRange::default(), inv), inv)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_gradients_pass_for_every_elastic_law((f, inverted) in arb_gradient(), seed in any::<u64>()) {
        let registry = deform_materials::registry();
        let mut rng = Rng::new(seed);
        for s in deform_materials::samples().iter().filter(|s| s.plastic.is_none()) {
            let m = registry.create::<f64>(s.model, s.params.clone()).unwrap();
            if inverted && !m.invertible() {
                continue;
            }
            let r = rng.rotation();
            conformance::check_stress_gradient(m.as_ref(), &f, &tol()).map_err(|e| TestCaseError::fail(format!("{}: {e}", s.label)))?;
            conformance::check_differential(m.as_ref(), &f, &rng.direction(), &tol()).map_err(|e| TestCaseError::fail(format!("{}: {e}", s.label)))?;
            if s.objective {
                conformance::check_objectivity(m.as_ref(), &f, &r, &tol()).map_err(|e| TestCaseError::fail(format!("{}: {e}", s.label)))?;
                conformance::check_isotropy(m.as_ref(), &f, &r, &tol()).map_err(|e| TestCaseError::fail(format!("{}: {e}", s.label)))?;
            }
        }
    }

    #[test]
    fn random_trial_states_pass_for_every_plastic_law(seed in any::<u64>(), spread in 1e-3f64..0.7, alpha in 0.0f64..1.0) {
        let registry = deform_materials::registry();
        let mut rng = Rng::new(seed);
        let range = GradientRange { min_stretch: (-spread).exp(), max_stretch: spread.exp(), min_gap: 0.0 };
        let fe = rng.gradient(&range, false);
        for s in deform_materials::samples().iter().filter(|s| s.plastic.is_some()) {
            let m = registry.create::<f64>(s.model, s.params.clone()).unwrap();
            let state = PlasticState { plastic_strain: alpha, volume_ratio: 1.0 };
            conformance::check_plastic_return(m.as_ref(), &fe, &state, s.plastic.as_ref().unwrap(), &tol())
                .map_err(|e| TestCaseError::fail(format!("{}: {e}", s.label)))?;
        }
    }
}
