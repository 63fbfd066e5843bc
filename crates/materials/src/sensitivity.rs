//! Parameter sensitivities of the principal nominal stresses, ∂(∂ψ/∂σ)/∂θ, for the laws
//! that give them in closed form (`ogden`, `yeoh`, `arruda-boyce`, `gent`): what
//! `deform fit` needs for an analytic Jacobian. Other laws (the plugins among them) get
//! finite differences there.
//!
//! The nominal stress of a homogeneous test is P₁₁ = ∂ψ/∂σ₁ at stretches whose lateral
//! components are solved so that the lateral stresses vanish; its total derivative is
//! dP₁₁/dθ = ∂ψ₁/∂θ − H₁f H_ff⁻¹ ∂ψ_f/∂θ (f: the free indices, H = ∂²ψ/∂σ²), which the
//! fitter assembles from these partial derivatives and the material's own tangent.

use deform_core::material::{MaterialError, Params};
use deform_core::math::Vec3;

use crate::elastic::{arruda_boyce, gent, ogden, yeoh};

/// A law whose principal stresses can be differentiated with respect to its parameters.
pub trait StressSensitivity: Send + Sync {
    /// The parameter names, in the order of [`StressSensitivity::dstress`].
    fn names(&self) -> Vec<&'static str>;
    /// ∂(∂ψ/∂σ)/∂θ at principal stretches `s` (J > 0), one vector per parameter, Pa per
    /// unit of the parameter.
    fn dstress(&self, s: &Vec3<f64>) -> Vec<Vec3<f64>>;
}

macro_rules! sensitivity {
    ($law:ty, $params:expr) => {
        impl StressSensitivity for $law {
            fn names(&self) -> Vec<&'static str> {
                $params.iter().map(|s| s.name).collect()
            }
            fn dstress(&self, s: &Vec3<f64>) -> Vec<Vec3<f64>> {
                self.stress_sensitivity(s)
            }
        }
    };
}

sensitivity!(ogden::Ogden<f64>, ogden::PARAMS);
sensitivity!(yeoh::Yeoh<f64>, yeoh::PARAMS);
sensitivity!(arruda_boyce::ArrudaBoyce<f64>, arruda_boyce::PARAMS);
sensitivity!(gent::Gent<f64>, gent::PARAMS);

/// The sensitivity of model `model` with parameter table `p` (the law's own parameters;
/// others such as `density` are ignored), or `Ok(None)` for a law without one.
pub fn stress_sensitivity(
    model: &str,
    p: &Params,
) -> Result<Option<Box<dyn StressSensitivity>>, MaterialError> {
    let mut p = p.clone();
    let take = |p: &mut Params, specs: &[deform_core::material::ParamSpec]| {
        specs
            .iter()
            .map(|s| p.take_spec(model, s))
            .collect::<Result<Vec<f64>, _>>()
    };
    Ok(Some(match model {
        ogden::NAME => Box::new(ogden::from_params::<f64>(&mut p)?),
        yeoh::NAME => {
            let v = take(&mut p, &yeoh::PARAMS)?;
            Box::new(yeoh::Yeoh {
                c: [v[0], v[1], v[2]],
                kappa: v[3],
            })
        }
        arruda_boyce::NAME => {
            let v = take(&mut p, &arruda_boyce::PARAMS)?;
            Box::new(arruda_boyce::ArrudaBoyce {
                mu: v[0],
                lambda_m: v[1],
                kappa: v[2],
            })
        }
        gent::NAME => {
            let v = take(&mut p, &gent::PARAMS)?;
            Box::new(gent::Gent {
                mu: v[0],
                jm: v[1],
                kappa: v[2],
            })
        }
        _ => return Ok(None),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use deform_core::math::Mat3;

    /// ∂ψ/∂σ of the registered law with `p`: the diagonal of P at F = diag(s).
    fn dpsi(model: &str, p: &Params, s: &Vec3<f64>) -> Vec3<f64> {
        let m = crate::registry().create::<f64>(model, p.clone()).unwrap();
        m.first_piola(&Mat3::from_diagonal(s)).diagonal()
    }

    #[test]
    fn sensitivities_match_finite_differences() {
        let cases: Vec<(&str, Params)> = vec![
            (
                "ogden",
                Params::new()
                    .with("mu1", 100.0)
                    .with("alpha1", 1.5)
                    .with("mu2", 5.0)
                    .with("alpha2", 5.0)
                    .with("mu3", -12.5)
                    .with("alpha3", -2.0)
                    .with("kappa", 900.0),
            ),
            (
                "yeoh",
                Params::new()
                    .with("c10", 50.0)
                    .with("c20", -2.0)
                    .with("c30", 0.3)
                    .with("kappa", 900.0),
            ),
            (
                "gent",
                Params::new()
                    .with("mu", 100.0)
                    .with("jm", 20.0)
                    .with("kappa", 900.0),
            ),
            (
                "arruda-boyce",
                Params::new()
                    .with("mu", 100.0)
                    .with("lambda_m", 3.0)
                    .with("kappa", 900.0),
            ),
        ];
        for (model, p) in cases {
            let sens = stress_sensitivity(model, &p).unwrap().unwrap();
            for s in [Vec3::new(1.7, 0.8, 0.75), Vec3::new(0.6, 1.3, 1.25)] {
                let d = sens.dstress(&s);
                for (k, name) in sens.names().iter().enumerate() {
                    let x = p.clone().take_number(name).unwrap().unwrap();
                    let h = 1e-6 * x.abs().max(1.0);
                    let mut hi = p.clone();
                    hi.insert(name, x + h);
                    let mut lo = p.clone();
                    lo.insert(name, x - h);
                    let fd = (dpsi(model, &hi, &s) - dpsi(model, &lo, &s)) / (2.0 * h);
                    assert!(
                        (fd - d[k]).norm() <= 1e-6 * fd.norm().max(1e-3),
                        "{model} ∂/∂{name} at {s}: {} vs fd {}",
                        d[k],
                        fd
                    );
                }
            }
        }
    }
}
