//! Solver knobs ([`MpmParams`]) and the initial description of what is simulated
//! ([`MaterialGroup`], [`Body`], [`Probe`]).

use std::sync::Arc;

use deform_core::Material;

/// Interpolation kernel between particles and grid nodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Kernel {
    /// Quadratic B-spline: 3 nodes per axis (27 in 3D), APIC inertia D = dx²/4.
    #[default]
    Quadratic,
    /// Cubic B-spline: 4 nodes per axis (64 in 3D), APIC inertia D = dx²/3.
    Cubic,
}

/// Particle ↔ grid velocity transfer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Transfer {
    /// Affine particle-in-cell (Jiang et al. 2015): conserves linear and angular momentum.
    #[default]
    Apic,
    /// PIC/FLIP blend: v_p ← (1 − r) v_PIC + r (v_p + Δv_grid), r = `flip_ratio`.
    PicFlip,
}

/// Boundary condition of the domain walls (grid nodes within `wall_thickness` of a
/// domain face).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wall {
    /// No walls: material may reach the domain boundary (and then stops the run with
    /// `StepError::LeftDomain`).
    None,
    /// Wall nodes have zero velocity.
    Sticky,
    /// The velocity component normal to the wall is removed.
    Slip,
    /// The normal component is removed only when it points into the wall (the
    /// `docs/reference-cases.md` rule).
    #[default]
    Separate,
}

/// How the colliders act on the material.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ToolContact {
    /// Every grid node inside a collider gets its velocity projected (`grid_update.rs`),
    /// plus the push-out of particles from moving colliders (`pushout.rs`).
    #[default]
    Grid,
    /// Contact per particle: a normal impulse for every particle inside a collider and
    /// Coulomb friction bounded by μ times that impulse (`particle_contact.rs`); grid
    /// nodes do not see the colliders.
    Particle,
}

/// Solver parameters. All lengths in m, times in s.
#[derive(Clone, Debug, PartialEq)]
pub struct MpmParams {
    /// Lower corner of the domain; grid node (i, j, k) sits at `domain_min + (i, j, k)·dx`, m.
    pub domain_min: [f64; 3],
    /// Upper corner of the domain, m. Particles must stay inside [domain_min, domain_max].
    pub domain_max: [f64; 3],
    /// Grid spacing, m.
    pub dx: f64,
    /// Interpolation kernel. Default quadratic.
    pub kernel: Kernel,
    /// Transfer scheme. Default APIC.
    pub transfer: Transfer,
    /// FLIP fraction r ∈ [0, 1] for [`Transfer::PicFlip`] (0 = PIC, 1 = FLIP). Default 0.95.
    pub flip_ratio: f64,
    /// Gravitational acceleration, m/s². Default (0, −9.81, 0).
    pub gravity: [f64; 3],
    /// CFL number c in dt ≤ c dx / (c_wave + |v|max). Default 0.5.
    pub cfl: f64,
    /// Domain wall condition. Default `Separate`.
    pub wall: Wall,
    /// Wall thickness, m: along axis d, nodes with index I_d < t or I_d > n_d − t are wall
    /// nodes, where t = round(wall_thickness / dx) and n_d = round((max_d − min_d)/dx)
    /// ([`MpmParams::wall_nodes`], [`MpmParams::cells`]). Default 3 dx, which is the
    /// `docs/reference-cases.md` rule on its 64-node grid.
    pub wall_thickness: f64,
    /// Coulomb friction coefficient of the walls (≥ 0). Default 0.
    pub wall_friction: f64,
    /// Worker threads: `None` uses rayon's global pool, `Some(n)` a private pool of n
    /// threads. Results are bit-identical for any thread count.
    pub threads: Option<usize>,
    /// Particles are physically re-ordered by grid block every this many steps (≥ 1).
    /// Default 8. (They are binned by block every step regardless.)
    pub sort_every: usize,
    /// After G2P, move particles that ended inside a *moving* collider (motion not
    /// static) back to its surface and project their velocity (`pushout.rs`); the
    /// impulse goes into that collider's wrench. Default true. Static colliders keep
    /// the grid condition only.
    pub particle_pushout: bool,
    /// How colliders act: on grid nodes (default) or per particle with a friction
    /// cone ([`ToolContact`]). With `Particle` the push-out acts only on particles more
    /// than dx / 4 inside a moving collider (a safety net).
    pub tool_contact: ToolContact,
}

impl MpmParams {
    /// Defaults for a domain and spacing: quadratic APIC, gravity −9.81 ŷ, CFL 0.5,
    /// separate walls 3 dx thick without friction, global thread pool.
    pub fn new(domain_min: [f64; 3], domain_max: [f64; 3], dx: f64) -> Self {
        Self {
            domain_min,
            domain_max,
            dx,
            kernel: Kernel::Quadratic,
            transfer: Transfer::Apic,
            flip_ratio: 0.95,
            gravity: [0.0, -9.81, 0.0],
            cfl: 0.5,
            wall: Wall::Separate,
            wall_thickness: 3.0 * dx,
            wall_friction: 0.0,
            threads: None,
            sort_every: 8,
            particle_pushout: true,
            tool_contact: ToolContact::Grid,
        }
    }

    /// Wall thickness in nodes, t = round(wall_thickness / dx).
    pub fn wall_nodes(&self) -> i32 {
        (self.wall_thickness / self.dx).round() as i32
    }

    /// Number of grid cells per axis, n_d = round((max_d − min_d) / dx).
    pub fn cells(&self) -> [i32; 3] {
        std::array::from_fn(|d| {
            ((self.domain_max[d] - self.domain_min[d]) / self.dx).round() as i32
        })
    }
}

/// A constitutive law and its density, shared by the particles that use it.
#[derive(Clone)]
pub struct MaterialGroup<T> {
    /// Name (used in error messages).
    pub name: String,
    /// The law (built-in or plugin); called once per batch of particles.
    pub law: Arc<dyn Material<T>>,
    /// Reference density ρ, kg/m³.
    pub density: f64,
}

impl<T> std::fmt::Debug for MaterialGroup<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MaterialGroup")
            .field("name", &self.name)
            .field("density", &self.density)
            .finish_non_exhaustive()
    }
}

/// How the initial particle volumes V⁰ of a body are obtained.
#[derive(Clone, Debug, PartialEq)]
pub enum Volume {
    /// Every particle has this volume, m³ (cell volume / particles per cell for a
    /// regular sampling).
    Uniform(f64),
    /// One volume per particle, m³.
    PerParticle(Vec<f64>),
    /// From the grid number density at t = 0 (for point sets of uneven density,
    /// `docs/mpm.md`): with unit trial masses,
    /// ρ̃_p = Σ_i m_i w_ip / dx³ and V⁰_p = 1 / ρ̃_p; the mass is then ρ V⁰_p.
    FromGridDensity,
}

/// A set of particles of one material with a common initial motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Index into the solver's material list.
    pub material: usize,
    /// Particle positions, m.
    pub positions: Vec<[f64; 3]>,
    /// Initial volumes.
    pub volume: Volume,
    /// Initial velocity of the centre, m/s.
    pub velocity: [f64; 3],
    /// Initial angular velocity about `center`, rad/s (rigid rotation; APIC gets the
    /// matching affine field C = [ω]×).
    pub angular_velocity: [f64; 3],
    /// Centre of the rotation, m. `None`: the centroid of the positions.
    pub center: Option<[f64; 3]>,
    /// Initial deformation gradient F (row-major), e.g. a pre-strain. Default identity.
    pub deformation_gradient: [[f64; 3]; 3],
}

impl Body {
    /// Particles of `material` at `positions` with uniform volume, at rest, F = I.
    pub fn new(material: usize, positions: Vec<[f64; 3]>, volume: Volume) -> Self {
        Self {
            material,
            positions,
            volume,
            velocity: [0.0; 3],
            angular_velocity: [0.0; 3],
            center: None,
            deformation_gradient: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        }
    }

    /// Sets the initial velocity (builder style), m/s.
    pub fn with_velocity(mut self, v: [f64; 3]) -> Self {
        self.velocity = v;
        self
    }
}

/// A named box region; the particles inside it at t = 0 report their mean position,
/// mean velocity and the total force on them after every step.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// Name (output columns `<name>_x` …).
    pub name: String,
    /// Lower corner, m.
    pub min: [f64; 3],
    /// Upper corner, m.
    pub max: [f64; 3],
}
