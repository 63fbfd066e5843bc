//! Scene → MPM solver, for [`crate::Simulation::from_scene`]: the scene glue of
//! `deform_mpm::scene` (the same `deform run` uses), always in `f64` here (a scene's
//! `precision = "f32"` is ignored, so checkpoints and wrenches have one format).
//! Threads: the caller's rayon pool (`ThreadPool::install`) decides, as in `deform run`.

use deform_core::material::MaterialRegistry;
use deform_mpm::MpmSolver;
use deform_scene::Scene;

use crate::SimError;

pub use deform_mpm::scene::{collider, params};

/// Builds the `f64` MPM solver of a scene.
pub fn solver(scene: &Scene, registry: &MaterialRegistry) -> Result<MpmSolver<f64>, SimError> {
    Ok(deform_mpm::scene::build_typed::<f64>(scene, registry)?)
}
