//! Hyperelastic laws, one per file. Every law takes (`youngs_modulus`, `poisson_ratio`)
//! or (`mu`, `lambda`) in Pa, `density` in kg/m³ (default 1000), its own parameters, and
//! optionally `plasticity = "von-mises" | "bargteil" | "snow"` with that model's
//! parameters ([`crate::plastic`]). The rubber laws (`ogden`, `yeoh`, `arruda-boyce`,
//! `gent`) take their own moduli and a bulk modulus `kappa` instead of the elastic
//! constants.

pub mod arruda_boyce;
pub mod bounded_neo_hookean;
pub mod fixed_corotated;
pub mod gent;
pub mod linear;
pub mod neo_hookean;
pub mod neo_hookean_j;
pub mod ogden;
pub mod stvk;
pub mod yeoh;

use deform_core::material::invariants::{InvariantEnergy, Isochoric};
use deform_core::material::isotropic::PrincipalEnergy;
use deform_core::material::{Constructor, MaterialInfo, ParamSpec, DENSITY, ELASTIC_SPECS};
use deform_core::math::Vec3;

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

/// A registry description with the model's own parameters followed by density (for
/// laws that take no elastic constants).
pub(crate) fn info_own(
    name: &str,
    summary: &str,
    energy: &str,
    source: &str,
    own: &[ParamSpec],
) -> MaterialInfo {
    let mut params = own.to_vec();
    params.push(DENSITY);
    MaterialInfo {
        name: name.into(),
        summary: summary.into(),
        energy: energy.into(),
        source: source.into(),
        params,
        origin: "built-in".into(),
    }
}

/// W = Ī1 − 3 plus the volumetric J: its principal gradient is ∇Ī1 + ∇J.
struct FirstInvariant(f64);

impl InvariantEnergy<f64> for FirstInvariant {
    fn isochoric(&self, i1: f64, _i2: f64) -> (f64, [f64; 2], [[f64; 2]; 2]) {
        (self.0 * (i1 - 3.0), [self.0, 0.0], [[0.0; 2]; 2])
    }
    fn volumetric(&self, j: f64) -> (f64, f64, f64) {
        let v = 1.0 - self.0;
        (v * j, v, 0.0)
    }
}

/// (Ī1, ∂Ī1/∂σ, ∂J/∂σ) at the principal stretches `s` (J > 0), for the parameter
/// sensitivities of the invariant laws: ∂(∂ψ/∂σ)/∂θ = ∂W₁/∂θ ∇Ī1 + ∂U′/∂θ ∇J.
pub(crate) fn first_invariant_gradient(s: &Vec3<f64>) -> (f64, Vec3<f64>, Vec3<f64>) {
    let j = s.product();
    let i1b = s.norm_squared() / j.cbrt().powi(2);
    let g1 = Isochoric(FirstInvariant(1.0)).dpsi(s);
    let gj = Isochoric(FirstInvariant(0.0)).dpsi(s);
    (i1b, g1, gj)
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
        (ogden::info(), ogden::create::<f64>, ogden::create::<f32>),
        (yeoh::info(), yeoh::create::<f64>, yeoh::create::<f32>),
        (
            arruda_boyce::info(),
            arruda_boyce::create::<f64>,
            arruda_boyce::create::<f32>,
        ),
        (gent::info(), gent::create::<f64>, gent::create::<f32>),
    ]
}
