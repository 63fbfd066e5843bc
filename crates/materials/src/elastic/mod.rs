//! Hyperelastic laws, one per file. Every law takes (`youngs_modulus`, `poisson_ratio`)
//! or (`mu`, `lambda`) in Pa, `density` in kg/m³ (default 1000), its own parameters, and
//! optionally `plasticity = "von-mises" | "bargteil" | "snow"` with that model's
//! parameters ([`crate::plastic`]).

pub mod bounded_neo_hookean;
pub mod fixed_corotated;
pub mod linear;
pub mod neo_hookean;
pub mod neo_hookean_j;
pub mod stvk;

use deform_core::material::{Constructor, MaterialInfo, ParamSpec, DENSITY, ELASTIC_SPECS};

/// A registry description with the shared parameters (elastic constants, density)
/// followed by the model's own.
pub(crate) fn info(
    name: &str,
    summary: &str,
    energy: &str,
    source: &str,
    own: &[ParamSpec],
) -> MaterialInfo {
    let mut params = ELASTIC_SPECS.to_vec();
    params.push(DENSITY);
    params.extend_from_slice(own);
    MaterialInfo {
        name: name.into(),
        summary: summary.into(),
        energy: energy.into(),
        source: source.into(),
        params,
        origin: "built-in".into(),
    }
}

/// (description, f64 constructor, f32 constructor) of every built-in elastic law.
pub fn builtins() -> Vec<(MaterialInfo, Constructor<f64>, Constructor<f32>)> {
    vec![
        (linear::info(), linear::create::<f64>, linear::create::<f32>),
        (stvk::info(), stvk::create::<f64>, stvk::create::<f32>),
        (
            neo_hookean::info(),
            neo_hookean::create::<f64>,
            neo_hookean::create::<f32>,
        ),
        (
            neo_hookean_j::info(),
            neo_hookean_j::create::<f64>,
            neo_hookean_j::create::<f32>,
        ),
        (
            bounded_neo_hookean::info(),
            bounded_neo_hookean::create::<f64>,
            bounded_neo_hookean::create::<f32>,
        ),
        (
            fixed_corotated::info(),
            fixed_corotated::create::<f64>,
            fixed_corotated::create::<f32>,
        ),
    ]
}
