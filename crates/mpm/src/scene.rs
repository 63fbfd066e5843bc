//! From a validated scene ([`deform_scene::Scene`]) to an [`MpmSolver`]: the
//! glue that knows both vocabularies, so the solver never sees TOML and the scene
//! never sees solver types.
//!
//! * `[mpm]` and `[simulation]` → [`MpmParams`] (the CFL number goes into the solver,
//!   whose `stable_dt()` already includes it);
//! * each `[[material]]` → a law created by the registry in the scene's precision;
//! * each `[[body]]` → particles sampled on the cell-centred lattice
//!   ([`deform_scene::sampling`]) with uniform volume dx³ / (particles per cell) and a
//!   rigid initial motion v + ω × (x − reference point) (APIC gets C = [ω]×);
//! * each `[[collider]]` → a [`Collider`] whose local origin is the shape's reference
//!   point (box centre, sphere/cylinder centre, a half-space's `point`, a mesh's own
//!   origin placed at `position`; the mesh's distance field was sampled by the scene);
//! * each `[[probe]]` → a box [`Probe`].

use deform_core::collider::Shape;
use deform_core::material::{FactoryScalar, MaterialRegistry};
use deform_core::solver::Solver;
use deform_scene::sampling::sample_body;
use deform_scene::{
    self as scene, Precision, Scene, SceneError, Transfer as SceneTransfer, Wall as SceneWall,
};

use crate::{
    Body, Boundary, Collider, Kernel, MaterialGroup, MpmError, MpmParams, MpmSolver, Probe,
    ToolContact, Transfer, Volume, Wall,
};

/// Why a scene could not become an MPM solver.
#[derive(Debug, thiserror::Error)]
pub enum SceneBuildError {
    /// The scene is invalid (materials rejected by the registry, …).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The scene has no `[mpm]` table.
    #[error("{0}: the scene has no [mpm] table")]
    NotMpm(String),
    /// A collider or probe shape the MPM solver does not support.
    #[error("{origin}: {what}")]
    Unsupported {
        /// Scene file.
        origin: String,
        /// What.
        what: String,
    },
    /// The solver refused its input.
    #[error("{origin}: {error}")]
    Solver {
        /// Scene file.
        origin: String,
        /// The solver's error.
        error: MpmError,
    },
}

/// Solver parameters from the scene.
pub fn params(scene: &Scene) -> Result<MpmParams, SceneBuildError> {
    let m = scene
        .mpm
        .as_ref()
        .ok_or_else(|| SceneBuildError::NotMpm(scene.origin.clone()))?;
    let mut p = MpmParams::new(m.domain_min, m.domain_max, m.dx);
    p.kernel = match m.kernel {
        scene::Kernel::Quadratic => Kernel::Quadratic,
        scene::Kernel::Cubic => Kernel::Cubic,
    };
    p.transfer = match m.transfer {
        SceneTransfer::Apic => Transfer::Apic,
        SceneTransfer::Flip => Transfer::PicFlip,
    };
    p.flip_ratio = m.flip_ratio;
    p.wall = match m.wall {
        SceneWall::None => Wall::None,
        SceneWall::Sticky => Wall::Sticky,
        SceneWall::Slip => Wall::Slip,
        SceneWall::Separate => Wall::Separate,
    };
    p.wall_thickness = m.wall_thickness;
    p.particle_pushout = m.particle_pushout;
    p.tool_contact = match m.tool_contact {
        scene::ToolContact::Grid => ToolContact::Grid,
        scene::ToolContact::Particle => ToolContact::Particle,
    };
    p.gravity = scene.simulation.gravity;
    p.cfl = scene.simulation.cfl;
    // Threads: the caller's rayon pool (`install`) decides.
    p.threads = None;
    Ok(p)
}

fn boundary(b: scene::Boundary) -> Boundary {
    match b {
        scene::Boundary::Sticky => Boundary::Sticky,
        scene::Boundary::Slip => Boundary::Slip,
        scene::Boundary::Separate => Boundary::Separate,
    }
}

/// The collider of a scene's `[[collider]]`.
pub fn collider(c: &scene::ColliderSpec, origin: &str) -> Result<Collider, SceneBuildError> {
    let shape = match c.shape {
        scene::Shape::Box { min, max } => Shape::Box {
            half_extents: std::array::from_fn(|d| 0.5 * (max[d] - min[d])),
        },
        scene::Shape::Sphere { radius, .. } => Shape::Sphere { radius },
        scene::Shape::Cylinder {
            axis,
            radius,
            length,
            ..
        } => Shape::Cylinder {
            radius,
            half_height: 0.5 * length,
            axis,
        },
        scene::Shape::HalfSpace { normal, .. } => Shape::HalfSpace { normal },
        scene::Shape::Mesh { ref sdf, .. } => Shape::Mesh { sdf: sdf.clone() },
        scene::Shape::Torus { .. } => {
            return Err(SceneBuildError::Unsupported {
                origin: origin.into(),
                what: format!("collider `{}`: torus colliders are not supported", c.name),
            })
        }
    };
    let motion = c.motion();
    Ok(Collider {
        name: c.name.clone(),
        shape,
        motion,
        boundary: boundary(c.boundary),
        friction: c.friction,
        reference_point: [0.0; 3],
    })
}

/// Builds the solver in precision `T`.
pub fn build_typed<T: FactoryScalar>(
    scene: &Scene,
    registry: &MaterialRegistry,
) -> Result<MpmSolver<T>, SceneBuildError> {
    let params = params(scene)?;
    let materials = scene
        .materials
        .iter()
        .map(|m| {
            Ok(MaterialGroup {
                name: m.name.clone(),
                law: m.create::<T>(registry)?,
                density: m.density,
            })
        })
        .collect::<Result<Vec<_>, SceneError>>()?;
    let bodies = scene
        .bodies
        .iter()
        .map(|b| {
            let s = sample_body(b, params.domain_min, params.dx);
            let mut body = Body::new(b.material, s.positions, Volume::Uniform(s.volume))
                .with_velocity(b.velocity);
            if let Some(w) = b.angular_velocity {
                body.angular_velocity = w;
                body.center = Some(b.shape.reference_point());
            }
            body
        })
        .collect();
    let colliders = scene
        .colliders
        .iter()
        .map(|c| collider(c, &scene.origin))
        .collect::<Result<Vec<_>, _>>()?;
    let probes = scene
        .probes
        .iter()
        .map(|p| match p.region {
            scene::Shape::Box { min, max } => Ok(Probe {
                name: p.name.clone(),
                min,
                max,
            }),
            _ => Err(SceneBuildError::Unsupported {
                origin: scene.origin.clone(),
                what: format!("probe `{}`: only box regions are supported", p.name),
            }),
        })
        .collect::<Result<Vec<_>, _>>()?;
    MpmSolver::new(params, materials, bodies, colliders, probes).map_err(|error| {
        SceneBuildError::Solver {
            origin: scene.origin.clone(),
            error,
        }
    })
}

/// Builds the solver in the scene's precision, behind the [`Solver`] trait.
pub fn build(
    scene: &Scene,
    registry: &MaterialRegistry,
) -> Result<Box<dyn Solver>, SceneBuildError> {
    Ok(match scene.simulation.precision {
        Precision::F64 => Box::new(build_typed::<f64>(scene, registry)?),
        Precision::F32 => Box::new(build_typed::<f32>(scene, registry)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = include_str!("../../../scenes/bench_cube_small.toml");

    #[test]
    fn particle_pushout_can_be_switched_off() {
        let text = SCENE.replace("[mpm]\n", "[mpm]\nparticle_pushout = false\n");
        assert_ne!(text, SCENE);
        let scene = Scene::parse(&text, "pushout.toml").unwrap();
        let s = build_typed::<f64>(&scene, &deform_materials::registry()).unwrap();
        assert!(!s.params().particle_pushout);
        let bad = SCENE.replace("[mpm]\n", "[mpm]\nparticle_pushout = 1\n");
        let e = Scene::parse(&bad, "pushout.toml").unwrap_err().to_string();
        assert!(e.starts_with("pushout.toml:"), "{e}");
        assert!(e.contains("particle_pushout") || e.contains("bool"), "{e}");
    }

    #[test]
    fn tool_contact_is_chosen_by_the_scene() {
        let scene = Scene::parse(SCENE, "contact.toml").unwrap();
        let s = build_typed::<f64>(&scene, &deform_materials::registry()).unwrap();
        assert_eq!(s.params().tool_contact, ToolContact::Grid, "the default");
        let text = SCENE.replace("[mpm]\n", "[mpm]\ntool_contact = \"particle\"\n");
        let scene = Scene::parse(&text, "contact.toml").unwrap();
        let s = build_typed::<f64>(&scene, &deform_materials::registry()).unwrap();
        assert_eq!(s.params().tool_contact, ToolContact::Particle);
        let bad = SCENE.replace("[mpm]\n", "[mpm]\ntool_contact = \"nodes\"\n");
        let e = Scene::parse(&bad, "contact.toml").unwrap_err().to_string();
        assert!(e.starts_with("contact.toml:"), "{e}");
        assert!(e.contains("grid") && e.contains("particle"), "{e}");
    }

    #[test]
    fn bench_cube_scene_builds_the_bench_solver() {
        let scene = Scene::parse(SCENE, "bench_cube_small.toml").unwrap();
        let s = build_typed::<f64>(&scene, &deform_materials::registry()).unwrap();
        assert_eq!(s.particle_count(), 26usize.pow(3));
        let p = s.params();
        assert_eq!((p.dx, p.wall_nodes(), p.cells()), (1.0 / 64.0, 3, [64; 3]));
        assert_eq!(p.wall, Wall::Separate);
        assert!(p.particle_pushout, "the push-out is on by default");
        // Mass ρ (dx/2)³ per particle: the momentum per unit mass is the velocity.
        let d = s.diagnostics();
        let mass = 1000.0 * (1.0f64 / 128.0).powi(3) * 17576.0;
        assert!((d.momentum[1] / mass + 1.0).abs() < 1e-12);
        assert!((d.center_of_mass[1] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn collider_poses_follow_the_scene() {
        let c = scene::ColliderSpec {
            name: "plate".into(),
            shape: scene::Shape::Box {
                min: [0.0, 1.0, 0.0],
                max: [2.0, 1.25, 1.0],
            },
            motion: scene::Motion::Keyframes(vec![
                scene::Keyframe {
                    time: 0.0,
                    position: [1.0, 1.125, 0.5],
                    rotation: [0.0; 3],
                },
                scene::Keyframe {
                    time: 1.0,
                    position: [1.0, 0.875, 0.5],
                    rotation: [0.0, std::f64::consts::FRAC_PI_2, 0.0],
                },
            ]),
            boundary: scene::Boundary::Slip,
            friction: 0.3,
        };
        let k = collider(&c, "s").unwrap();
        assert_eq!(
            k.shape,
            Shape::Box {
                half_extents: [1.0, 0.125, 0.5]
            }
        );
        let st = k.state(0.5);
        assert!((st.pose.position.y - 1.0).abs() < 1e-12);
        // Half way: a quarter turn about y slerped to an eighth.
        let q = st.pose.orientation;
        let c = (std::f64::consts::PI / 8.0).cos();
        assert!((q.w - c).abs() < 1e-12 && (q.j - (1.0 - c * c).sqrt()).abs() < 1e-12);
    }
}
