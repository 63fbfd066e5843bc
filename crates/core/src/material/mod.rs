//! The constitutive-law interface.
//!
//! A [`Material`] is a hyperelastic strain-energy density Ψ(F) with its first
//! Piola–Kirchhoff stress P = ∂Ψ/∂F and the directional derivative dP(F)[dF], an
//! optional stress bound, an optional multiplicative plastic return, an optional
//! per-particle history for laws whose stress depends on the deformation path
//! ([`history`], e.g. an Abaqus UMAT with state variables), and a wave-speed estimate
//! for the CFL limit. Solvers consume materials only through this trait,
//! mostly through the *batched* methods, so a group of particles that share a material
//! costs one (possibly dynamic) call per batch, and the per-particle loop inside is
//! monomorphised for the concrete law.
//!
//! Conventions (`docs/conventions.md`): J = det F, C = FᵀF, P = ∂Ψ/∂F (nominal
//! stress), σ = J⁻¹ P Fᵀ, τ = P Fᵀ (Kirchhoff stress), SI units.
//!
//! Outside the valid domain (J ≤ 0) a law either gives a restoring force
//! ([`Material::invertible`] is `true`) or returns `+∞` energy and non-finite stress;
//! it never panics. Solvers check `invertible()` and stop with a clear error when a
//! non-invertible law meets J ≤ 0.

pub mod conformance;
mod error;
pub mod history;
pub mod invariants;
pub mod isotropic;
mod params;
mod registry;
mod via_f64;

pub use error::MaterialError;
pub use history::{HistoryLaw, Increment};
pub use params::{
    lame, lame_from_params, ParamSpec, ParamValue, Params, DENSITY, ELASTIC_SPECS, LAMBDA, MU,
    POISSON_RATIO, YOUNGS_MODULUS,
};
pub use registry::{
    Constructor, FactoryScalar, FnFactory, MaterialFactory, MaterialInfo, MaterialRegistry,
};
pub use via_f64::ViaF64;

use crate::math::{Mat3, Mat9, Real};

/// Per-particle plastic state carried by the solver beside the elastic deformation
/// gradient Fe (multiplicative plasticity F = Fe Fp; the solver stores Fe).
///
/// `#[repr(C)]` so it crosses the plugin ABI unchanged.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlasticState<T> {
    /// Accumulated equivalent plastic strain (hardening variable α), dimensionless.
    pub plastic_strain: T,
    /// det Fp, the plastic volume ratio (stays 1 for isochoric flow), dimensionless.
    pub volume_ratio: T,
}

impl<T: Real> Default for PlasticState<T> {
    fn default() -> Self {
        Self {
            plastic_strain: T::zero(),
            volume_ratio: T::one(),
        }
    }
}

/// A constitutive law: hyperelastic energy, its derivatives, and optional plasticity.
///
/// Implementors write the point-wise methods; the batched methods have loop defaults
/// that are monomorphised per implementor (a plugin host overrides them to make one
/// FFI call per batch). All slices of one call have equal length; implementations may
/// assume it (the defaults `debug_assert!` it).
pub trait Material<T: Real>: Send + Sync {
    /// Strain-energy density Ψ(F) per unit reference volume, J/m³ (Pa).
    fn energy_density(&self, f: &Mat3<T>) -> T;

    /// First Piola–Kirchhoff stress P = ∂Ψ/∂F, Pa.
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T>;

    /// Directional derivative of P: dP = (∂P/∂F) : dF, Pa.
    fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T>;

    /// The full tangent ∂P/∂F as a 9×9 matrix acting on column-major `vec(dF)`
    /// (entry `(3c + r)` of a vector is `dF[(r, c)]`). Default: nine directional
    /// derivatives.
    fn tangent(&self, f: &Mat3<T>) -> Mat9<T> {
        let mut k = Mat9::zeros();
        for col in 0..9 {
            let mut df = Mat3::zeros();
            df[(col % 3, col / 3)] = T::one();
            let dp = self.first_piola_differential(f, &df);
            for row in 0..9 {
                k[(row, col)] = dp[(row % 3, row / 3)];
            }
        }
        k
    }

    /// P-wave modulus M (λ + 2μ for an isotropic linear law) at rest, Pa. The solver's
    /// CFL limit uses the wave speed c = sqrt(M / ρ).
    fn p_wave_modulus(&self) -> T;

    /// Bound on the magnitude of the principal stresses, Pa, if the law clamps them.
    fn stress_bound(&self) -> Option<T> {
        None
    }

    /// Whether the law gives a finite restoring force for J ≤ 0 (inverted states).
    fn invertible(&self) -> bool {
        false
    }

    /// Whether `f` lies in the law's domain, where Ψ, P and dP[dF] are finite: det F > 0,
    /// or every F for an [`invertible`](Material::invertible) law (the default). A law
    /// with a limit of its own narrows it (Gent: Ī1 − 3 < Jm, where the chains lock).
    /// Outside it the law gives Ψ = +∞ with a non-finite P, and a solver stops the step.
    fn in_domain(&self, f: &Mat3<T>) -> bool {
        self.invertible() || f.determinant() > T::zero()
    }

    /// Whether the law has a plastic return. Solvers skip the plastic pass when false.
    fn has_plasticity(&self) -> bool {
        false
    }

    /// Plastic return map: from a trial elastic gradient Fe and the state, the projected
    /// Fe and new state, or `None` when the trial state is admissible (no flow).
    fn plastic_return(
        &self,
        _fe_trial: &Mat3<T>,
        _state: &PlasticState<T>,
    ) -> Option<(Mat3<T>, PlasticState<T>)> {
        None
    }

    /// Normalised yield function of the plastic model at (Fe, state), dimensionless:
    /// ≤ 0 when the state is admissible, > 0 outside the elastic domain (e.g.
    /// ‖dev τ‖ / (√(2/3) σ_y(α)) − 1 for von Mises). `None` for elastic laws. Used by
    /// the conformance checks and by diagnostics; solvers need not call it.
    fn yield_function(&self, _fe: &Mat3<T>, _state: &PlasticState<T>) -> Option<T> {
        None
    }

    /// The law's per-particle history, if its stress depends on the deformation path
    /// and not on F alone (an Abaqus UMAT with state variables; `history.rs` has the
    /// solver's contract). `None` (the default): a stress function of F, with the
    /// optional plastic return above.
    fn history(&self) -> Option<&dyn HistoryLaw<T>> {
        None
    }

    /// Mass density ρ of the material in the reference configuration, kg/m³, if the law
    /// was given one (the built-ins take a `density` parameter, default 1000 kg/m³).
    fn density(&self) -> Option<T> {
        None
    }

    /// The first evaluation failure since the last call, if the law can fail (a plugin
    /// whose call panicked or returned NaN: its outputs were set to NaN), and clears it.
    /// Built-in laws never fail and return `None`. Solvers and drivers call it after a
    /// non-finite result to report the cause.
    fn take_error(&self) -> Option<MaterialError> {
        None
    }

    /// Ψ for a batch.
    fn energy_density_batch(&self, f: &[Mat3<T>], out: &mut [T]) {
        debug_assert_eq!(f.len(), out.len());
        for (o, fi) in out.iter_mut().zip(f) {
            *o = self.energy_density(fi);
        }
    }

    /// P for a batch.
    fn first_piola_batch(&self, f: &[Mat3<T>], out: &mut [Mat3<T>]) {
        debug_assert_eq!(f.len(), out.len());
        for (o, fi) in out.iter_mut().zip(f) {
            *o = self.first_piola(fi);
        }
    }

    /// Kirchhoff stress τ = P Fᵀ for a batch, Pa (what MLS-MPM scatters). The default
    /// calls [`Material::first_piola_batch`] and multiplies by Fᵀ; laws with a cheaper
    /// closed form for τ override it.
    fn kirchhoff_batch(&self, f: &[Mat3<T>], out: &mut [Mat3<T>]) {
        debug_assert_eq!(f.len(), out.len());
        self.first_piola_batch(f, out);
        for (o, fi) in out.iter_mut().zip(f) {
            *o *= fi.transpose();
        }
    }

    /// τ ([`Material::kirchhoff_batch`]) and Ψ ([`Material::energy_density_batch`]) of
    /// the same batch in one call, for a solver that needs both of one state (MPM's
    /// series rows: the energy of the state the next step's stress comes from). Returns
    /// false, writing nothing, for a law without a fused evaluation (the default); a
    /// law that returns true writes bit for bit what the two separate calls write,
    /// whatever the batch boundaries, and does so for every batch (an empty one too,
    /// which is how a caller asks).
    fn kirchhoff_energy_batch(&self, f: &[Mat3<T>], tau: &mut [Mat3<T>], psi: &mut [T]) -> bool {
        let _ = (f, tau, psi);
        false
    }

    /// dP for a batch.
    fn first_piola_differential_batch(&self, f: &[Mat3<T>], df: &[Mat3<T>], out: &mut [Mat3<T>]) {
        debug_assert_eq!(f.len(), out.len());
        debug_assert_eq!(df.len(), out.len());
        for ((o, fi), dfi) in out.iter_mut().zip(f).zip(df) {
            *o = self.first_piola_differential(fi, dfi);
        }
    }

    /// Plastic return for a batch, in place; returns the number of particles that flowed.
    fn plastic_return_batch(&self, fe: &mut [Mat3<T>], state: &mut [PlasticState<T>]) -> usize {
        debug_assert_eq!(fe.len(), state.len());
        let mut flowed = 0;
        for (f, s) in fe.iter_mut().zip(state.iter_mut()) {
            if let Some((nf, ns)) = self.plastic_return(f, s) {
                *f = nf;
                *s = ns;
                flowed += 1;
            }
        }
        flowed
    }
}

/// The wave speed c = sqrt(M / ρ) of `material` at density `density` (kg/m³), m/s.
pub fn wave_speed<T: Real, M: Material<T> + ?Sized>(material: &M, density: T) -> T {
    (material.p_wave_modulus() / density).sqrt()
}
