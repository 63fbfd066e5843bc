//! # deform-plugin-testkit
//!
//! Support for tests and benchmarks of material plugins (`docs/plugins.md`):
//!
//! * [`cdylib`] builds the plugin crates and the broken fixtures of
//!   `tests/fixtures/plugins/` as real shared libraries, once per test binary, with
//!   `cargo build -p … --features …/dynamic` in the *same profile* as the running test
//!   (so a law compiled into the cdylib is the same machine code as the statically
//!   linked one) and in a separate target directory `<target>/plugin-cdylibs` (the
//!   cdylib's file name carries no feature hash, so sharing the main target directory
//!   would let the feature-less build of `cargo build --workspace` overwrite it).
//!
//! The physics checks are core's public conformance suite
//! (`deform_core::material::conformance`), run on the laws seen through the ABI.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The plugin crates of the workspace (built with their `dynamic` feature).
pub const PLUGIN_CRATES: [&str; 3] = ["mooney-rivlin", "generalized-mooney-rivlin", "knowles"];

/// The broken fixtures of `tests/fixtures/plugins/` (their `dynamic` feature is default).
pub const FIXTURE_CRATES: [&str; 8] = [
    "fixture-abi-1-0",
    "fixture-missing-symbol",
    "fixture-future-abi",
    "fixture-wrong-abi",
    "fixture-wrong-size",
    "fixture-panicking-law",
    "fixture-nan-law",
    "fixture-failing-return",
];

/// The workspace root (two levels above this crate).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("testkit lives in plugins/testkit")
        .to_path_buf()
}

/// (target directory, whether the running binary is a release build), from the path of
/// the running test or bench executable (`<target>/<profile>/deps/<name>`).
fn target_and_profile() -> (PathBuf, bool) {
    let release = !cfg!(debug_assertions);
    let exe = std::env::current_exe().ok();
    let target = exe
        .as_deref()
        .and_then(|e| e.parent()) // deps
        .and_then(|d| d.parent()) // profile
        .and_then(|p| p.parent())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| workspace_root().join("target"));
    (target, release)
}

/// Builds every plugin and fixture cdylib (once per process) and returns the folder that
/// holds them. Panics with cargo's output if the build fails (a test-setup failure).
pub fn cdylib_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let (target, release) = target_and_profile();
        let target_dir = target.join("plugin-cdylibs");
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.arg("build")
            .arg("--manifest-path")
            .arg(workspace_root().join("Cargo.toml"))
            .arg("--target-dir")
            .arg(&target_dir);
        if release {
            cmd.arg("--release");
        }
        for c in PLUGIN_CRATES.iter().chain(&FIXTURE_CRATES) {
            cmd.args(["-p", c]);
        }
        let features: Vec<String> = PLUGIN_CRATES
            .iter()
            .map(|c| format!("{c}/dynamic"))
            .collect();
        cmd.arg("--features").arg(features.join(","));
        let out = cmd
            .output()
            .expect("cannot run cargo to build the plugin cdylibs");
        assert!(
            out.status.success(),
            "building the plugin cdylibs failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        target_dir.join(if release { "release" } else { "debug" })
    })
}

/// Path of the cdylib of crate `krate` (built on first use).
pub fn cdylib(krate: &str) -> PathBuf {
    cdylib_dir().join(deform_scene::plugin::plugin_file_name(krate))
}
