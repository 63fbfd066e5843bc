//! The `[sph]` table of a scene: settings of the meshless total-Lagrangian SPH solver.
//!
//! Placeholder created by the scene loader; the SPH solver's owner fills in the keys.

/// Settings of the SPH solver (`[sph]` in a scene file). Unknown keys are errors.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphSection {}
