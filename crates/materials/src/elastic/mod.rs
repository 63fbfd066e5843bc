//! Hyperelastic laws.

pub mod fixed_corotated;

use deform_core::material::{Constructor, MaterialInfo};

/// (description, f64 constructor, f32 constructor) of every built-in elastic law.
pub fn builtins() -> Vec<(MaterialInfo, Constructor<f64>, Constructor<f32>)> {
    vec![(
        fixed_corotated::info(),
        fixed_corotated::create::<f64>,
        fixed_corotated::create::<f32>,
    )]
}
