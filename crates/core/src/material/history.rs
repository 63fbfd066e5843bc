//! History-dependent stress updates: laws whose stress is not a function of the current
//! deformation gradient alone but of the path that led there (an Abaqus UMAT with state
//! variables, `deform_scene::plugin::umat`).
//!
//! Such a law is still a [`Material`](super::Material) (its point-wise methods give the
//! response *from its initial state*, which is what the CFL estimate and the conformance
//! checks see), and in addition returns a [`HistoryLaw`] from
//! [`Material::history`](super::Material::history). A solver that supports it then
//! keeps, for every particle of the material, a row of [`HistoryLaw::len`] scalars (the
//! law owns its layout; it typically holds the stress and energy at the end of the last
//! increment and the routine's state variables), with these rules:
//!
//! * the solver stores the **total** deformation gradient F of the particle (there is no
//!   plastic return: the law does its own), and the row moves with the particle;
//! * at construction it calls [`HistoryLaw::init`] with the particle's initial F₀;
//! * the stress of the particle is [`HistoryLaw::kirchhoff_batch`] of (F, row), its
//!   energy [`HistoryLaw::energy_density_batch`]: both read the row, neither changes it;
//! * once per step, after F has been advanced from F_n to F_{n+1}, it calls
//!   [`HistoryLaw::advance_batch`] with F_{n+1}, the rows (the state at t_n on entry, at
//!   t_{n+1} on exit), the step's [`Increment`] and the particles' ids;
//! * a failing update writes NaN into the particle's row and records the error for
//!   [`Material::take_error`](super::Material::take_error), so the step stops with it;
//! * the rows are part of the solver's checkpoints.

use crate::math::{Mat3, Real};

/// The time increment a [`HistoryLaw::advance_batch`] call covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Increment {
    /// Time at the start of the increment, s.
    pub time: f64,
    /// Length of the increment, s (> 0).
    pub dt: f64,
    /// 1-based number of the increment (the solver's step count after it).
    pub number: u64,
}

/// The per-particle history of a law (see the module docs for the solver's contract).
///
/// All batch slices of one call describe the same particles: `f.len()` particles,
/// `h.len() == f.len() * self.len()` (rows back to back), `ids.len() == f.len()`.
pub trait HistoryLaw<T: Real>: Send + Sync {
    /// Scalars per particle row (> 0).
    fn len(&self) -> usize;

    /// Whether rows are empty (never, for a law that has a history).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes the initial row of a particle whose initial deformation gradient is `f`
    /// and whose id is `id`.
    fn init(&self, f: &Mat3<T>, id: u32, h: &mut [T]);

    /// Advances the rows `h` (state at the start of `inc` on entry) to the end of the
    /// increment, at which the particles' deformation gradients are `f`.
    fn advance_batch(&self, f: &[Mat3<T>], h: &mut [T], ids: &[u32], inc: &Increment);

    /// Kirchhoff stress τ = J σ of each particle from its deformation gradient and row,
    /// Pa.
    fn kirchhoff_batch(&self, f: &[Mat3<T>], h: &[T], out: &mut [Mat3<T>]);

    /// Stored energy density per unit reference volume of each particle, J/m³.
    fn energy_density_batch(&self, f: &[Mat3<T>], h: &[T], out: &mut [T]);

    /// The state variables inside a row (the part a user asked for, e.g. a UMAT's
    /// STATEV), for tests and output.
    fn state_variables<'a>(&self, h: &'a [T]) -> &'a [T];

    /// Whether a body of this law may come apart for a physical reason (plastic flow,
    /// damage, whatever a user's state variables model): the numerical-fracture watch of
    /// `deform run` looks only at bodies that cannot. Default `true`, since a UMAT's state
    /// may be damage.
    fn may_part(&self) -> bool {
        true
    }

    /// The equivalent plastic strain in a row, if the law knows which scalar it is
    /// (frames write it as `plastic_strain`). Default `None`.
    fn plastic_strain(&self, _h: &[T]) -> Option<T> {
        None
    }
}
