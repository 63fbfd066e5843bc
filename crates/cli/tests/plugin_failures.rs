//! A plugin law that fails stops the step with its own message, in MPM (f64 and f32)
//! and SPH (explicit and implicit), before any frame of the failed state is written
//! (issue 13). The fixtures are real cdylibs (`tests/fixtures/plugins`).

mod common;
use common::*;

use deform_plugin_testkit::cdylib;

/// A small cube of the fixture `krate`'s law (`model`), run by `solver_toml`.
fn scene(krate: &str, model: &str, solver_toml: &str) -> String {
    let lib = cdylib(krate);
    format!(
        r#"[simulation]
end_time = 0.01
dt = 1e-4
gravity = [0.0, -9.81, 0.0]
{solver_toml}

[[material]]
name = "toy"
plugin = "{}"
model = "{model}"
density = 1000.0

[[body]]
material = "toy"
shape = "box"
min = [0.4, 0.4, 0.4]
max = [0.6, 0.6, 0.6]
{body}

[output]
dir = "out"
frame_every = 0.001
"#,
        lib.display(),
        body = if solver_toml.contains("sph") {
            ""
        } else {
            "particles_per_cell = 2"
        },
    ) + if solver_toml.contains("sph") {
        "\n[sph]\nspacing = 0.05\n"
    } else {
        "\n[mpm]\ndomain_min = [0.0, 0.0, 0.0]\ndomain_max = [1.0, 1.0, 1.0]\ndx = 0.05\n"
    }
}

fn fails_with_the_laws_message(
    name: &str,
    krate: &str,
    model: &str,
    solver: &str,
    sph: &str,
    needle: &str,
) {
    let dir = scratch(&format!("plugin-failure-{name}"));
    let text = scene(krate, model, solver).replace("[sph]\n", &format!("[sph]\n{sph}"));
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    let out = run_in(&dir, &["run", "scene.toml", "--quiet", "--threads", "2"]);
    let e = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{name}: {e}");
    assert!(
        e.contains(needle) && e.contains(model) && e.contains("material `toy` failed"),
        "{name}: the law's own message is missing: {e}"
    );
    // Only the initial frame: nothing of the failed state.
    let o = dir.join("out");
    let frames = pvd_frames(&o);
    assert_eq!(frames.len(), 1, "{name}: {frames:?}");
    assert_eq!(frames[0].0, 0.0);
    assert_eq!(read_summary(&o)["stop_reason"], "non_finite");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failing_plastic_return_stops_mpm_in_both_precisions() {
    for (name, p) in [("mpm-f64", "f64"), ("mpm-f32", "f32")] {
        fails_with_the_laws_message(
            name,
            "fixture-failing-return",
            "failing-return",
            &format!("solver = \"mpm\"\nprecision = \"{p}\""),
            "",
            "return mapping diverged",
        );
    }
}

#[test]
fn a_failing_law_stops_sph_explicit_and_implicit() {
    for (name, sph) in [
        ("sph-explicit", ""),
        ("sph-implicit", "integrator = \"backward-euler\"\n"),
        (
            "sph-quasi-newton",
            "integrator = \"backward-euler\"\nnonlinear_solver = \"quasi-newton\"\n",
        ),
    ] {
        fails_with_the_laws_message(
            &format!("{name}-return"),
            "fixture-failing-return",
            "failing-return",
            "solver = \"sph\"",
            sph,
            "return mapping diverged",
        );
        fails_with_the_laws_message(
            &format!("{name}-nan"),
            "fixture-nan-law",
            "nan-law",
            "solver = \"sph\"",
            sph,
            "non-finite",
        );
    }
}
