//! The C header of the plugin ABI, `include/deform_material_plugin.h`, is generated from
//! the Rust definitions (`src/plugin/abi.rs` and the plastic state of
//! `src/material/mod.rs`) by cbindgen with `cbindgen.toml`, and checked in. This test
//! fails when the checked-in header and the Rust ABI disagree.

use std::path::Path;

/// The header as cbindgen generates it now.
fn generated_header(core: &Path) -> String {
    let config = cbindgen::Config::from_file(core.join("cbindgen.toml")).unwrap();
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(core.join("src/plugin/abi.rs"))
        .with_src(core.join("src/material/mod.rs"))
        .generate()
        .expect("cbindgen cannot read the ABI")
        .write(&mut out);
    String::from_utf8(out).unwrap()
}

/// A changed field, type or constant in `abi.rs` without a regenerated header fails
/// here. Regenerate with `DEFORM_BLESS=1 cargo test --release -p deform-core --test
/// c_header`.
#[test]
fn c_header_is_generated_from_the_abi() {
    let core = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = core.join("../../include/deform_material_plugin.h");
    let want = generated_header(core);
    if std::env::var_os("DEFORM_BLESS").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "{} differs from the header cbindgen generates from the Rust ABI; regenerate it \
         with DEFORM_BLESS=1 cargo test --release -p deform-core --test c_header",
        path.display()
    );
}
