//! cargo-fuzz target: the scene parser must never panic, whatever the bytes
//! (`docs/stability.md`). Run: `cargo +nightly fuzz run scene_parser` in `fuzz/`
//! (or `RUSTC_BOOTSTRAP=1 cargo fuzz run scene_parser` on a stable toolchain).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Err(e) = deform_scene::Scene::parse(text, "fuzz.toml") {
            // Every parse error is located.
            assert!(e.location().is_some(), "unlocated error: {e}");
        }
    }
});
