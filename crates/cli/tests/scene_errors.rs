//! Every kind of bad scene is rejected with exit code 2 and one line
//! `file:line:column: …` saying what was expected.

mod common;
use common::*;

/// (line, column) of the first occurrence of `pat` in `text`, 1-based.
fn pos(text: &str, pat: &str) -> (usize, usize) {
    let off = text
        .find(pat)
        .unwrap_or_else(|| panic!("`{pat}` not in text"));
    let before = &text[..off];
    let line = before.matches('\n').count() + 1;
    let col = before[before.rfind('\n').map_or(0, |i| i + 1)..]
        .chars()
        .count()
        + 1;
    (line, col)
}

/// Writes `text` as `bad.toml`, runs `deform <cmd> bad.toml`, and checks exit code 2
/// and a single stderr line starting `bad.toml:L:C:` containing `needle`.
fn rejected(dir: &std::path::Path, cmd: &str, text: &str, at: &str, needle: &str) {
    std::fs::write(dir.join("bad.toml"), text).unwrap();
    let out = run_in(dir, &[cmd, "bad.toml"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "exit code for {needle}: {err}");
    let (l, c) = pos(text, at);
    let line = err.trim_end();
    assert_eq!(line.lines().count(), 1, "one line: {err}");
    assert!(
        line.starts_with(&format!("error: bad.toml:{l}:{c}: ")),
        "expected bad.toml:{l}:{c}, got: {err}"
    );
    assert!(line.contains(needle), "`{needle}` not in: {err}");
}

#[test]
fn bad_scenes_point_at_the_mistake() {
    let dir = scratch("errors");
    let good = scene_text("bench_cube_small.toml");
    // The example is good.
    std::fs::write(dir.join("good.toml"), &good).unwrap();
    let ok = run_in(&dir, &["check", "good.toml"]);
    assert!(ok.status.success(), "{}", stderr(&ok));

    let cases: Vec<(String, &str, &str)> = vec![
        // Unknown key.
        (replace(&good, "kernel = \"quadratic\"", "kernel = \"quadratic\"\nkernal = 3"), "kernal", "unknown field `kernal`, expected one of"),
        // Wrong type.
        (replace(&good, "end_time = 0.3", "end_time = \"long\""), "\"long\"", "invalid type: string \"long\", expected f64"),
        // Bad enum value.
        (replace(&good, "kernel = \"quadratic\"", "kernel = \"quartic\""), "\"quartic\"", "unknown variant `quartic`, expected `quadratic` or `cubic`"),
        // Physically invalid values.
        (replace(&good, "dx = 0.015625", "dx = -0.015625"), "-0.015625", "`mpm.dx` is -0.015625; expected a positive number (m)"),
        (replace(&good, "end_time = 0.3", "end_time = 0.0"), "0.0          # s", "`simulation.end_time` is 0; expected a positive number (s)"),
        (replace(&good, "dt = 1e-4", "dt = 0"), "0                # s, fixed", "`simulation.dt` is 0; expected a positive time step in s, or \"auto\""),
        (replace(&good, "density = 1000.0", "density = -1.0"), "-1.0", "`material.density` is -1"),
        // Body outside the domain.
        (replace(&good, "max = [0.6, 0.6, 0.6]", "max = [0.6, 0.6, 1.6]"), "\"box\"", "body 1 extends outside the domain: z up to 1.6 is above domain_max 1"),
        // Unknown material name.
        (replace(&good, "material = \"cube\"", "material = \"cueb\""), "\"cueb\"", "unknown material `cueb`; expected one of the scene's [[material]] names: cube"),
        // Bad law parameters, via the material registry.
        (replace(&good, "poisson_ratio = 0.3", "poisson_ratio = 0.7"), "poisson_ratio", "material `cube`: parameter `poisson_ratio` = 0.7 is out of range: expected -1 < poisson_ratio < 0.5"),
        (replace(&good, "poisson_ratio = 0.3", "poisson_ratio = 0.3\nyoung = 3"), "young =", "unknown parameter `young` for model `fixed-corotated`"),
        (replace(&good, "model = \"fixed-corotated\"", "model = \"fixed-corrotated\""), "\"fixed-corrotated\"", "unknown material model `fixed-corrotated`"),
        // A key of another shape.
        (replace(&good, "material = \"cube\"", "material = \"cube\"\nradius = 0.125"), "0.125", "`body.radius` does not apply to shape \"box\""),
        // TOML syntax.
        (replace(&good, "dt = 1e-4", "dt = = 1e-4"), "= 1e-4", ""),
    ];
    for (text, at, needle) in &cases {
        rejected(&dir, "check", text, at, needle);
    }
    // `run` rejects the same way, before writing anything.
    let (text, at, needle) = &cases[3];
    rejected(&dir, "run", text, at, needle);
    assert!(
        !dir.join("output").exists(),
        "nothing written for a bad scene"
    );

    // A missing file: exit 2, one line.
    let out = run_in(&dir, &["check", "missing.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("cannot read missing.toml"),
        "{}",
        stderr(&out)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_key_names_the_table() {
    let dir = scratch("missing");
    let good = scene_text("bench_cube_small.toml");
    let text = replace(&good, "dx = 0.015625 ", "# no dx ");
    std::fs::write(dir.join("bad.toml"), &text).unwrap();
    let out = run_in(&dir, &["check", "bad.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let (l, _) = pos(&text, "[mpm]");
    assert!(
        stderr(&out).starts_with(&format!("error: bad.toml:{l}:")),
        "{}",
        stderr(&out)
    );
    assert!(
        stderr(&out).contains("missing field `dx`"),
        "{}",
        stderr(&out)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_example_scene_passes_check() {
    let mut n = 0;
    for e in std::fs::read_dir(scenes_dir()).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let out = deform().arg("check").arg(&p).output().unwrap();
            let so = String::from_utf8_lossy(&out.stdout);
            assert!(out.status.success(), "{}: {}", p.display(), stderr(&out));
            assert!(!so.contains("warning:"), "{}: {so}", p.display());
            n += 1;
        }
    }
    assert!(n >= 5, "the example scenes");
}

#[test]
fn check_warns_about_a_fixed_dt_above_the_cfl_limit() {
    let dir = scratch("cflwarn");
    let text = replace(
        &scene_text("bench_cube_small.toml"),
        "dt = 1e-4",
        "dt = 5e-3",
    );
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let out = run_in(&dir, &["check", "s.toml"]);
    assert!(out.status.success());
    let so = String::from_utf8_lossy(&out.stdout);
    assert!(so.contains("particles: 17576"), "{so}");
    assert!(so.contains("grid: 64 × 64 × 64 nodes"), "{so}");
    assert!(
        so.contains("warning: fixed dt = 5e-3 s is above the CFL limit"),
        "{so}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
