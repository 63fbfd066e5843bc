//! Multiplicative plasticity, F = Fe Fp, composed with any elastic law.
//!
//! A plastic material is an elastic law plus a [`PlasticModel`]: [`Elastoplastic<T, E, P>`]
//! (monomorphised for each pair, so a solver's per-particle loop has no dynamic call).
//! It is selected in the same parameter table as the elastic law by the text parameter
//! `plasticity`:
//!
//! | `plasticity` | model | parameters |
//! |---|---|---|
//! | `"von-mises"` | [`von_mises::VonMises`]: exact radial return on Hencky strain | `yield_stress` (Pa), `hardening` (Pa, 0) |
//! | `"bargteil"` | [`bargteil::Bargteil`]: the multiplicative heuristic of Bargteil et al. 2007 | `yield_stress` (Pa), `hardening` (Pa, 0), `plastic_flow_rate` (1, 1) |
//! | `"snow"` | [`snow::Snow`]: singular-value clamping (Stomakhin et al. 2013) | `critical_compression` (1, 0.025), `critical_stretch` (1, 0.0075) |
//!
//! The solver stores Fe and the [`PlasticState`] per particle and calls
//! [`Material::plastic_return`] (or its batch form) after each elastic predictor
//! Fe ← (I + Δt ∇v) Fe. `PlasticState::plastic_strain` is the accumulated equivalent
//! plastic strain α (the hardening variable) and `volume_ratio` = det Fp.
//!
//! All three returns act on the principal stretches of Fe and keep its rotations
//! (F = U diag(σ) Vᵀ ⇒ Fe_new = U diag(σ_new) Vᵀ). An inverted trial state (σ₃ ≤ 0, J ≤ 0)
//! never flows: plastic flow is not defined there; the elastic law's restoring force
//! (if any) acts, and the yield function reports it admissible (−1).

pub mod bargteil;
pub mod snow;
pub mod von_mises;

use std::sync::Arc;

use deform_core::material::{MaterialError, ParamSpec, Params, PlasticState, DENSITY};
use deform_core::math::{svd3, Mat3, Mat9, Real, Svd3, Vec3};
use deform_core::Material;

/// The text parameter that selects a plastic model.
pub const PLASTICITY: &str = "plasticity";

/// A plastic return acting on the elastic gradient of an elastic law `E`.
pub trait PlasticModel<T: Real>: Send + Sync + 'static {
    /// False only for [`NoPlasticity`]: lets solvers skip the plastic pass.
    const ACTIVE: bool = true;

    /// The return map: projected (Fe, state), or `None` when (Fe, state) is admissible.
    fn project<E: Material<T>>(
        &self,
        elastic: &E,
        fe: &Mat3<T>,
        state: &PlasticState<T>,
    ) -> Option<(Mat3<T>, PlasticState<T>)>;

    /// Normalised yield function (≤ 0 admissible), dimensionless.
    fn yield_function<E: Material<T>>(
        &self,
        elastic: &E,
        fe: &Mat3<T>,
        state: &PlasticState<T>,
    ) -> Option<T>;
}

/// The absence of plasticity: a purely elastic law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoPlasticity;

impl<T: Real> PlasticModel<T> for NoPlasticity {
    const ACTIVE: bool = false;
    fn project<E: Material<T>>(
        &self,
        _: &E,
        _: &Mat3<T>,
        _: &PlasticState<T>,
    ) -> Option<(Mat3<T>, PlasticState<T>)> {
        None
    }
    fn yield_function<E: Material<T>>(&self, _: &E, _: &Mat3<T>, _: &PlasticState<T>) -> Option<T> {
        None
    }
}

/// An elastic law `E` with a plastic model `P` (or [`NoPlasticity`]) and a reference
/// density. Every elastic method is forwarded to `E` (batched ones included, so a law's
/// own batch kernels are kept); Ψ and P are those of the elastic gradient Fe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elastoplastic<T, E, P> {
    /// The elastic law, evaluated at Fe.
    pub elastic: E,
    /// The plastic model.
    pub plastic: P,
    /// Reference mass density ρ, kg/m³.
    pub density: T,
}

impl<T: Real, E: Material<T>, P: PlasticModel<T>> Material<T> for Elastoplastic<T, E, P> {
    #[inline(always)]
    fn energy_density(&self, f: &Mat3<T>) -> T {
        self.elastic.energy_density(f)
    }
    #[inline(always)]
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> {
        self.elastic.first_piola(f)
    }
    #[inline(always)]
    fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
        self.elastic.first_piola_differential(f, df)
    }
    fn tangent(&self, f: &Mat3<T>) -> Mat9<T> {
        self.elastic.tangent(f)
    }
    fn p_wave_modulus(&self) -> T {
        self.elastic.p_wave_modulus()
    }
    fn stress_bound(&self) -> Option<T> {
        self.elastic.stress_bound()
    }
    fn invertible(&self) -> bool {
        self.elastic.invertible()
    }
    fn in_domain(&self, f: &Mat3<T>) -> bool {
        self.elastic.in_domain(f)
    }
    fn has_plasticity(&self) -> bool {
        P::ACTIVE
    }
    fn plastic_return(
        &self,
        fe: &Mat3<T>,
        state: &PlasticState<T>,
    ) -> Option<(Mat3<T>, PlasticState<T>)> {
        self.plastic.project(&self.elastic, fe, state)
    }
    fn yield_function(&self, fe: &Mat3<T>, state: &PlasticState<T>) -> Option<T> {
        self.plastic.yield_function(&self.elastic, fe, state)
    }
    fn density(&self) -> Option<T> {
        Some(self.density)
    }
    fn energy_density_batch(&self, f: &[Mat3<T>], out: &mut [T]) {
        self.elastic.energy_density_batch(f, out)
    }
    fn first_piola_batch(&self, f: &[Mat3<T>], out: &mut [Mat3<T>]) {
        self.elastic.first_piola_batch(f, out)
    }
    fn first_piola_differential_batch(&self, f: &[Mat3<T>], df: &[Mat3<T>], out: &mut [Mat3<T>]) {
        self.elastic.first_piola_differential_batch(f, df, out)
    }
    fn kirchhoff_batch(&self, f: &[Mat3<T>], out: &mut [Mat3<T>]) {
        self.elastic.kirchhoff_batch(f, out)
    }
    fn kirchhoff_energy_batch(&self, f: &[Mat3<T>], tau: &mut [Mat3<T>], psi: &mut [T]) -> bool {
        self.elastic.kirchhoff_energy_batch(f, tau, psi)
    }
    fn plastic_return_batch(&self, fe: &mut [Mat3<T>], state: &mut [PlasticState<T>]) -> usize {
        debug_assert_eq!(fe.len(), state.len());
        if !P::ACTIVE {
            return 0;
        }
        let mut flowed = 0;
        for (f, s) in fe.iter_mut().zip(state.iter_mut()) {
            if let Some((nf, ns)) = self.plastic.project(&self.elastic, f, s) {
                *f = nf;
                *s = ns;
                flowed += 1;
            }
        }
        flowed
    }
}

/// SVD of Fe and its principal log stretches, or `None` for σ₃ ≤ 0 (inverted or
/// degenerate Fe, where no plastic flow is defined).
#[inline(always)]
pub(crate) fn principal_log<T: Real>(fe: &Mat3<T>) -> Option<(Svd3<T>, Vec3<T>)> {
    let d = svd3(fe);
    if d.sigma[2] > T::zero() && d.sigma.iter().all(|x| x.is_finite()) {
        let e = d.sigma.map(|s| s.ln());
        Some((d, e))
    } else {
        None
    }
}

/// Deviatoric part of a principal vector: v − (Σv/3)(1, 1, 1).
#[inline(always)]
pub(crate) fn deviator<T: Real>(v: &Vec3<T>) -> Vec3<T> {
    let m = v.sum() / T::lit(3.0);
    v - Vec3::repeat(m)
}

/// Recomposes U diag(exp e) Vᵀ.
#[inline(always)]
pub(crate) fn from_log<T: Real>(d: &Svd3<T>, e: &Vec3<T>) -> Mat3<T> {
    d.u * Mat3::from_diagonal(&e.map(|x| x.exp())) * d.v.transpose()
}

/// √(2/3).
#[inline(always)]
pub(crate) fn sqrt_two_thirds<T: Real>() -> T {
    T::lit((2.0f64 / 3.0).sqrt())
}

/// Yield stress σ_y, Pa (von Mises, Bargteil's P_Y).
pub const YIELD_STRESS: ParamSpec =
    ParamSpec::positive("yield_stress", "Pa", "yield stress σ_y (uniaxial)");
/// Linear isotropic hardening modulus, Pa (von Mises H, Bargteil's K).
pub const HARDENING: ParamSpec =
    ParamSpec::non_negative("hardening", "Pa", "linear isotropic hardening modulus (yield stress grows by it per unit equivalent plastic strain)")
        .with_default(0.0);

/// Description of one plastic model for `deform materials`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlasticInfo {
    /// Value of `plasticity` that selects it.
    pub name: &'static str,
    /// One-line summary.
    pub summary: &'static str,
    /// Literature source.
    pub source: &'static str,
    /// Its parameters.
    pub params: Vec<ParamSpec>,
}

/// Every plastic model, for listings.
pub fn infos() -> Vec<PlasticInfo> {
    vec![von_mises::info(), bargteil::info(), snow::info()]
}

/// Finishes a built-in's construction: reads `density` and `plasticity` (with the
/// chosen model's parameters) from what is left of the table, rejects leftovers, and
/// boxes the elastic law `elastic` (Lamé parameters μ, λ in Pa, used by the returns).
/// `own` lists the model-specific parameters already taken (for the error message).
pub fn compose<T: Real, E: Material<T> + 'static>(
    model: &str,
    elastic: E,
    mu: f64,
    _lambda: f64,
    p: Params,
    own: &[&str],
) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let mut accepted: Vec<&str> = vec!["youngs_modulus", "poisson_ratio", "mu", "lambda"];
    accepted.extend_from_slice(own);
    compose_own(model, elastic, mu, p, &accepted)
}

/// [`compose`] for a law that takes no elastic constants: `own` lists every parameter
/// already taken; `mu` is the law's reference shear modulus (Pa), used by the returns.
pub fn compose_own<T: Real, E: Material<T> + 'static>(
    model: &str,
    elastic: E,
    mu: f64,
    mut p: Params,
    own: &[&str],
) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let density = T::lit(p.take_spec(model, &DENSITY)?);
    let kind = p.take_text(PLASTICITY)?;
    let mut accepted: Vec<&str> = own.to_vec();
    accepted.push("density");
    accepted.push(PLASTICITY);
    let wrap = |plastic_specs: &[ParamSpec], p: Params, accepted: &mut Vec<&str>| {
        accepted.extend(plastic_specs.iter().map(|s| s.name));
        p.finish(model, accepted)
    };
    match kind.as_deref() {
        None => {
            wrap(&[], p, &mut accepted)?;
            Ok(Arc::new(Elastoplastic {
                elastic,
                plastic: NoPlasticity,
                density,
            }))
        }
        Some(von_mises::NAME) => {
            let plastic = von_mises::VonMises::<T>::from_params(model, mu, &mut p)?;
            wrap(&von_mises::info().params, p, &mut accepted)?;
            Ok(Arc::new(Elastoplastic {
                elastic,
                plastic,
                density,
            }))
        }
        Some(bargteil::NAME) => {
            let plastic = bargteil::Bargteil::<T>::from_params(model, &mut p)?;
            wrap(&bargteil::info().params, p, &mut accepted)?;
            Ok(Arc::new(Elastoplastic {
                elastic,
                plastic,
                density,
            }))
        }
        Some(snow::NAME) => {
            let plastic = snow::Snow::<T>::from_params(model, &mut p)?;
            wrap(&snow::info().params, p, &mut accepted)?;
            Ok(Arc::new(Elastoplastic {
                elastic,
                plastic,
                density,
            }))
        }
        Some(other) => Err(MaterialError::WrongType {
            param: PLASTICITY.into(),
            expected: format!(
                "one of \"{}\", \"{}\", \"{}\" (got \"{other}\")",
                von_mises::NAME,
                bargteil::NAME,
                snow::NAME
            ),
        }),
    }
}
