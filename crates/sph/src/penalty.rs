//! Penalty contact with the rigid colliders: a free particle at signed distance d < 0
//! from a collider feels the force −k d n (n the collider's outward normal) and stores
//! the energy ½ k d², so the implicit steps see the contact in the potential they
//! minimise. The explicit step adds the same forces to the external ones.

use deform_core::collider::Collider;
use deform_core::Vec3;

use crate::boundary::{Contact, Kinematic};
use crate::forces::Model;
use crate::params::SphParams;

/// One penetrating particle: (force on it, particle, energy, collider).
pub(crate) type PenaltyTerm = (Vec3<f64>, usize, f64, usize);

/// The colliders as penalty contact at one time.
pub(crate) struct PenaltyContact<'a> {
    /// The colliders (none act unless `active`).
    pub colliders: &'a [Collider],
    /// How each particle moves: only free particles are in contact.
    pub kin: &'a [Kinematic],
    /// The time of the colliders' state, s.
    pub time: f64,
    /// k, N/m.
    pub stiffness: f64,
    /// Whether the scene's contact is the penalty one.
    pub active: bool,
}

impl<'a> PenaltyContact<'a> {
    /// The colliders of a scene as penalty contact at `time` (inactive unless the
    /// scene's contact is the penalty one), with [`stiffness`].
    pub(crate) fn new(
        params: &SphParams,
        model: &Model,
        spacing: f64,
        colliders: &'a [Collider],
        kin: &'a [Kinematic],
        time: f64,
    ) -> Self {
        Self {
            colliders,
            kin,
            time,
            stiffness: stiffness(params, model, spacing),
            active: params.contact == Contact::Penalty,
        }
    }

    /// The terms of the particles at `x` that penetrate a collider (empty unless
    /// `active`).
    pub(crate) fn terms(&self, x: &[Vec3<f64>]) -> Vec<PenaltyTerm> {
        let mut out = Vec::new();
        if !self.active {
            return out;
        }
        let k = self.stiffness;
        for (c, col) in self.colliders.iter().enumerate() {
            let state = col.state(self.time);
            for (i, xi) in x.iter().enumerate() {
                if self.kin[i] != Kinematic::Free {
                    continue;
                }
                let (d, n) = state.signed_distance(xi);
                if d < 0.0 {
                    out.push((n * (-k * d), i, 0.5 * k * d * d, c));
                }
            }
        }
        out
    }
}

/// The penalty stiffness: the scene's, or 10 × the largest P-wave modulus × the
/// spacing, N/m.
pub(crate) fn stiffness(params: &SphParams, model: &Model, spacing: f64) -> f64 {
    if params.penalty_stiffness > 0.0 {
        return params.penalty_stiffness;
    }
    let m = model
        .groups
        .iter()
        .map(|g| g.material.p_wave_modulus())
        .fold(0.0, f64::max);
    10.0 * m * spacing
}
