//! # deform-native-plugins
//!
//! Material plugins written in other languages, compiled by this crate's `build.rs`
//! into shared libraries that deform loads through the same C ABI as a Rust plugin
//! (`include/deform_material_plugin.h`, `docs/plugins.md`):
//!
//! | library | language | model | law |
//! |---|---|---|---|
//! | [`gent_c`] | C99 | `gent-c` | Gent 1996, decoupled volumetric term |
//! | [`yeoh_cpp`] | C++17 | `yeoh-cpp` | Yeoh 1993, three terms |
//! | [`umat_neo_hookean`] | Fortran 90 | `umat` | an Abaqus UMAT: compressible neo-Hookean (log J form) |
//! | [`umat_von_mises`] | Fortran 90 | `umat` | an Abaqus UMAT with 10 state variables: finite-strain von Mises plasticity, exactly the built-in `fixed-corotated` + `plasticity = "von-mises"` |
//! | [`umat_faulty`] | Fortran 90 | `umat` | a UMAT that misbehaves on purpose (NaN, PNEWDT < 1) for the error tests |
//!
//! The functions return the path of the built library (inside cargo's `OUT_DIR`), or
//! `None` for a Fortran UMAT when no Fortran compiler was found at build time.

use std::path::Path;

fn built(path: &'static str) -> Option<&'static Path> {
    (!path.is_empty()).then(|| Path::new(path))
}

/// The Gent plugin written in C (`plugins/native/c/gent.c`).
pub fn gent_c() -> &'static Path {
    Path::new(env!("DEFORM_NATIVE_GENT_C"))
}

/// The Yeoh plugin written in C++ (`plugins/native/cpp/yeoh.cpp`).
pub fn yeoh_cpp() -> &'static Path {
    Path::new(env!("DEFORM_NATIVE_YEOH_CPP"))
}

/// The neo-Hookean Abaqus UMAT written in Fortran
/// (`plugins/native/fortran/neo_hookean_umat.f90`), if gfortran was found.
pub fn umat_neo_hookean() -> Option<&'static Path> {
    built(env!("DEFORM_NATIVE_UMAT_NEO_HOOKEAN"))
}

/// The finite-strain von Mises UMAT with state variables (STATEV = Fp⁻¹, α; NSTATV = 10,
/// PROPS = μ, λ, σ_y, H) written in Fortran (`plugins/native/fortran/von_mises_umat.f90`),
/// if gfortran was found.
pub fn umat_von_mises() -> Option<&'static Path> {
    built(env!("DEFORM_NATIVE_UMAT_VON_MISES"))
}

/// A deliberately faulty UMAT (`plugins/native/fortran/faulty_umat.f90`), if gfortran
/// was found.
pub fn umat_faulty() -> Option<&'static Path> {
    built(env!("DEFORM_NATIVE_UMAT_FAULTY"))
}
