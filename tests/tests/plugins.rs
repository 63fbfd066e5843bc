//! End-to-end tests of material plugins (issue 5, `docs/plugins.md`): the plugin crates
//! and the broken fixtures are built as real cdylibs (once per test binary, by
//! `deform_plugin_testkit::cdylib`) and loaded through the C ABI.

use std::path::PathBuf;
use std::sync::Arc;

use deform_core::material::conformance::{check_material, ConformanceOptions, GradientRange, Rng};
use deform_core::material::{MaterialError, MaterialRegistry, Params};
use deform_core::math::{Mat3, Vec3};
use deform_core::Material;
use deform_plugin_testkit::{cdylib, cdylib_dir, PLUGIN_CRATES};
use deform_scene::plugin::LoadPlugins;
use deform_scene::plugin::{PluginLibrary, PluginMaterial};

/// Parameters of each plugin law for the tests (Pa).
fn params(model: &str) -> Params {
    match model {
        "mooney-rivlin" => Params::new()
            .with("c10", 30.0)
            .with("c01", 12.0)
            .with("kappa", 900.0),
        "generalized-mooney-rivlin" => Params::new()
            .with("c10", 30.0)
            .with("c01", 12.0)
            .with("c20", 4.0)
            .with("c11", -1.5)
            .with("c02", 0.8)
            .with("c30", 0.3)
            .with("c21", 0.1)
            .with("c12", -0.05)
            .with("c03", 0.02)
            .with("kappa", 900.0),
        "knowles" => Params::new()
            .with("mu", 80.0)
            .with("b", 0.6)
            .with("n", 2.5)
            .with("kappa", 900.0),
        other => panic!("no test parameters for {other}"),
    }
}

fn dynamic(model: &str) -> (Arc<dyn Material<f64>>, String) {
    let path = cdylib(model);
    let mut r = MaterialRegistry::new();
    let name = r.load_plugin(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(name, model);
    assert_eq!(
        r.get(model).unwrap().info().origin,
        path.display().to_string()
    );
    (
        r.create::<f64>(model, params(model))
            .unwrap_or_else(|e| panic!("{e}")),
        path.display().to_string(),
    )
}

fn linked(model: &str) -> Arc<dyn Material<f64>> {
    let r = deform_materials::registry();
    let info = r.get(model).unwrap().info();
    assert_eq!(info.origin, format!("linked: crate {model}"));
    r.create::<f64>(model, params(model)).unwrap()
}

#[test]
fn plugin_crates_are_registered_statically() {
    let r = deform_materials::registry();
    for m in PLUGIN_CRATES {
        let info = r.get(m).unwrap_or_else(|e| panic!("{e}")).info();
        assert!(!info.params.is_empty() && !info.energy.is_empty() && !info.source.is_empty());
    }
}

#[test]
fn dynamic_equals_static_bit_for_bit() {
    let mut rng = Rng::new(11);
    let fs: Vec<Mat3<f64>> = (0..2000)
        .map(|_| rng.gradient(&range(0.3, 2.5), false))
        .collect();
    let dfs: Vec<Mat3<f64>> = (0..2000).map(|_| rng.direction()).collect();
    for m in PLUGIN_CRATES {
        let (d, _) = dynamic(m);
        let s = linked(m);
        let (mut pd, mut ps) = (vec![Mat3::zeros(); fs.len()], vec![Mat3::zeros(); fs.len()]);
        d.first_piola_batch(&fs, &mut pd);
        s.first_piola_batch(&fs, &mut ps);
        let (mut ed, mut es) = (vec![0.0; fs.len()], vec![0.0; fs.len()]);
        d.energy_density_batch(&fs, &mut ed);
        s.energy_density_batch(&fs, &mut es);
        let (mut dd, mut ds) = (vec![Mat3::zeros(); fs.len()], vec![Mat3::zeros(); fs.len()]);
        d.first_piola_differential_batch(&fs, &dfs, &mut dd);
        s.first_piola_differential_batch(&fs, &dfs, &mut ds);
        for i in 0..fs.len() {
            let bits = |a: &Mat3<f64>| a.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&pd[i]), bits(&ps[i]), "{m}: P differs at {}", fs[i]);
            assert_eq!(ed[i].to_bits(), es[i].to_bits(), "{m}: Ψ differs");
            assert_eq!(bits(&dd[i]), bits(&ds[i]), "{m}: dP differs");
            // Point-wise calls (batch of one through the ABI) give the same numbers.
            assert_eq!(bits(&d.first_piola(&fs[i])), bits(&ps[i]));
        }
        assert_eq!(d.tangent(&fs[3]), s.tangent(&fs[3]), "{m}: tangent");
        assert_eq!(d.p_wave_modulus().to_bits(), s.p_wave_modulus().to_bits());
        assert_eq!(d.invertible(), s.invertible());
        assert_eq!(d.has_plasticity(), s.has_plasticity());
        assert_eq!(d.stress_bound(), s.stress_bound());
        // Homogeneous curves: principal stretch F = diag(λ, 1, 1) and uniaxial tension
        // with the lateral stretch solved (P22 = P33 = 0), λ in [0.5, 2].
        for k in 0..=60 {
            let l = 0.5 + 1.5 * k as f64 / 60.0;
            let f = Mat3::from_diagonal(&Vec3::new(l, 1.0, 1.0));
            assert_eq!(
                d.first_piola(&f)[(0, 0)].to_bits(),
                s.first_piola(&f)[(0, 0)].to_bits()
            );
            let (td, pdv) = uniaxial(d.as_ref(), l);
            let (ts, psv) = uniaxial(s.as_ref(), l);
            assert_eq!(
                (td.to_bits(), pdv.to_bits()),
                (ts.to_bits(), psv.to_bits()),
                "{m}: uniaxial at λ = {l}"
            );
        }
        // f32 through the ABI: the batch is widened to f64, so it matches the f64 law
        // rounded to f32.
        let r32 = {
            let mut r = MaterialRegistry::new();
            r.load_plugin(cdylib(m)).unwrap();
            r.create::<f32>(m, params(m)).unwrap()
        };
        let f32s: Vec<Mat3<f32>> = fs[..50].iter().map(|f| f.map(|x| x as f32)).collect();
        let mut p32 = vec![Mat3::zeros(); 50];
        r32.first_piola_batch(&f32s, &mut p32);
        for (p, f) in p32.iter().zip(&f32s) {
            let want = s.first_piola(&f.map(|x| x as f64)).map(|x| x as f32);
            assert_eq!(*p, want, "{m}: f32 batch");
        }
    }
}

/// Uniaxial tension by λ: lateral stretch t with P22(diag(λ, t, t)) = 0 by bisection
/// (P22 increases with t for these laws), returns (t, P11).
fn uniaxial(law: &dyn Material<f64>, l: f64) -> (f64, f64) {
    let p22 = |t: f64| law.first_piola(&Mat3::from_diagonal(&Vec3::new(l, t, t)))[(1, 1)];
    let (mut lo, mut hi) = (0.05, 5.0);
    assert!(p22(lo) < 0.0 && p22(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if p22(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let t = 0.5 * (lo + hi);
    (
        t,
        law.first_piola(&Mat3::from_diagonal(&Vec3::new(l, t, t)))[(0, 0)],
    )
}

fn range(min_stretch: f64, max_stretch: f64) -> GradientRange {
    GradientRange {
        min_stretch,
        max_stretch,
        min_gap: 0.0,
    }
}

/// Lamé parameters (μ, λ) of the test parameters at rest: μ = 2 (C10 + C01) for the
/// Mooney–Rivlin family, μ for Knowles; bulk modulus κ, so λ = κ − 2μ/3.
fn lame(model: &str) -> (f64, f64) {
    let mu = if model == "knowles" {
        80.0
    } else {
        2.0 * (30.0 + 12.0)
    };
    (mu, 900.0 - 2.0 * mu / 3.0)
}

/// The same conformance suite as the built-ins (core's `material::conformance`: rest
/// state, P = ∂Ψ/∂F and dP = ∂P/∂F by central differences, tangent, objectivity,
/// isotropy, small-strain limit against the linear law with the same μ, λ), for every
/// plugin law through the C ABI and statically linked.
#[test]
fn every_plugin_law_passes_the_conformance_suite_through_the_abi() {
    for m in PLUGIN_CRATES {
        let opts = ConformanceOptions {
            samples: 200,
            lame: Some(lame(m)),
            ..ConformanceOptions::default()
        };
        let (d, _) = dynamic(m);
        let sum =
            check_material(d.as_ref(), &opts).unwrap_or_else(|e| panic!("{m} (dynamic): {e}"));
        assert!(sum.stress < 1e-6 && sum.differential < 1e-6, "{m}: {sum:?}");
        check_material(linked(m).as_ref(), &opts).unwrap_or_else(|e| panic!("{m} (static): {e}"));
        // The f32 law through the ABI has the f64 law's properties.
        let mut r = MaterialRegistry::new();
        r.load_plugin(cdylib(m)).unwrap();
        let f32law = r.create::<f32>(m, params(m)).unwrap();
        assert_eq!(f32law.p_wave_modulus(), d.p_wave_modulus() as f32);
    }
}

/// Uniaxial Mooney–Rivlin, derived by hand. With F = diag(λ, t, t): J = λt²,
/// Ī1 = J^(−2/3)(λ² + 2t²) = λ^(4/3) t^(−4/3) + 2 λ^(−2/3) t^(2/3),
/// Ī2 = J^(−4/3)(2λ²t² + t⁴) = 2 λ^(2/3) t^(−2/3) + λ^(−4/3) t^(4/3), so
/// Ψ(λ, t) = C10 (Ī1 − 3) + C01 (Ī2 − 3) + κ/2 (λt² − 1)² and
/// P11 = ∂Ψ/∂λ = C10 (4/3)(λ^(1/3) t^(−4/3) − λ^(−5/3) t^(2/3))
///             + C01 (4/3)(λ^(−1/3) t^(−2/3) − λ^(−7/3) t^(4/3)) + κ (J − 1) t²,
/// P22 = ½ ∂Ψ/∂t = ½ [C10 (4/3)(λ^(−2/3) t^(−1/3) − λ^(4/3) t^(−7/3))
///             + C01 (4/3)(λ^(−4/3) t^(1/3) − λ^(2/3) t^(−5/3)) + 2κ (J − 1) λ t],
/// and the free lateral faces give P22 = 0, solved for t by bisection on this formula.
/// Incompressible limit (κ → ∞, t = λ^(−1/2)): P11 = 2 (1 − λ^(−3)) (C10 λ + C01).
#[test]
fn uniaxial_mooney_rivlin_matches_the_closed_form() {
    let (c10, c01, kappa) = (30.0, 12.0, 900.0);
    let (law, _) = dynamic("mooney-rivlin");
    let p11 = |l: f64, t: f64| {
        let j = l * t * t;
        c10 * 4.0 / 3.0
            * (l.powf(1.0 / 3.0) * t.powf(-4.0 / 3.0) - l.powf(-5.0 / 3.0) * t.powf(2.0 / 3.0))
            + c01 * 4.0 / 3.0
                * (l.powf(-1.0 / 3.0) * t.powf(-2.0 / 3.0) - l.powf(-7.0 / 3.0) * t.powf(4.0 / 3.0))
            + kappa * (j - 1.0) * t * t
    };
    let p22 = |l: f64, t: f64| {
        let j = l * t * t;
        0.5 * (c10 * 4.0 / 3.0
            * (l.powf(-2.0 / 3.0) * t.powf(-1.0 / 3.0) - l.powf(4.0 / 3.0) * t.powf(-7.0 / 3.0))
            + c01 * 4.0 / 3.0
                * (l.powf(-4.0 / 3.0) * t.powf(1.0 / 3.0) - l.powf(2.0 / 3.0) * t.powf(-5.0 / 3.0))
            + 2.0 * kappa * (j - 1.0) * l * t)
    };
    for k in 0..=40 {
        let l = 0.6 + 1.4 * k as f64 / 40.0;
        let (mut lo, mut hi) = (0.1, 3.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if p22(l, mid) > 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        let t = 0.5 * (lo + hi);
        let want = p11(l, t);
        let p = law.first_piola(&Mat3::from_diagonal(&Vec3::new(l, t, t)));
        let scale = want.abs().max(1.0);
        assert!(
            (p[(0, 0)] - want).abs() < 1e-9 * scale,
            "λ = {l}: P11 = {} vs closed form {want}",
            p[(0, 0)]
        );
        assert!(
            p[(1, 1)].abs() < 1e-9 * scale && p[(2, 2)].abs() < 1e-9 * scale,
            "lateral stress at λ = {l}"
        );
        assert!(p[(0, 1)].abs() + p[(1, 2)].abs() + p[(0, 2)].abs() < 1e-12 * scale);
        // The law's own uniaxial solve lands on the same state.
        let (tu, pu) = uniaxial(law.as_ref(), l);
        assert!((tu - t).abs() < 1e-12 && (pu - want).abs() < 1e-9 * scale);
    }
    // Incompressible limit: the compressible answer approaches 2 (1 − λ⁻³)(C10 λ + C01)
    // at a rate O(μ/κ).
    let stiff = {
        let mut r = MaterialRegistry::new();
        r.load_plugin(cdylib("mooney-rivlin")).unwrap();
        r.create::<f64>(
            "mooney-rivlin",
            Params::new()
                .with("c10", c10)
                .with("c01", c01)
                .with("kappa", 1e9),
        )
        .unwrap()
    };
    for l in [0.7, 1.3, 2.0] {
        let (_, p) = uniaxial(stiff.as_ref(), l);
        let inc = 2.0 * (1.0 - l.powi(-3)) * (c10 * l + c01);
        assert!(
            (p - inc).abs() < 1e-5 * inc.abs(),
            "λ = {l}: {p} vs incompressible {inc}"
        );
    }
}

fn load_err(path: PathBuf) -> String {
    let e = PluginLibrary::load(&path).expect_err("must not load");
    let MaterialError::Plugin { plugin, why } = &e else {
        panic!("not a plugin error: {e}")
    };
    assert_eq!(*plugin, path.display().to_string(), "error names the file");
    let text = e.to_string();
    assert!(text.contains(&path.display().to_string()));
    why.clone()
}

fn fixture(name: &str) -> PathBuf {
    cdylib(name)
}

/// ABI 1.1 appended `gpu_wgsl`: a plugin built for 1.0 still loads and works, and its
/// bytes past the 1.0 prefix are not read (the fixture puts text there); a 1.1 plugin
/// ships its WGSL through the ABI, the same text as its statically linked copy.
#[test]
fn an_abi_1_0_plugin_still_loads_and_a_1_1_plugin_ships_its_wgsl() {
    let old = PluginLibrary::load(fixture("fixture-abi-1-0")).expect("an ABI 1.0 plugin loads");
    assert_eq!(old.info().name, "abi-one-zero");
    assert!(old.gpu_wgsl().is_none(), "{:?}", old.gpu_wgsl());
    let law = old
        .factory()
        .create_f64(Params::new().with("mu", 2.0))
        .expect("create");
    let p = law.first_piola(&(Mat3::identity() * 1.5));
    assert_eq!(p, Mat3::identity(), "P = μ (F − I)");
    assert!(old.factory().gpu_wgsl().is_none());
    let mr = PluginLibrary::load(cdylib("mooney-rivlin")).expect("mooney-rivlin loads");
    let wgsl = mr.gpu_wgsl().expect("mooney-rivlin ships WGSL");
    assert!(wgsl.contains("fn plugin_first_piola("), "{wgsl}");
    let linked = deform_materials::registry();
    let linked = linked.get("mooney-rivlin").expect("linked");
    assert_eq!(linked.gpu_wgsl(), Some(wgsl));
}

#[test]
fn broken_libraries_give_clear_errors() {
    let not_lib = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/not-a-library.so");
    let why = load_err(not_lib);
    assert!(why.contains("cannot load as a shared library"), "{why}");
    let why = load_err(cdylib_dir().join("no-such-plugin.so"));
    assert!(why.contains("no such file"), "{why}");
    let why = load_err(fixture("fixture-missing-symbol"));
    assert!(
        why.contains("no symbol `deform_material_plugin_v1`"),
        "{why}"
    );
    let why = load_err(fixture("fixture-future-abi"));
    assert!(
        why.contains("plugin ABI 2") && why.contains("loads ABI 1"),
        "{why}"
    );
    let why = load_err(fixture("fixture-wrong-abi"));
    assert!(why.contains("ABI version 2.0"), "{why}");
    let why = load_err(fixture("fixture-wrong-size"));
    assert!(why.contains("descriptor size"), "{why}");
    // The registry reports the same errors and stays usable.
    let mut r = deform_materials::registry();
    assert!(r.load_plugin(fixture("fixture-wrong-size")).is_err());
    assert!(r
        .create::<f64>("mooney-rivlin", params("mooney-rivlin"))
        .is_ok());
}

#[test]
fn a_panicking_law_is_an_error_not_an_abort() {
    let path = fixture("fixture-panicking-law");
    let lib = PluginLibrary::load(&path).unwrap();
    let law = PluginMaterial::new(&lib, Params::new()).unwrap();
    let f = [Mat3::identity() * 1.1; 4];
    let mut out = [Mat3::zeros(); 4];
    let e = law
        .try_first_piola_batch(&f, &mut out)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&path.display().to_string()) && e.contains("panicking-law"),
        "{e}"
    );
    assert!(
        e.contains("panicked in first_piola") && e.contains("boom"),
        "{e}"
    );
    // Through the Material trait: NaN outputs (the solver's guard stops), the error kept.
    Material::<f64>::first_piola_batch(&law, &f, &mut out);
    assert!(out.iter().all(|p| p.iter().all(|x| x.is_nan())));
    let kept = Material::<f64>::take_error(&law)
        .expect("error recorded")
        .to_string();
    assert!(kept.contains("boom"), "{kept}");
    assert!(Material::<f64>::take_error(&law).is_none(), "taken once");
    // The process and the instance live on: other entry points still work.
    assert_eq!(
        Material::<f64>::energy_density(&law, &Mat3::identity()),
        0.0
    );
    assert!(Material::<f64>::take_error(&law).is_none());
}

#[test]
fn a_nan_law_is_caught_by_the_host() {
    let path = fixture("fixture-nan-law");
    let mut r = MaterialRegistry::new();
    r.load_plugin(&path).unwrap();
    let law = r.create::<f64>("nan-law", Params::new()).unwrap();
    let f = [Mat3::identity(), Mat3::identity() * 1.2];
    let mut out = [Mat3::zeros(); 2];
    law.first_piola_batch(&f, &mut out);
    let e = law.take_error().expect("NaN reported").to_string();
    assert!(
        e.contains(&path.display().to_string())
            && e.contains("nan-law")
            && e.contains("non-finite"),
        "{e}"
    );
    assert!(e.contains("particle 0"), "{e}");
    // Non-finite *input* is not the plugin's fault and is not reported as such.
    let nan_f = [Mat3::from_element(f64::NAN)];
    let mut o = [Mat3::zeros()];
    law.first_piola_batch(&nan_f, &mut o);
    assert!(law.take_error().is_none());
}

#[test]
fn bad_parameters_name_the_plugin_and_the_parameter() {
    let path = cdylib("mooney-rivlin");
    let file = path.display().to_string();
    let mut r = MaterialRegistry::new();
    r.load_plugin(&path).unwrap();
    let err = |p: Params| {
        r.create::<f64>("mooney-rivlin", p)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = err(params("mooney-rivlin").with("c20", 1.0));
    assert!(
        e.contains(&file) && e.contains("unknown parameter `c20`") && e.contains("c10, c01, kappa"),
        "{e}"
    );
    let e = err(params("mooney-rivlin").with("kappa", -5.0));
    assert!(
        e.contains(&file) && e.contains("`kappa` = -5") && e.contains("0 < kappa"),
        "{e}"
    );
    let e = err(Params::new().with("c10", 1.0));
    assert!(e.contains(&file) && e.contains("`kappa`"), "{e}");
    let e = err(params("mooney-rivlin").with("c01", "soft"));
    assert!(e.contains("c01") && e.contains("number"), "{e}");
    // A constraint only the plugin knows (c10 + c01 > 0): the plugin's own message
    // comes back through the error buffer.
    let e = err(params("mooney-rivlin").with("c10", -20.0));
    assert!(
        e.contains(&file) && e.contains("create:") && e.contains("c10 + c01 > 0"),
        "{e}"
    );
    // Defaults are filled from the copied schema: c01 defaults to 0.
    assert!(r
        .create::<f64>(
            "mooney-rivlin",
            Params::new().with("c10", 1.0).with("kappa", 10.0)
        )
        .is_ok());
}

#[test]
fn the_library_outlives_the_registry_and_instances_work_across_threads() {
    let law = {
        let mut r = MaterialRegistry::new();
        r.load_plugin(cdylib("knowles")).unwrap();
        r.create::<f64>("knowles", params("knowles")).unwrap()
    }; // registry and factory dropped; the instance keeps the library mapped.
    let mut rng = Rng::new(5);
    let fs: Vec<Mat3<f64>> = (0..4000)
        .map(|_| rng.gradient(&range(0.5, 1.8), false))
        .collect();
    let mut serial = vec![Mat3::zeros(); fs.len()];
    law.first_piola_batch(&fs, &mut serial);
    let mut parallel = vec![Mat3::zeros(); fs.len()];
    std::thread::scope(|s| {
        for (fc, oc) in fs.chunks(1000).zip(parallel.chunks_mut(1000)) {
            let law = &law;
            s.spawn(move || law.first_piola_batch(fc, oc));
        }
    });
    assert_eq!(serial, parallel);
    assert!(law.take_error().is_none());
}

#[test]
fn plugins_are_found_on_the_search_path_and_replace_linked_copies() {
    let dirs = vec![PathBuf::from("/nonexistent"), cdylib_dir().to_path_buf()];
    let mut r = MaterialRegistry::new();
    let f = r
        .resolve_in("generalized-mooney-rivlin", &dirs)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        f.info().origin,
        cdylib("generalized-mooney-rivlin").display().to_string()
    );
    let e = r
        .resolve_in("no-such-law", &dirs)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no-such-law") && e.contains("libno_such_law"),
        "{e}"
    );
    // Loading a plugin file replaces the statically linked copy of that crate…
    let mut r = deform_materials::registry();
    r.load_plugin(cdylib("mooney-rivlin")).unwrap();
    assert_eq!(
        r.get("mooney-rivlin").unwrap().info().origin,
        cdylib("mooney-rivlin").display().to_string()
    );
    // …and loading it again is a no-op.
    r.load_plugin(cdylib("mooney-rivlin")).unwrap();
}

fn scene_text(material: &str) -> String {
    format!(
        r#"
[simulation]
solver = "mpm"
end_time = 0.01
dt = 1e-4

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [1.0, 1.0, 1.0]
dx = 0.0625

[[material]]
name = "rubber"
{material}
density = 1100

[[body]]
material = "rubber"
shape = "box"
min = [0.4, 0.4, 0.4]
max = [0.6, 0.6, 0.6]
particles_per_cell = 1
"#
    )
}

#[test]
fn scenes_take_plugins_by_path_and_linked_plugins_by_name() {
    use deform_scene::Scene;
    let path = cdylib("mooney-rivlin");
    let mr = "c10 = 30.0\nc01 = 12.0\nkappa = 900.0";
    // plugin = "path" (absolute here; relative paths are taken from the scene's folder).
    let s = Scene::parse(
        &scene_text(&format!("plugin = {:?}\n{mr}", path.display().to_string())),
        "s.toml",
    )
    .unwrap();
    let mut r = deform_materials::registry();
    s.load_plugins(&mut r).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        r.get("mooney-rivlin").unwrap().info().origin,
        path.display().to_string()
    );
    let laws = s
        .resolve_materials::<f64>(&r)
        .unwrap_or_else(|e| panic!("{e}"));
    let f = Mat3::from_diagonal(&Vec3::new(1.2, 0.95, 0.95));
    assert_eq!(
        laws[0].first_piola(&f),
        linked("mooney-rivlin").first_piola(&f)
    );
    // model = "mooney-rivlin": the statically linked crate, no plugin file involved.
    let s = Scene::parse(
        &scene_text(&format!("model = \"mooney-rivlin\"\n{mr}")),
        "s.toml",
    )
    .unwrap();
    let mut r = deform_materials::registry();
    s.load_plugins(&mut r).unwrap();
    let laws = s.resolve_materials::<f32>(&r).unwrap();
    assert_eq!(
        laws[0].p_wave_modulus(),
        linked("mooney-rivlin").p_wave_modulus() as f32
    );
    // A broken plugin is a located scene error naming the file.
    let bad = cdylib("fixture-wrong-size");
    let text = scene_text(&format!("plugin = {:?}", bad.display().to_string()));
    let e = Scene::parse(&text, "s.toml")
        .unwrap()
        .load_plugins(&mut deform_materials::registry())
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("s.toml:") && msg.contains("descriptor size") && msg.contains("wrong_size"),
        "{msg}"
    );
    // A plugin parameter out of range is located at the parameter.
    let text = scene_text(&format!(
        "plugin = {:?}\nc10 = 30.0\nkappa = -1.0",
        path.display().to_string()
    ));
    let s = Scene::parse(&text, "s.toml").unwrap();
    let mut r = MaterialRegistry::new();
    s.load_plugins(&mut r).unwrap();
    let msg = s
        .resolve_materials::<f64>(&r)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("kappa") && msg.contains(&path.display().to_string()),
        "{msg}"
    );
}

/// `DEFORM_PLUGIN_PATH` is read from the environment: checked in a child process (this
/// test binary re-run with the variable set), so no test mutates its own environment.
#[test]
fn model_names_are_searched_on_deform_plugin_path() {
    let dir = cdylib_dir();
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--ignored", "--exact", "search_path_child", "--nocapture"])
        .env(
            "DEFORM_PLUGIN_PATH",
            format!("/nonexistent::{}", dir.display()),
        )
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("1 passed"),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
#[ignore = "child process of model_names_are_searched_on_deform_plugin_path (needs DEFORM_PLUGIN_PATH)"]
fn search_path_child() {
    let dirs = deform_scene::plugin::plugin_search_path();
    assert_eq!(dirs.len(), 2, "{dirs:?}");
    // A scene naming a model the registry does not have (an empty registry here, as a
    // deform without the linked crates): found on the path as libknowles.so.
    let text = scene_text("model = \"knowles\"\nmu = 80.0\nkappa = 900.0");
    let s = deform_scene::Scene::parse(&text, "s.toml").unwrap();
    let mut r = MaterialRegistry::new();
    s.load_plugins(&mut r).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        r.get("knowles").unwrap().info().origin,
        dirs[1].join("libknowles.so").display().to_string()
    );
    assert!(s.resolve_materials::<f64>(&r).is_ok());
    let e = r
        .resolve("still-unknown")
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("DEFORM_PLUGIN_PATH") && e.contains("/nonexistent"),
        "{e}"
    );
}

/// A solver cannot tell a plugin from a linked law: the same MPM run (a pre-stretched,
/// spinning Mooney–Rivlin cube under gravity, 60 steps) with the law loaded from the
/// cdylib and with the statically linked crate gives bit-identical particle states.
#[test]
fn an_mpm_run_with_the_dynamic_plugin_equals_the_static_one() {
    use deform_core::solver::{FrameData, Solver};
    use deform_mpm::{Body, MaterialGroup, MpmParams, MpmSolver, Volume};
    let run = |law: Arc<dyn Material<f64>>| {
        let params = MpmParams::new([0.0; 3], [1.0; 3], 1.0 / 32.0);
        let h = 1.0 / 64.0;
        let positions = cube_lattice(10, 0.42, h);
        let mut body =
            Body::new(0, positions, Volume::Uniform(h * h * h)).with_velocity([0.3, -0.5, 0.0]);
        body.angular_velocity = [0.0, 0.0, 4.0];
        body.deformation_gradient = [[1.1, 0.02, 0.0], [0.0, 0.95, 0.0], [0.0, 0.0, 0.97]];
        let materials = vec![MaterialGroup {
            name: "rubber".into(),
            law,
            density: 1100.0,
        }];
        let mut solver = MpmSolver::new(params, materials, vec![body], vec![], vec![]).unwrap();
        for _ in 0..60 {
            let dt = 0.5 * solver.stable_dt();
            solver.step(dt).unwrap();
        }
        let mut frame = FrameData::default();
        solver.frame(&mut frame);
        (frame, solver.diagnostics())
    };
    let m = "mooney-rivlin";
    let (fd, dd) = run(dynamic(m).0);
    let (fs, ds) = run(linked(m));
    assert!(dd.elastic_energy > 0.0, "the law was exercised");
    assert_eq!(fd, fs, "particle states differ");
    assert_eq!(dd, ds, "diagnostics differ");
}

/// A plugin law that panics in the middle of an MPM run stops the step with the law's
/// own message (not a bare "non-finite state"), and the process lives on.
#[test]
fn a_plugin_failure_mid_run_names_the_law_and_its_message() {
    use deform_core::solver::{Solver, StepError};
    use deform_mpm::{Body, MaterialGroup, MpmParams, MpmSolver, Volume};
    let path = fixture("fixture-panicking-law");
    let lib = PluginLibrary::load(&path).unwrap();
    let law: Arc<dyn Material<f64>> = Arc::new(PluginMaterial::new(&lib, Params::new()).unwrap());
    let params = MpmParams::new([0.0; 3], [1.0; 3], 1.0 / 32.0);
    let h = 1.0 / 64.0;
    let positions = cube_lattice(6, 0.45, h);
    let body = Body::new(0, positions, Volume::Uniform(h * h * h));
    let materials = vec![MaterialGroup {
        name: "toy".into(),
        law,
        density: 1000.0,
    }];
    let mut solver = MpmSolver::new(params, materials, vec![body], vec![], vec![]).unwrap();
    let dt = 0.5 * solver.stable_dt();
    match solver.step(dt) {
        Err(StepError::MaterialFailed { material, why, .. }) => {
            assert_eq!(material, "toy");
            assert!(
                why.contains("boom") && why.contains("panicking-law"),
                "{why}"
            );
        }
        other => panic!("expected MaterialFailed, got {other:?}"),
    }
}

/// n³ points with spacing h from (lo, lo, lo).
fn cube_lattice(n: usize, lo: f64, h: f64) -> Vec<[f64; 3]> {
    (0..n * n * n)
        .map(|i| {
            [
                lo + h * (i % n) as f64,
                lo + h * (i / n % n) as f64,
                lo + h * (i / (n * n)) as f64,
            ]
        })
        .collect()
}
