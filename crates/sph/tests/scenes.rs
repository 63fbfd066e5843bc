//! The SPH scenes in `scenes/` parse, build, and step; the 8-node bar scene's free face
//! force is E A Δx / L.

use std::path::Path;

use deform_core::solver::Solver;
use deform_scene::Scene;

/// 1-based line and column (in characters) of the first `needle` in `text`.
fn line_col(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).unwrap();
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = before[before.rfind('\n').map_or(0, |i| i + 1)..]
        .chars()
        .count()
        + 1;
    (line, col)
}

fn load(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    Scene::load(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn sph_scenes_build_and_step() {
    let registry = deform_materials::registry();
    for name in [
        "seed_bar_8.toml",
        "seed_bar_8_implicit.toml",
        "seed_bar_4000.toml",
        "seed_bar_4000_small.toml",
        "clamped_bar_long.toml",
        "clamped_bar_bend.toml",
        "cantilever.toml",
        "cantilever_backward_euler.toml",
        "cantilever_second_order.toml",
    ] {
        let scene = load(name);
        let mut s =
            deform_sph::scene::build(&scene, &registry).unwrap_or_else(|e| panic!("{name}: {e}"));
        let dt = match scene.simulation.dt {
            deform_scene::TimeStep::Fixed(dt) => dt,
            deform_scene::TimeStep::Auto => scene.simulation.cfl * s.stable_dt(),
        };
        let n = if name.starts_with("cantilever") { 1 } else { 3 };
        for _ in 0..n {
            s.step(dt).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        let mut r = Vec::new();
        s.probe_readings(&mut r);
        assert_eq!(r.len(), 1, "{name}: one probe `free_end`");
        assert_eq!(scene.probes[0].name, "free_end");
        if name == "seed_bar_4000.toml" {
            assert_eq!(s.particle_count(), 4000);
        }
        if name.starts_with("clamped") {
            assert_eq!(s.particle_count(), 1275);
        }
        if name == "cantilever_second_order.toml" {
            assert_eq!(s.particle_count(), 6900);
        } else if name.starts_with("cantilever") {
            assert_eq!(s.particle_count(), 7800);
        }
    }
}

#[test]
fn seed_bar_8_scene_force_and_unknown_keys() {
    let registry = deform_materials::registry();
    let scene = load("seed_bar_8.toml");
    let s = deform_sph::scene::build(&scene, &registry).unwrap();
    let mut r = Vec::new();
    s.probe_readings(&mut r);
    assert!(
        (r[0].force[0] / -2e-5 - 1.0).abs() < 0.01,
        "{:?}",
        r[0].force
    );
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/seed_bar_8.toml");
    let text = std::fs::read_to_string(p)
        .unwrap()
        .replace("centering = \"node\"", "centring = \"node\"");
    let e = Scene::parse(&text, "bad.toml").unwrap_err().to_string();
    assert!(e.contains("centring"), "{e}");
}

/// `[sph]` errors point at `file:line:column` of the offending value (or of the `[sph]`
/// table when a required key is missing), like the rest of the scene parser.
#[test]
fn sph_errors_are_located() {
    let registry = deform_materials::registry();
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/clamped_bar_bend.toml");
    let good = std::fs::read_to_string(p).unwrap();
    let cases: [(&str, &str, &str, &str); 10] = [
        // (replace, by, the value that must be pointed at, words of the message)
        (
            "spacing = 0.01",
            "spacing = -0.01",
            "-0.01",
            "`sph.spacing` is -0.01",
        ),
        (
            "centering_per_axis = [\"node\", \"cell\", \"cell\"]",
            "centering_per_axis = [\"node\", \"middle\", \"cell\"]",
            "[\"node\", \"middle\"",
            "`sph.centering_per_axis` is `middle`",
        ),
        (
            "gradient = \"quadratic\"",
            "gradient = \"cubic\"",
            "\"cubic\"",
            "`sph.gradient` is `cubic`",
        ),
        (
            "integrator = \"symplectic-euler\"",
            "integrator = \"leapfrog\"",
            "\"leapfrog\"",
            "`sph.integrator` is `leapfrog`",
        ),
        (
            "integrator = \"symplectic-euler\"",
            "integrator = \"newmark\"\nnonlinear_solver = \"bfgs\"",
            "\"bfgs\"",
            "`sph.nonlinear_solver` is `bfgs`",
        ),
        (
            "integrator = \"symplectic-euler\"",
            "integrator = \"linearised\"\nnonlinear_solver = \"quasi-newton\"",
            "\"quasi-newton\"",
            "needs integrator \"backward-euler\" or \"newmark\"",
        ),
        (
            "quadrature = \"corrected\"",
            "quadrature = \"corrected\"\nhourglass = -1.0",
            "-1.0",
            "`sph.hourglass` is -1",
        ),
        (
            "component = \"y\"",
            "component = \"w\"",
            "{ component",
            "`sph.velocity_profile` is `w`",
        ),
        (
            "min = [-1.0, -1.0, -1.0]\nmax = [1e-6, 1.0, 1.0]",
            "min = [-1.0, -1.0, -1.0]\nradius = 1.0",
            "[[sph.fixed]]", // an entry of an array of tables: its header
            "`sph.fixed.1` needs either min and max",
        ),
        // A missing key: the `[sph]` table's header.
        ("spacing = 0.01\n", "", "[sph]", "`sph.spacing` is required"),
    ];
    for (from, to, at, words) in cases {
        assert!(good.contains(from), "{from}");
        let text = good.replacen(from, to, 1);
        let scene = Scene::parse(&text, "bar.toml").unwrap_or_else(|e| panic!("{to}: {e}"));
        let e = match deform_sph::scene::build(&scene, &registry) {
            Ok(_) => panic!("{to}: accepted"),
            Err(e) => e.to_string(),
        };
        let (line, col) = line_col(&text, at);
        let want = format!("bar.toml:{line}:{col}: ");
        assert!(e.starts_with(&want), "{to}: want {want} in: {e}");
        assert!(e.contains(words), "{to}: want `{words}` in: {e}");
    }
}

/// The `viscoelastic` law (a law with a history) runs with the explicit integrator and
/// is refused, at the `integrator` key, with an implicit one (which would not advance
/// its rows).
#[test]
fn sph_runs_the_viscoelastic_law_explicitly_and_refuses_it_implicitly() {
    let registry = deform_materials::registry();
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/seed_bar_8.toml");
    let good = std::fs::read_to_string(p).unwrap();
    let from = "model = \"neo-hookean\"";
    assert!(good.contains(from));
    let text = good.replacen(from, "model = \"viscoelastic\"\ng1 = 0.3\ntau1 = 0.1", 1);
    let scene = Scene::parse(&text, "bar.toml").unwrap();
    let mut solver = deform_sph::scene::build(&scene, &registry).unwrap();
    for _ in 0..10 {
        solver.step(1e-4).unwrap();
    }
    let explicit = "integrator = \"symplectic-euler\"";
    assert!(text.contains(explicit));
    let text = text.replacen(explicit, "integrator = \"backward-euler\"", 1);
    let scene = Scene::parse(&text, "bar.toml").unwrap();
    let e = match deform_sph::scene::build(&scene, &registry) {
        Ok(_) => panic!("an implicit SPH step accepted a law with a history"),
        Err(e) => e.to_string(),
    };
    // Located at the value, as every `sph.` key is.
    let (line, col) = line_col(&text, "\"backward-euler\"");
    assert!(e.starts_with(&format!("bar.toml:{line}:{col}: ")), "{e}");
    assert!(
        e.contains("`bar`") && e.contains("viscoelastic") && e.contains("explicit"),
        "{e}"
    );
}

/// `neighbour_rule = "adaptive"` with `adaptive_factor` / `adaptive_h_factor`, and the old
/// spellings `"report"`, `report_factor`, `report_h_factor` (documented aliases in
/// `docs/sph.md`), give the same scene and the same solver settings; a key given in both
/// spellings is an error, and so is a factor ≤ 1, located at its value.
#[test]
fn adaptive_rule_and_its_old_spelling_give_the_same_scene() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/seed_bar_8.toml");
    let base = std::fs::read_to_string(p).unwrap();
    let with = |rule: &str, factor: &str, h_factor: &str| {
        base.replace(
            "centering = \"node\"",
            &format!(
                "centering = \"node\"\nneighbour_rule = \"{rule}\"\n{factor} = 3.5\n{h_factor} = 1.02"
            ),
        )
    };
    let new = Scene::parse(
        &with("adaptive", "adaptive_factor", "adaptive_h_factor"),
        "bar.toml",
    )
    .unwrap();
    let old = Scene::parse(
        &with("report", "report_factor", "report_h_factor"),
        "bar.toml",
    )
    .unwrap();
    // One physics hash (a checkpoint of either resumes the other).
    assert_eq!(new.physics_hash, old.physics_hash);
    // The same scene but for the hash of the text and where the `[sph]` values stand in
    // it (the keys' lengths differ).
    let placeless = |mut s: Scene| {
        s.hash.clear();
        let sph = s.sph.as_mut().unwrap();
        assert_eq!(sph.neighbour_rule.as_deref(), Some("adaptive"));
        assert_eq!(
            (sph.adaptive_factor, sph.adaptive_h_factor),
            (Some(3.5), Some(1.02))
        );
        sph.spans.clear();
        sph.locations.clear();
        s
    };
    assert_eq!(placeless(new.clone()), placeless(old.clone()));
    let support = |s: &Scene| {
        let p = deform_sph::scene::params(s, s.sph.as_ref().unwrap()).unwrap();
        p.support
    };
    assert_eq!(support(&new), support(&old));
    assert_eq!(
        support(&new),
        deform_sph::Support::Adaptive {
            factor: 3.5,
            h_factor: 1.02
        }
    );
    // Both spellings of one key at once.
    let both = base.replace(
        "centering = \"node\"",
        "centering = \"node\"\nadaptive_factor = 3.5\nreport_factor = 3.5",
    );
    let e = Scene::parse(&both, "both.toml").unwrap_err().to_string();
    assert!(
        e.contains("duplicate") && e.contains("adaptive_factor"),
        "{e}"
    );
    // A bad factor is reported under the new name, at the value, whichever spelling.
    let text = with("report", "report_factor", "report_h_factor").replace("= 3.5", "= 0.5");
    let scene = Scene::parse(&text, "bad.toml").unwrap();
    let e = deform_sph::scene::params(&scene, scene.sph.as_ref().unwrap())
        .unwrap_err()
        .to_string();
    let (l, c) = line_col(&text, "0.5\nreport_h_factor");
    assert!(
        e.contains(&format!("bad.toml:{l}:{c}")) && e.contains("adaptive_factor"),
        "{e}"
    );
}
