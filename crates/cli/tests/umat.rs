//! An Abaqus UMAT in an MPM scene (`docs/plugins.md`): the Fortran neo-Hookean UMAT of
//! `plugins/native` gives the same `series.csv` as the built-in `neo-hookean` law to
//! round-off, and scene errors of the `umat` model are located.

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
    // Each column relative to its quantity's scale: the largest value over the run of
    // any column of the same quantity (momentum_x and _z are round-off noise around 0,
    // measured against the falling cube's momentum_y).
    let quantity = |h: &str| h.rsplit_once('_').map_or(h, |(q, _)| q).to_string();
    let scale = |c: usize| {
        (0..ha.len())
            .filter(|&k| quantity(&ha[k]) == quantity(&ha[c]))
            .flat_map(|k| a.iter().map(move |r| r[k].abs()))
            .fold(1e-300, f64::max)
    };
    let mut worst: f64 = 0.0;
    for c in 0..ha.len() {
        let s = scale(c);
        for (ra, rb) in a.iter().zip(b) {
            worst = worst.max((ra[c] - rb[c]).abs() / s);
        }
    }
    assert!(worst < 1e-9, "largest relative series difference {worst:e}");
    // The cube really deformed: it landed, so the elastic energy is not zero.
    let e = ha.iter().position(|h| h == "elastic_energy").unwrap();
    assert!(a.iter().map(|r| r[e]).fold(0.0, f64::max) > 0.0);
}

#[test]
fn umat_scene_errors_are_located() {
    let Some(lib) = umat_lib() else { return };
    let dir = scratch("umat-errors");
    let cases = [
        (
            format!(
                "model = \"umat\"\nplugin = \"{}\"\nprops = [1.0, 2.0]\nnstatv = 3\n",
                lib.display()
            ),
            "state variables",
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
        let text = replace(&scene(&material), "dir = \"out\"", &format!("dir = \"out-{name}\""));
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
