//! A plugin path is opened where the scene (or `--plugin`) says, never searched for
//! (issue 13): with a library of the same file name on `LD_LIBRARY_PATH`, a bare
//! `libdeform_law.so` relative to the current directory still loads the file there.

use std::path::Path;
use std::process::Command;

use deform_plugin_testkit::cdylib;

const LIB: &str = "libdeform_law.so";

/// `dir/here/LIB` is the Knowles plugin, `dir/elsewhere/LIB` a broken fixture
/// (descriptor ABI 2.0), which `dlopen` would find first by searching.
fn two_libraries(name: &str) -> std::path::PathBuf {
    let dir =
        std::env::temp_dir().join(format!("deform-plugin-paths-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for d in ["here", "elsewhere"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
    }
    std::fs::copy(cdylib("knowles"), dir.join("here").join(LIB)).unwrap();
    std::fs::copy(cdylib("fixture-wrong-abi"), dir.join("elsewhere").join(LIB)).unwrap();
    dir
}

fn deform(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_deform"))
        .current_dir(dir.join("here"))
        .env("LD_LIBRARY_PATH", dir.join("elsewhere"))
        .args(args)
        .output()
        .expect("deform runs")
}

#[test]
fn a_bare_plugin_name_is_the_file_in_the_current_directory_not_a_search() {
    if !cfg!(target_os = "linux") {
        return;
    }
    let dir = two_libraries("bare");
    let curves = deform(
        &dir,
        &[
            "curves",
            "--plugin",
            LIB,
            "--material",
            "knowles",
            "--param",
            "mu=100",
            "--param",
            "kappa=1000",
            "--mode",
            "uniaxial",
            "--stretch",
            "0.8:1.2:0.1",
        ],
    );
    let e = String::from_utf8_lossy(&curves.stderr);
    assert!(
        curves.status.success(),
        "curves --plugin loaded another library: {e}"
    );
    assert!(String::from_utf8_lossy(&curves.stdout).starts_with("stretch,knowles\n"));

    // A scene in the current directory, given as `scene.toml`: its folder is "".
    let mut scene = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/jelly_drop.toml"),
    )
    .unwrap();
    let at = scene.find("[[material]]").expect("a material table");
    let end = scene[at..].find("\n\n").map_or(scene.len(), |e| at + e);
    let name = scene[at..end]
        .lines()
        .find(|l| l.trim_start().starts_with("name"))
        .unwrap()
        .to_string();
    scene.replace_range(
        at..end,
        &format!("[[material]]\n{name}\nplugin = \"{LIB}\"\nmodel = \"knowles\"\ndensity = 1000.0\nmu = 1.0e4\nkappa = 5.0e4"),
    );
    std::fs::write(dir.join("here/scene.toml"), scene).unwrap();
    let check = deform(&dir, &["check", "scene.toml"]);
    let e = String::from_utf8_lossy(&check.stderr);
    assert!(
        check.status.success(),
        "deform check loaded another library: {e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
