//! An Abaqus UMAT in an MPM scene (`docs/plugins.md`): the Fortran neo-Hookean UMAT of
//! `plugins/native` gives the same `series.csv` as the built-in `neo-hookean` law to
//! round-off, the von Mises UMAT with state variables the same as the built-in
//! `fixed-corotated` + `plasticity = "von-mises"`, a run of it resumed from a
//! checkpoint the same rows as the run that never stopped, the same on the explicit SPH
//! solver, and scene errors of the `umat` model (wrong `nstatv`, f32, an implicit SPH
//! step) are located.

mod common;
use common::*;

/// A small falling neo-Hookean cube (f64, 300 steps of 1e−4 s, it lands on the floor),
/// with the law given by `material`.
fn scene(material: &str) -> String {
    let text = scene_text("bench_cube_small.toml");
    let text = replace(&text, "end_time = 0.3", "end_time = 0.03");
    let text = replace(&text, "min = [0.4, 0.4, 0.4]", "min = [0.45, 0.05, 0.45]");
    let text = replace(&text, "max = [0.6, 0.6, 0.6]", "max = [0.55, 0.15, 0.55]");
    let text = replace(
        &text,
        "model = \"fixed-corotated\"\nyoungs_modulus = 1.0e5   # Pa\npoisson_ratio = 0.3\n",
        material,
    );
    let text = replace(&text, "dir = \"output/bench_cube_small\"", "dir = \"out\"");
    replace(&text, "frame_every = 0.01        # s", "frame_every = 0.03")
}

fn umat_lib() -> Option<&'static std::path::Path> {
    let lib = deform_native_plugins::umat_neo_hookean();
    if lib.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "the UMAT was not built: gfortran is missing on a CI machine (.ci/run installs it)"
        );
        eprintln!("skipped: no gfortran at build time");
    }
    lib
}

/// The largest difference of two runs' series, each column relative to its quantity's
/// scale: the largest value over the run of any column of the same quantity
/// (momentum_x and _z are round-off noise around 0, measured against the falling
/// cube's momentum_y).
fn series_difference(h: &[String], a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let quantity = |x: &str| x.rsplit_once('_').map_or(x, |(q, _)| q).to_string();
    let scale = |c: usize| {
        (0..h.len())
            .filter(|&k| quantity(&h[k]) == quantity(&h[c]))
            .flat_map(|k| a.iter().map(move |r| r[k].abs()))
            .fold(1e-300, f64::max)
    };
    let mut worst: f64 = 0.0;
    for c in 0..h.len() {
        let s = scale(c);
        for (ra, rb) in a.iter().zip(b) {
            worst = worst.max((ra[c] - rb[c]).abs() / s);
        }
    }
    worst
}

#[test]
fn umat_scene_matches_the_built_in_law_to_round_off() {
    let Some(lib) = umat_lib() else { return };
    let (mu, lambda) = (3.0e4, 4.0e4);
    let builtin = format!("model = \"neo-hookean\"\nmu = {mu}\nlambda = {lambda}\n");
    let umat = format!(
        "model = \"umat\"\nplugin = \"{}\"\nprops = [{mu}, {lambda}]\n",
        lib.display()
    );
    let mut series = Vec::new();
    for (name, material) in [("builtin", builtin), ("umat", umat)] {
        let dir = scratch(&format!("umat-{name}"));
        std::fs::write(dir.join("scene.toml"), scene(&material)).unwrap();
        let out = run_in(&dir, &["run", "scene.toml", "--quiet"]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        series.push(read_series(&dir.join("out/series.csv")));
    }
    let ((ha, a), (hb, b)) = (&series[0], &series[1]);
    assert_eq!(ha, hb);
    assert_eq!(a.len(), b.len());
    assert!(a.len() >= 300, "{} rows", a.len());
    let worst = series_difference(ha, a, b);
    assert!(worst < 1e-9, "largest relative series difference {worst:e}");
    // The cube really deformed: it landed, so the elastic energy is not zero.
    let e = ha.iter().position(|h| h == "elastic_energy").unwrap();
    assert!(a.iter().map(|r| r[e]).fold(0.0, f64::max) > 0.0);
}

fn von_mises_lib() -> Option<&'static std::path::Path> {
    let lib = deform_native_plugins::umat_von_mises();
    if lib.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "the UMAT was not built: gfortran is missing on a CI machine (.ci/run installs it)"
        );
        eprintln!("skipped: no gfortran at build time");
    }
    lib
}

/// μ, λ, σ_y, H (Pa) of the von Mises scenes: the cube lands at 1 m/s, an impact stress
/// ρ c v ≈ 1e4 Pa, five times the yield stress.
const VM: [f64; 4] = [3.0e4, 4.0e4, 2.0e3, 1.0e4];

fn von_mises_materials(lib: &std::path::Path) -> [(&'static str, String); 3] {
    let [mu, lambda, sy, hard] = VM;
    [
        (
            "builtin",
            format!(
                "model = \"fixed-corotated\"\nmu = {mu}\nlambda = {lambda}\n\
                 plasticity = \"von-mises\"\nyield_stress = {sy}\nhardening = {hard}\n"
            ),
        ),
        (
            "umat",
            format!(
                "model = \"umat\"\nplugin = \"{}\"\nprops = [{mu}, {lambda}, {sy}, {hard}]\nnstatv = 10\n",
                lib.display()
            ),
        ),
        (
            "elastic",
            format!("model = \"fixed-corotated\"\nmu = {mu}\nlambda = {lambda}\n"),
        ),
    ]
}

/// The von Mises UMAT with state variables (STATEV = Fp⁻¹, α) and the built-in law with
/// its return give the same `series.csv` to round-off, and plasticity mattered: the
/// elastic law's series is far from both.
#[test]
fn von_mises_umat_scene_matches_the_built_in_return_to_round_off() {
    let Some(lib) = von_mises_lib() else { return };
    let mut series = Vec::new();
    for (name, material) in von_mises_materials(lib) {
        let dir = scratch(&format!("umat-vm-{name}"));
        std::fs::write(dir.join("scene.toml"), scene(&material)).unwrap();
        let out = run_in(&dir, &["run", "scene.toml", "--quiet", "--force"]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        series.push(read_series(&dir.join("out/series.csv")));
    }
    let ((ha, a), (hb, b), (he, e)) = (&series[0], &series[1], &series[2]);
    assert_eq!(ha, hb);
    assert_eq!(ha, he);
    assert_eq!(a.len(), b.len());
    assert!(a.len() >= 300, "{} rows", a.len());
    let worst = series_difference(ha, a, b);
    let elastic = series_difference(ha, a, e);
    println!("largest relative series difference: UMAT {worst:e}, elastic law {elastic:e}");
    assert!(worst < 1e-9, "largest relative series difference {worst:e}");
    assert!(elastic > 1e-2, "plasticity changed nothing: {elastic:e}");
}

/// The SPH 8-node bar of `seed_bar_8.toml` with `material`, undeformed at t = 0, its
/// free face pulled by 20 % in 10 ms (0.2 m/s) and held until 50 ms.
fn sph_bar(material: &str) -> String {
    let text = replace(
        &scene_text("seed_bar_8.toml"),
        "model = \"neo-hookean\"\nyoungs_modulus = 100.0\npoisson_ratio = 0.0\n",
        material,
    );
    let text = replace(
        &text,
        "initial_deformation = [[1.002, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n",
        "",
    );
    let text = replace(&text, "end_time = 0.5", "end_time = 0.05");
    format!(
        "{text}\n[[sph.prescribed]]\nmin = [0.0099, -1.0, -1.0]\nmax = [1.0, 1.0, 1.0]\n\
         velocity = [0.2, 0.0, 0.0]\nstop = 0.01\n"
    )
}

/// On the explicit SPH solver too (`crates/sph/src/history.rs`), the von Mises UMAT with
/// state variables gives the built-in law's `series.csv` to round-off (the bar's pulled
/// face, 20 % at a stress several times the yield stress), and plasticity mattered.
#[test]
fn von_mises_umat_on_sph_matches_the_built_in_return_to_round_off() {
    let Some(lib) = von_mises_lib() else { return };
    let mut series = Vec::new();
    for (name, material) in von_mises_materials(lib) {
        let dir = scratch(&format!("umat-vm-sph-{name}"));
        std::fs::write(dir.join("scene.toml"), sph_bar(&material)).unwrap();
        let out = run_in(&dir, &["run", "scene.toml", "--quiet", "--out", "out"]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        series.push(read_series(&dir.join("out/series.csv")));
    }
    let ((ha, a), (hb, b), (he, e)) = (&series[0], &series[1], &series[2]);
    assert_eq!(ha, hb);
    assert_eq!(ha, he);
    assert_eq!(a.len(), b.len());
    assert!(a.len() >= 500, "{} rows", a.len());
    let worst = series_difference(ha, a, b);
    let elastic = series_difference(ha, a, e);
    println!("SPH: largest relative series difference: UMAT {worst:e}, elastic law {elastic:e}");
    assert!(worst < 1e-9, "largest relative series difference {worst:e}");
    assert!(elastic > 1e-2, "plasticity changed nothing: {elastic:e}");
}

/// A run of the von Mises UMAT resumed from a checkpoint (its STATEV travel in it)
/// writes exactly the rows of the run that never stopped.
#[test]
fn von_mises_umat_run_resumes_from_a_checkpoint() {
    let Some(lib) = von_mises_lib() else { return };
    let dir = scratch("umat-vm-resume");
    let material = &von_mises_materials(lib)[1].1;
    std::fs::write(dir.join("scene.toml"), scene(material)).unwrap();
    let out = run_in(
        &dir,
        &[
            "run",
            "scene.toml",
            "--quiet",
            "--force",
            "--checkpoint-every",
            "0.01",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let full = dir.join("out");
    let mut cks: Vec<String> = std::fs::read_dir(&full)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("checkpoint_") && n.ends_with(".bin"))
        .collect();
    cks.sort();
    assert!(cks.len() >= 2, "{cks:?}");
    // The second checkpoint (t ≈ 0.01 s, step 101) is after the landing (t ≈ 3 ms):
    // particles have flowed, so STATEV is not the virgin state.
    let ck = full.join(&cks[1]);
    let resumed = dir.join("resumed");
    let _ = std::fs::remove_dir_all(&resumed);
    let out = run_in(
        &dir,
        &[
            "run",
            "scene.toml",
            "--quiet",
            "--out",
            resumed.to_str().unwrap(),
            "--resume",
            ck.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let lines = |d: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(d.join("series.csv"))
            .unwrap()
            .lines()
            .map(String::from)
            .collect()
    };
    let (a, b) = (lines(&full), lines(&resumed));
    assert_eq!(a[0], b[0]);
    let first_step: usize = b[1].split(',').next().unwrap().parse().unwrap();
    assert!(
        first_step > 50 && b.len() > 100,
        "resumed at step {first_step}"
    );
    assert_eq!(
        &a[first_step..],
        &b[1..],
        "series rows differ after the resume"
    );
}

#[test]
fn umat_scene_errors_are_located() {
    let Some(lib) = umat_lib() else { return };
    let Some(vm) = von_mises_lib() else { return };
    let dir = scratch("umat-errors");
    let props = "props = [3.0e4, 4.0e4, 2.0e3, 1.0e4]";
    let cases = [
        (
            format!(
                "model = \"umat\"\nplugin = \"{}\"\n{props}\nnstatv = 3\n",
                vm.display()
            ),
            "NSTATV = 3",
        ),
        (
            format!(
                "model = \"umat\"\nplugin = \"{}\"\n{props}\nnstatv = 2.5\n",
                vm.display()
            ),
            "whole number",
        ),
        (
            format!(
                "model = \"umat\"\nplugin = \"{}\"\nprops = [1.0, \"x\"]\n",
                lib.display()
            ),
            "expected an array of numbers",
        ),
        (
            "model = \"umat\"\nplugin = \"no_such_umat.so\"\nprops = [1.0]\n".to_string(),
            "no such file",
        ),
    ];
    for (material, expect) in cases {
        std::fs::write(dir.join("scene.toml"), scene(&material)).unwrap();
        let out = run_in(&dir, &["run", "scene.toml", "--quiet"]);
        assert_eq!(out.status.code(), Some(2), "{material}: {}", stderr(&out));
        let e = stderr(&out);
        assert!(
            e.contains(expect) && e.contains("scene.toml:"),
            "{material}: {e}"
        );
    }
    // f32, and an implicit SPH step (which would not advance the state rows).
    let material = format!(
        "model = \"umat\"\nplugin = \"{}\"\n{props}\nnstatv = 10\n",
        vm.display()
    );
    let f32 = replace(
        &scene(&material),
        "solver = \"mpm\"\n",
        "solver = \"mpm\"\nprecision = \"f32\"\n",
    );
    let sph = replace(
        &sph_bar(&material),
        "integrator = \"symplectic-euler\"",
        "integrator = \"newmark\"",
    );
    for (name, text, expect) in [
        ("f32", f32, "double precision"),
        ("sph", sph, "only the explicit integrator"),
    ] {
        std::fs::write(dir.join("scene.toml"), text).unwrap();
        let out = run_in(&dir, &["run", "scene.toml", "--quiet", "--force"]);
        assert_eq!(out.status.code(), Some(2), "{name}: {}", stderr(&out));
        let e = stderr(&out);
        assert!(
            e.contains(expect) && e.contains("scene.toml:"),
            "{name}: {e}"
        );
    }
}

/// A bare `plugin = "libumat.so"` is the file in the scene's folder (here the current
/// directory), never one that `dlopen` would find by searching: with the faulty UMAT
/// (zero stress at these strains) under the same name on `LD_LIBRARY_PATH`, the run
/// equals the run of the neo-Hookean UMAT named by its absolute path.
#[test]
fn a_bare_umat_name_is_the_file_beside_the_scene_not_a_search() {
    if !cfg!(target_os = "linux") {
        return;
    }
    let Some(lib) = umat_lib() else { return };
    let faulty = deform_native_plugins::umat_faulty().expect("built with the neo-Hookean UMAT");
    let dir = scratch("umat-bare");
    for d in ["here", "elsewhere"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
    }
    std::fs::copy(lib, dir.join("here/libumat.so")).unwrap();
    std::fs::copy(faulty, dir.join("elsewhere/libumat.so")).unwrap();
    let props = "props = [3.0e4, 4.0e4]\n";
    let mut series = Vec::new();
    for (name, plugin) in [
        ("bare", "libumat.so".to_string()),
        ("absolute", lib.display().to_string()),
    ] {
        let here = dir.join("here");
        let material = format!("model = \"umat\"\nplugin = \"{plugin}\"\n{props}");
        let text = replace(
            &scene(&material),
            "dir = \"out\"",
            &format!("dir = \"out-{name}\""),
        );
        std::fs::write(here.join("scene.toml"), text).unwrap();
        let out = deform()
            .current_dir(&here)
            .env("LD_LIBRARY_PATH", dir.join("elsewhere"))
            .args(["run", "scene.toml", "--quiet"])
            .output()
            .expect("deform runs");
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        series.push(std::fs::read(here.join(format!("out-{name}/series.csv"))).unwrap());
    }
    assert!(
        series[0] == series[1],
        "the bare name loaded another library than the file beside the scene"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The numerical-fracture watch leaves a material with state variables alone (it may be
/// plastic and neck), as it does a built-in plastic one, and watches the elastic one.
#[test]
fn fracture_watch_skips_a_umat_with_state_variables() {
    let Some(lib) = von_mises_lib() else { return };
    let [builtin, umat, elastic] = von_mises_materials(lib);
    let mut text = scene(&umat.1);
    for (name, m) in [("plastic", &builtin.1), ("jelly", &elastic.1)] {
        text.push_str(&format!(
            "\n[[material]]\nname = \"{name}\"\n{m}density = 1000.0\n\n[[body]]\nmaterial = \"{name}\"\nshape = \"box\"\nmin = [0.2, 0.3, 0.2]\nmax = [0.3, 0.4, 0.3]\n"
        ));
    }
    let scene = deform_scene::Scene::parse(&text, "scene.toml").unwrap();
    let registry = deform_cli::build::registry(&scene).unwrap();
    let laws = scene.resolve_materials::<f64>(&registry).unwrap();
    assert!(laws[0].history().is_some());
    let (watched, _) = deform_cli::driver::fracture_watch(&scene, &laws).unwrap();
    let names: Vec<&str> = watched.iter().map(|(_, l)| l.as_str()).collect();
    assert_eq!(names, ["material `jelly` (body 3)"], "{names:?}");
}
