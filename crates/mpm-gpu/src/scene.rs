//! From a validated scene to a [`GpuMpmSolver`]: the CPU solver's own scene glue
//! (`deform_mpm::scene`) builds and checks the particles, materials and colliders; this
//! file refuses, with the scene key, what has no GPU kernel, and moves the rest over.

use deform_core::material::{lame_from_params, MaterialRegistry};
use deform_materials::plastic::{snow, von_mises, PLASTICITY};
use deform_scene::{
    Kernel, MaterialSource, Precision, Scene, Shape as SceneShape, SolverKind, Transfer,
};

use crate::error::GpuError;
use crate::layout::{Footprint, MAX_COLLIDERS};
use crate::solver::{GpuElastic, GpuLaw, GpuMpmSolver, GpuPlastic, PLUGIN_CONSTANTS};

/// Built-in laws with a GPU kernel, by the names users type.
pub const GPU_LAWS: &[&str] = &["fixed-corotated", "neo-hookean", "stvk"];

fn elastic_of(model: &str) -> Option<GpuElastic> {
    [
        GpuElastic::FixedCorotated,
        GpuElastic::NeoHookean,
        GpuElastic::StVenantKirchhoff,
    ]
    .into_iter()
    .find(|e| e.name() == model)
}

fn unsupported(
    location: impl ToString,
    key: impl Into<String>,
    what: impl Into<String>,
) -> GpuError {
    GpuError::Unsupported {
        location: location.to_string(),
        key: key.into(),
        what: what.into(),
    }
}

/// The GPU kernel of each material, or the refusal naming the scene key, with the
/// models of the built-in registry (`deform_materials::registry`, which links the plugin
/// crates of the workspace). A `plugin = "path"` law is not loaded here: it passes, and
/// [`build`] checks it with the plugin loaded.
pub fn gpu_laws(scene: &Scene) -> Result<Vec<GpuLaw>, GpuError> {
    laws_in(scene, &deform_materials::registry(), true)
}

/// [`gpu_laws`] with the models of `registry` (where the scene's plugins are loaded).
/// A law that is not built in runs on the GPU when its model ships WGSL
/// (`MaterialFactory::gpu_wgsl`, plugin ABI 1.1).
pub fn gpu_laws_in(scene: &Scene, registry: &MaterialRegistry) -> Result<Vec<GpuLaw>, GpuError> {
    laws_in(scene, registry, false)
}

fn laws_in(
    scene: &Scene,
    registry: &MaterialRegistry,
    unloaded_plugins_pass: bool,
) -> Result<Vec<GpuLaw>, GpuError> {
    scene
        .materials
        .iter()
        .map(|m| {
            let model = m.model_name();
            let key = format!("material.{}.model", m.name);
            let builtin = match m.source {
                MaterialSource::Plugin { .. } => None,
                MaterialSource::Model(_) => elastic_of(&model),
            };
            let Some(elastic) = builtin else {
                let factory = registry.get(&model).ok();
                if factory.is_none()
                    && unloaded_plugins_pass
                    && matches!(m.source, MaterialSource::Plugin { .. })
                {
                    return Ok(GpuLaw {
                        elastic: GpuElastic::FixedCorotated,
                        plugin: None,
                        mu: 0.0,
                        lambda: 0.0,
                        plastic: GpuPlastic::None,
                    });
                }
                let wgsl = factory.and_then(|f| Some((f, f.gpu_wgsl()?)));
                let Some((factory, wgsl)) = wgsl else {
                    return Err(unsupported(
                        m.model_location(),
                        key,
                        format!(
                            "the law `{model}` has no GPU kernel (GPU laws: {}, and plugin laws whose plugin ships WGSL: docs/plugins.md, \"A GPU kernel\")",
                            GPU_LAWS.join(", ")
                        ),
                    ));
                };
                return plugin_law(m, &model, factory.info(), wgsl);
            };
            let mut p = m.params.clone();
            let bad = |e: deform_core::material::MaterialError| {
                unsupported(
                    m.table_location(),
                    format!("material.{}", m.name),
                    e.to_string(),
                )
            };
            let (mu, lambda) = lame_from_params(&model, &mut p).map_err(bad)?;
            p.take_spec(&model, &deform_core::material::DENSITY)
                .map_err(bad)?;
            let plastic_at = m
                .param_location(PLASTICITY)
                .unwrap_or(m.table_location())
                .clone();
            let plastic = match p.take_text(PLASTICITY).map_err(bad)?.as_deref() {
                None => GpuPlastic::None,
                Some(von_mises::NAME) => {
                    let v =
                        von_mises::VonMises::<f64>::from_params(&model, mu, &mut p).map_err(bad)?;
                    GpuPlastic::VonMises {
                        yield_stress: v.yield_stress,
                        hardening: v.hardening,
                    }
                }
                Some(snow::NAME) => {
                    let v = snow::Snow::<f64>::from_params(&model, &mut p).map_err(bad)?;
                    GpuPlastic::Snow {
                        critical_compression: v.critical_compression,
                        critical_stretch: v.critical_stretch,
                    }
                }
                Some(other) => {
                    return Err(unsupported(
                        plastic_at,
                        format!("material.{}.plasticity", m.name),
                        format!(
                        "the plastic return `{other}` has no GPU kernel (GPU returns: von-mises, snow)"
                    ),
                    ))
                }
            };
            if let Some((name, _)) = p.iter().next() {
                let at = m.param_location(name).unwrap_or(m.table_location());
                return Err(unsupported(
                    at,
                    format!("material.{}.{name}", m.name),
                    format!("`{name}` has no GPU kernel"),
                ));
            }
            Ok(GpuLaw {
                elastic,
                plugin: None,
                mu,
                lambda,
                plastic,
            })
        })
        .collect()
}

/// A plugin law with WGSL: its parameters in schema order (defaults filled, ranges
/// checked), at most [`PLUGIN_CONSTANTS`]; no other key (no plastic return on the GPU).
fn plugin_law(
    m: &deform_scene::MaterialSpec,
    model: &str,
    info: &deform_core::material::MaterialInfo,
    wgsl: &str,
) -> Result<GpuLaw, GpuError> {
    let bad = |e: deform_core::material::MaterialError| {
        unsupported(
            m.table_location(),
            format!("material.{}", m.name),
            e.to_string(),
        )
    };
    if info.params.len() > PLUGIN_CONSTANTS {
        return Err(unsupported(
            m.model_location(),
            format!("material.{}.model", m.name),
            format!(
                "the plugin law `{model}` has {} parameters; its WGSL gets at most {PLUGIN_CONSTANTS}",
                info.params.len()
            ),
        ));
    }
    let mut p = m.params.clone();
    let constants = info
        .params
        .iter()
        .map(|spec| p.take_spec(model, spec))
        .collect::<Result<Vec<f64>, _>>()
        .map_err(bad)?;
    p.take_spec(model, &deform_core::material::DENSITY)
        .map_err(bad)?;
    if let Some((name, _)) = p.iter().next() {
        let at = m.param_location(name).unwrap_or(m.table_location());
        return Err(unsupported(
            at,
            format!("material.{}.{name}", m.name),
            format!("`{name}` has no GPU kernel for the plugin law `{model}`"),
        ));
    }
    Ok(GpuLaw {
        elastic: GpuElastic::FixedCorotated,
        plugin: Some((wgsl.into(), constants)),
        mu: 0.0,
        lambda: 0.0,
        plastic: GpuPlastic::None,
    })
}

/// Everything in `scene` the GPU solver cannot run, as the first refusal (laws from
/// the built-in registry: [`gpu_laws`]).
pub fn check_scene(scene: &Scene) -> Result<Vec<GpuLaw>, GpuError> {
    check_scene_in(scene, None)
}

/// [`check_scene`], the laws from `registry` when given (plugin laws checked too).
pub fn check_scene_in(
    scene: &Scene,
    registry: Option<&MaterialRegistry>,
) -> Result<Vec<GpuLaw>, GpuError> {
    let file = &scene.origin;
    let sim = &scene.simulation;
    let at =
        |l: &Option<deform_scene::Location>| l.as_ref().map_or(file.clone(), |l| l.to_string());
    if sim.solver == SolverKind::Sph {
        return Err(unsupported(
            at(&sim.device_at),
            "simulation.solver",
            "SPH has no GPU backend (the GPU runs MPM scenes)",
        ));
    }
    if sim.precision == Precision::F64 && sim.precision_at.is_some() {
        return Err(unsupported(
            at(&sim.precision_at),
            "simulation.precision",
            "the GPU solver computes in f32; remove the key or set precision = \"f32\"",
        ));
    }
    let m = scene
        .mpm
        .as_ref()
        .ok_or_else(|| unsupported(file, "mpm", "the scene has no [mpm] table"))?;
    if m.kernel != Kernel::Quadratic {
        return Err(unsupported(
            file,
            "mpm.kernel",
            "only the quadratic kernel runs on the GPU",
        ));
    }
    if m.transfer != Transfer::Apic {
        return Err(unsupported(
            file,
            "mpm.transfer",
            "only APIC runs on the GPU",
        ));
    }
    if scene.colliders.len() > MAX_COLLIDERS {
        return Err(unsupported(
            file,
            "collider",
            format!(
                "{} colliders; the GPU solver takes at most {MAX_COLLIDERS}",
                scene.colliders.len()
            ),
        ));
    }
    for c in &scene.colliders {
        if matches!(c.shape, SceneShape::Mesh { .. }) {
            return Err(unsupported(
                file,
                format!("collider.{}.shape", c.name),
                "mesh colliders (signed distance fields) have no GPU kernel yet",
            ));
        }
    }
    if let Some(p) = scene.probes.first() {
        return Err(unsupported(
            file,
            format!("probe.{}", p.name),
            "probes have no GPU kernel yet",
        ));
    }
    match registry {
        Some(r) => gpu_laws_in(scene, r),
        None => gpu_laws(scene),
    }
}

/// Builds the GPU solver for `scene` (materials from `registry`).
pub fn build(scene: &Scene, registry: &MaterialRegistry) -> Result<GpuMpmSolver, GpuError> {
    let laws = check_scene_in(scene, Some(registry))?;
    let cpu = deform_mpm::scene::build_typed::<f32>(scene, registry)?;
    GpuMpmSolver::from_cpu(&cpu, &laws, &scene.origin)
}

/// The GPU buffers `scene` needs with `particles` particles.
pub fn footprint(scene: &Scene, particles: u64) -> Result<Footprint, GpuError> {
    let p = deform_mpm::scene::params(scene)?;
    let side = (p.cells().iter().copied().max().unwrap_or(1) + 3) as u64;
    Ok(Footprint {
        particles,
        nodes: side * side * side,
        colliders: scene.colliders.len() as u64,
        particle_contact: p.tool_contact == deform_mpm::ToolContact::Particle,
    })
}
