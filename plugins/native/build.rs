//! Builds the non-Rust plugins of this crate as shared libraries in `OUT_DIR`, with the
//! C and C++ compilers the `cc` crate finds (honouring `CC`, `CXX`, `CFLAGS`, …) and
//! `gfortran` (or `$FC`) for the Fortran UMATs, and tells the crate where they are
//! (`DEFORM_NATIVE_<NAME>` compile-time variables read by `src/lib.rs`).
//!
//! A missing Fortran compiler is not a build error (the C and C++ plugins still build):
//! the UMAT paths are then empty and `src/lib.rs` says so.

use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let here = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let include = here.join("../../include");
    println!(
        "cargo:rerun-if-changed={}",
        include.join("deform_material_plugin.h").display()
    );
    println!("cargo:rerun-if-env-changed=FC");

    let c = cc::Build::new().get_compiler();
    let cxx = cc::Build::new().cpp(true).get_compiler();
    let libs = [
        ("GENT_C", "c/gent.c", Lang::C, "gent_c"),
        ("YEOH_CPP", "cpp/yeoh.cpp", Lang::Cxx, "yeoh_cpp"),
        (
            "UMAT_NEO_HOOKEAN",
            "fortran/neo_hookean_umat.f90",
            Lang::Fortran,
            "umat_neo_hookean",
        ),
        (
            "UMAT_VON_MISES",
            "fortran/von_mises_umat.f90",
            Lang::Fortran,
            "umat_von_mises",
        ),
        (
            "UMAT_FAULTY",
            "fortran/faulty_umat.f90",
            Lang::Fortran,
            "umat_faulty",
        ),
    ];
    for (key, src, lang, stem) in libs {
        let src = here.join(src);
        println!("cargo:rerun-if-changed={}", src.display());
        let lib = out.join(format!("lib{stem}.so"));
        let mut cmd = match lang {
            Lang::C => {
                let mut c = c.to_command();
                c.arg("-std=c99");
                c
            }
            Lang::Cxx => {
                let mut c = cxx.to_command();
                c.arg("-std=c++17");
                c
            }
            Lang::Fortran => {
                let fc = std::env::var("FC").unwrap_or_else(|_| "gfortran".into());
                let mut c = Command::new(fc);
                c.args(["-ffree-form", "-Wno-unused-dummy-argument"])
                    .arg("-J")
                    .arg(&out);
                c
            }
        };
        cmd.args(["-O2", "-shared", "-fPIC", "-Wall"])
            .arg("-I")
            .arg(&include)
            .arg(&src)
            .arg("-o")
            .arg(&lib);
        if matches!(lang, Lang::C) {
            cmd.arg("-lm");
        }
        match cmd.output() {
            Ok(o) if o.status.success() => {
                println!("cargo:rustc-env=DEFORM_NATIVE_{key}={}", lib.display());
            }
            Ok(o) if matches!(lang, Lang::Fortran) => {
                warn_fortran(&src, &String::from_utf8_lossy(&o.stderr));
                println!("cargo:rustc-env=DEFORM_NATIVE_{key}=");
            }
            Err(e) if matches!(lang, Lang::Fortran) => {
                warn_fortran(&src, &e.to_string());
                println!("cargo:rustc-env=DEFORM_NATIVE_{key}=");
            }
            Ok(o) => panic!(
                "compiling {} failed:\n{}",
                src.display(),
                String::from_utf8_lossy(&o.stderr)
            ),
            Err(e) => panic!("cannot run the compiler for {}: {e}", src.display()),
        }
    }
}

#[derive(Clone, Copy)]
enum Lang {
    C,
    Cxx,
    Fortran,
}

fn warn_fortran(src: &Path, why: &str) {
    println!(
        "cargo:warning=Fortran UMAT {} not built ({}); install gfortran (Debian: apt-get install gfortran) for the UMAT tests",
        src.display(),
        why.lines().next().unwrap_or("").trim()
    );
}
