//! From a validated scene to a running solver: the material registry (built-ins and
//! the scene's plugins) and the solver the scene asks for.

use deform_core::material::MaterialRegistry;
use deform_core::solver::Solver;
use deform_scene::{Device, Scene, SolverKind};

use crate::CliError;

/// The built-in models, plus the scene's plugins (`plugin = "path"`, or a `model` found
/// on `DEFORM_PLUGIN_PATH`).
pub fn registry(scene: &Scene) -> Result<MaterialRegistry, CliError> {
    let mut registry = deform_materials::registry();
    scene.load_plugins(&mut registry).map_err(CliError::input)?;
    Ok(registry)
}

/// Builds the scene's solver (on the device `[simulation] device` names).
pub fn solver(scene: &Scene, registry: &MaterialRegistry) -> Result<Box<dyn Solver>, CliError> {
    if scene.simulation.device == Device::Gpu {
        return deform_mpm_gpu::scene::build(scene, registry)
            .map(|s| Box::new(s) as Box<dyn Solver>)
            .map_err(CliError::input);
    }
    match scene.simulation.solver {
        SolverKind::Mpm => deform_mpm::scene::build(scene, registry).map_err(CliError::input),
        SolverKind::Sph => deform_sph::scene::build(scene, registry)
            .map(|s| Box::new(s) as Box<dyn Solver>)
            .map_err(CliError::input),
    }
}
