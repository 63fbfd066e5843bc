//! Small cases built directly on the solver (no scene file), shared by the SPH tests and
//! `deform validate` (`crates/cli/src/validate/sph_analytic.rs`). They take the law as an
//! argument, so this crate still needs no built-in material.

use std::sync::Arc;

use deform_core::Material;

use crate::{BodySpec, Boundary, Centering, ParticleSet, Probe, Region};
use crate::{SphError, SphParams, SphSolver};

/// The 8-node bar of `docs/reference-cases.md`: a cube of side L = 1 cm with one particle
/// at each corner, density 100 kg/m³, the face x = 0 fixed, the probe `free_end` on the
/// face x = L, released from the uniform stretch diag(1 + `stretch`, 1, 1) (about the
/// origin). The reference case uses E = 100 Pa, ν = 0: a spring k = E A / L = 1 N/m
/// with free mass 4 ρ L³ / 8, ω = 141.42 rad/s, free-face force E A Δx / L.
pub fn eight_node_bar(
    material: Arc<dyn Material<f64>>,
    stretch: f64,
    params: SphParams,
) -> Result<SphSolver, SphError> {
    let l = 0.01;
    let body = BodySpec {
        particles: ParticleSet::lattice([0.0; 3], [l; 3], l, Centering::Node)?,
        material,
        material_name: "bar".into(),
        material_id: 0,
        density: 100.0,
        velocity: [0.0; 3],
        angular_velocity: None,
        initial_deformation: Some((
            [[1.0 + stretch, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [0.0; 3],
        )),
    };
    let boundary = Boundary {
        fixed: vec![Region::Box {
            min: [-1.0; 3],
            max: [0.0, 1.0, 1.0],
        }],
        probes: vec![Probe {
            name: "free_end".into(),
            region: Region::Box {
                min: [l, -1.0, -1.0],
                max: [1.0; 3],
            },
        }],
        ..Default::default()
    };
    SphSolver::new(vec![body], params, boundary)
}
