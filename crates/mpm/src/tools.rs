//! Driving colliders from outside between steps (a robot controller): replace a
//! collider's description (motion, shape, contact, torque reference point), read its
//! state at the current time and its wrench of the last step.
//!
//! A step evaluates every collider at the step's end time t + dt, so a motion set
//! before a step is what the material sees during it.

use deform_core::collider::{Collider, ColliderError, ColliderState};
use deform_core::solver::Wrench;
use deform_core::Real;

use crate::error::MpmError;
use crate::solver::MpmSolver;

impl<T: Real> MpmSolver<T> {
    /// Replaces collider `index` (scene order) from the next step on, e.g. with a
    /// [`deform_core::collider::Motion::Constant`] anchored at the current time to
    /// command a velocity, or a new shape. Checked like the colliders given to `new`.
    pub fn set_collider(&mut self, index: usize, collider: Collider) -> Result<(), MpmError> {
        let n = self.colliders.len();
        let slot = self.colliders.get_mut(index).ok_or_else(|| {
            MpmError::Collider(ColliderError {
                name: format!("#{index}"),
                why: format!("no such collider (there are {n})"),
            })
        })?;
        collider.validate()?;
        *slot = collider;
        Ok(())
    }

    /// Collider `index` evaluated at the current time (pose, velocities, reference
    /// point in world coordinates, signed distance queries).
    pub fn collider_state(&self, index: usize) -> Option<ColliderState> {
        self.colliders.get(index).map(|c| c.state(self.time))
    }

    /// The wrench collider `index` exerted **on the material** during the last step:
    /// force (N) and torque (N m) about its reference point (at the step's end pose).
    /// The material's wrench on the tool is its negative.
    pub fn collider_wrench(&self, index: usize) -> Option<Wrench> {
        self.wrenches.get(index).copied()
    }
}
