//! Scene → MPM solver, for [`crate::Simulation::from_scene`].
//!
//! This mirrors the scene → solver glue the scene files define (`docs/scenes.md`):
//! `[mpm]`/`[simulation]` → [`MpmParams`], each `[[material]]` → a law from the
//! registry, each `[[body]]` → particles on the cell-centred lattice
//! ([`deform_core::sampling`]) with uniform volume, each `[[collider]]` → a
//! [`Collider`] whose local origin is the shape's reference point, each box
//! `[[probe]]` → a [`Probe`]. The stepping API always computes in `f64` (a scene's
//! `precision = "f32"` is ignored here, so checkpoints and wrenches have one format).

use deform_core::collider::{Boundary, Collider, Keyframe, Motion, Pose, Shape};
use deform_core::material::MaterialRegistry;
use deform_core::sampling::sample_body;
use deform_core::scene::{self, Scene};
use deform_mpm::{
    Body, Kernel, MaterialGroup, MpmParams, MpmSolver, Probe, Transfer, Volume, Wall,
};
use nalgebra::{UnitQuaternion, Vector3};

use crate::SimError;

fn boundary(b: scene::Boundary) -> Boundary {
    match b {
        scene::Boundary::Sticky => Boundary::Sticky,
        scene::Boundary::Slip => Boundary::Slip,
        scene::Boundary::Separate => Boundary::Separate,
    }
}

/// Solver parameters of a scene.
pub fn params(scene: &Scene) -> Result<MpmParams, SimError> {
    let m = scene
        .mpm
        .as_ref()
        .ok_or_else(|| SimError::Unsupported(format!("{}: no [mpm] table", scene.origin)))?;
    let mut p = MpmParams::new(m.domain_min, m.domain_max, m.dx);
    p.kernel = match m.kernel {
        scene::Kernel::Quadratic => Kernel::Quadratic,
        scene::Kernel::Cubic => Kernel::Cubic,
    };
    p.transfer = match m.transfer {
        scene::Transfer::Apic => Transfer::Apic,
        scene::Transfer::Flip => Transfer::PicFlip,
    };
    p.flip_ratio = m.flip_ratio;
    p.wall = match m.wall {
        scene::Boundary::Sticky => Wall::Sticky,
        scene::Boundary::Slip => Wall::Slip,
        scene::Boundary::Separate => Wall::Separate,
    };
    p.wall_thickness = m.wall_thickness as f64 * m.dx;
    p.gravity = scene.simulation.gravity;
    p.cfl = scene.simulation.cfl;
    p.threads = scene.simulation.threads;
    Ok(p)
}

/// The collider of a `[[collider]]` entry.
pub fn collider(c: &scene::ColliderSpec, origin: &str) -> Result<Collider, SimError> {
    let reference = c.shape.reference_point();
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
        scene::Shape::Torus { .. } => {
            return Err(SimError::Unsupported(format!(
                "{origin}: collider `{}`: torus colliders are not supported",
                c.name
            )))
        }
    };
    let pose = Pose::at(reference);
    let motion = match &c.motion {
        scene::Motion::Static => Motion::Static { pose },
        scene::Motion::Kinematic {
            velocity,
            angular_velocity,
        } => Motion::Constant {
            pose,
            linear_velocity: *velocity,
            angular_velocity: *angular_velocity,
        },
        scene::Motion::Keyframes(k) => Motion::Keyframed {
            keyframes: k
                .iter()
                .map(|k| {
                    let q = UnitQuaternion::from_scaled_axis(Vector3::from(k.rotation));
                    Keyframe {
                        time: k.time,
                        position: k.position,
                        orientation: [q.w, q.i, q.j, q.k],
                    }
                })
                .collect(),
        },
    };
    Ok(Collider {
        name: c.name.clone(),
        shape,
        motion,
        boundary: boundary(c.boundary),
        friction: c.friction,
        reference_point: [0.0; 3],
    })
}

/// Builds the `f64` MPM solver of a scene.
pub fn solver(scene: &Scene, registry: &MaterialRegistry) -> Result<MpmSolver<f64>, SimError> {
    let params = params(scene)?;
    let mut materials = Vec::with_capacity(scene.materials.len());
    for m in &scene.materials {
        materials.push(MaterialGroup {
            name: m.name.clone(),
            law: m.create::<f64>(registry)?,
            density: m.density,
        });
    }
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
            _ => Err(SimError::Unsupported(format!(
                "{}: probe `{}`: only box regions are supported",
                scene.origin, p.name
            ))),
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(MpmSolver::new(
        params, materials, bodies, colliders, probes,
    )?)
}
