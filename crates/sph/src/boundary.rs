//! Boundary conditions and observers by region of the rest configuration: fixed
//! particles, prescribed motion, loads with a release time, probes, and the contact mode
//! of the shared rigid colliders ([`deform_core::collider`]).

use deform_core::Vec3;

/// A set of particles chosen by their rest positions.
#[derive(Clone, Debug, PartialEq)]
pub enum Region {
    /// Every particle.
    All,
    /// Particles with min ≤ X ≤ max componentwise (m; a tolerance of 1e−9 × max(1, |bound|)
    /// keeps lattice points that sit on a face).
    Box {
        /// Lower corner, m.
        min: [f64; 3],
        /// Upper corner, m.
        max: [f64; 3],
    },
    /// Particles inside a scene shape (rest positions).
    Shape(deform_scene::Shape),
    /// Particles within `radius` (m) of `center` (m).
    Sphere {
        /// Centre, m.
        center: [f64; 3],
        /// Radius, m.
        radius: f64,
    },
}

impl Region {
    /// Whether rest position `x` is inside.
    pub fn contains(&self, x: &Vec3<f64>) -> bool {
        match self {
            Region::All => true,
            Region::Box { min, max } => (0..3).all(|d| {
                let tol = |b: f64| 1e-9 * b.abs().max(1.0);
                x[d] >= min[d] - tol(min[d]) && x[d] <= max[d] + tol(max[d])
            }),
            Region::Shape(s) => s.contains([x.x, x.y, x.z]),
            Region::Sphere { center, radius } => {
                (x - Vec3::new(center[0], center[1], center[2])).norm() <= radius * (1.0 + 1e-9)
            }
        }
    }

    /// Indices of the rest positions inside.
    pub fn select(&self, x0: &[Vec3<f64>]) -> Vec<usize> {
        (0..x0.len()).filter(|&i| self.contains(&x0[i])).collect()
    }
}

/// Prescribed motion of a region: its particles move with `velocity` (m/s) from `start`
/// to `stop` (s) and are held in place otherwise (a kinematic region).
#[derive(Clone, Debug, PartialEq)]
pub struct Prescribed {
    /// The region.
    pub region: Region,
    /// Velocity while moving, m/s.
    pub velocity: [f64; 3],
    /// Start time, s.
    pub start: f64,
    /// Stop time, s.
    pub stop: f64,
}

/// A total force on a region, shared among its particles in proportion to their volume,
/// applied until `release_time` (s) and zero afterwards.
#[derive(Clone, Debug, PartialEq)]
pub struct Load {
    /// The region.
    pub region: Region,
    /// Total force, N.
    pub force: [f64; 3],
    /// Time at which the load is removed, s (∞: never).
    pub release_time: f64,
}

/// A named region whose mean position, velocity and total force are reported.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// Name (as the scene gives it).
    pub name: String,
    /// The region.
    pub region: Region,
}

/// How a collider acts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Contact {
    /// Penetrating particles are put back on the surface and their normal velocity
    /// relative to the collider removed (explicit integration).
    #[default]
    Projection,
    /// A stiff normal spring (energy ½ k φ², φ < 0 the signed distance) pushes
    /// penetrating particles out; it is part of the incremental potential of implicit
    /// steps (and an external force in explicit ones).
    Penalty,
}

/// How a particle moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kinematic {
    Free,
    Fixed,
    Prescribed(u32),
}
