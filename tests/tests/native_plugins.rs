//! Material plugins written in C, C++ and Fortran (`docs/plugins.md`): the C header is
//! generated from the Rust ABI definitions, and the C and C++ plugins of
//! `plugins/native` load through the ABI, pass the conformance suite of the built-ins
//! and give the curves of their closed forms.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use deform_core::material::conformance::{check_material, ConformanceOptions};
use deform_core::material::{MaterialRegistry, Params};
use deform_core::math::{Mat3, Vec3};
use deform_core::Material;

