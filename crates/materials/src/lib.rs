//! # deform-materials
//!
//! The built-in constitutive laws of deform (`shared/DESIGN.md` §2), one model per
//! file, each implementing [`deform_core::Material`] generically over the scalar, and
//! [`registry`], which registers them all under the names users type.

pub mod elastic;

use std::sync::Arc;

use deform_core::material::{FnFactory, MaterialRegistry};

/// A registry holding every built-in model.
pub fn registry() -> MaterialRegistry {
    let mut r = MaterialRegistry::new();
    for (info, f64, f32) in elastic::builtins() {
        r.register(Arc::new(FnFactory::new(info, f64, f32)))
            .expect("built-in names are unique");
    }
    r
}
