//! The `[sph]` table of a scene: settings of the meshless total-Lagrangian SPH solver
//! (`crates/sph`, documented in `docs/sph.md`). Unknown keys are errors; every key is
//! optional except `spacing` when a body is sampled on a lattice. Values are checked
//! again (ranges) when the solver is built from the scene.
//!
//! ```toml
//! [sph]
//! integrator = "newmark"          # symplectic-euler (default) | backward-euler | newmark | linearised
//! kernel = "cubic-spline"         # cubic-spline (default) | cosine
//! spacing = 0.01                  # lattice spacing of the bodies, m
//! centering = "node"              # node (default; a 2×2×2 set sits on cube corners) | cell
//! neighbour_rule = "fixed-radius" # fixed-radius (default) | report (τ = 4.5 × closest, h = 1.01 × farthest)
//! support = 2.0                   # fixed-radius support, in spacings (default 2)
//! hourglass = 0.1                 # zero-energy-mode weight α (default 0.1; 0 = off)
//! damping = 0.0                   # mass-proportional damping, 1/s
//! newton_tolerance = 1e-6         # relative residual of Newton
//! reuse_factorisation = false     # modified Newton: keep the Cholesky factor while it contracts
//! initial_deformation = [[1.002, 0, 0], [0, 1, 0], [0, 0, 1]]
//! [[sph.fixed]]
//! min = [-1, -1, -1]
//! max = [0, 1, 1]
//! [[sph.load]]
//! min = [0.99, -1, -1]
//! max = [2, 1, 1]
//! force = [0.2, 0, 0]
//! release_time = 1.0
//! ```

/// An axis-aligned box `min ≤ X ≤ max` (m) of the rest configuration, or a ball
/// (`center`, `radius`, m) when those are given instead.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphRegion {
    /// Lower corner, m.
    pub min: Option<[f64; 3]>,
    /// Upper corner, m.
    pub max: Option<[f64; 3]>,
    /// Ball centre, m.
    pub center: Option<[f64; 3]>,
    /// Ball radius, m.
    pub radius: Option<f64>,
}

/// `[[sph.prescribed]]`: a region moving with a constant velocity between two times.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphPrescribed {
    /// The region.
    #[serde(flatten)]
    pub region: SphRegion,
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Start time, s (default 0).
    pub start: Option<f64>,
    /// Stop time, s (default never); held in place afterwards.
    pub stop: Option<f64>,
}

/// `[[sph.load]]`: a total force on a region, removed at `release_time`.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphLoad {
    /// The region.
    #[serde(flatten)]
    pub region: SphRegion,
    /// Total force, N, shared by volume.
    pub force: [f64; 3],
    /// Removal time, s (default never).
    pub release_time: Option<f64>,
}

/// `[[sph.points]]`: a body's particles read from a file instead of a lattice.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphPoints {
    /// 1-based index of the `[[body]]` the points replace.
    pub body: usize,
    /// CSV (`x,y,z`) or ASCII PLY file, relative to the scene file.
    pub file: String,
    /// Total rest volume, m³ (default: each point's closest distance cubed).
    pub volume: Option<f64>,
}

/// `velocity_profile`: v_component += amplitude (X_axis / length)^power for non-fixed
/// particles (the bending test of the clamped bar).
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphVelocityProfile {
    /// `x`, `y` or `z`: the velocity component set.
    pub component: String,
    /// `x`, `y` or `z`: the coordinate it depends on.
    pub axis: String,
    /// Amplitude, m/s.
    pub amplitude: f64,
    /// Length scale, m.
    pub length: f64,
    /// Exponent (default 2).
    pub power: Option<f64>,
}

/// Settings of the SPH solver (`[sph]` in a scene file). Unknown keys are errors.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphSection {
    /// `symplectic-euler` (alias `explicit`, default), `backward-euler`, `newmark`,
    /// `linearised` (the report's eq. 12: one Newton solve per step).
    pub integrator: Option<String>,
    /// `cubic-spline` (default) or `cosine` (the report's kernel).
    pub kernel: Option<String>,
    /// Lattice spacing of the bodies, m.
    pub spacing: Option<f64>,
    /// Lattice spacing per axis, m (instead of `spacing`; e.g. the report's 40 × 10 × 10 bar).
    pub spacing_per_axis: Option<[f64; 3]>,
    /// `node` (default) or `cell`.
    pub centering: Option<String>,
    /// `fixed-radius` (default) or `report`.
    pub neighbour_rule: Option<String>,
    /// Fixed-radius support in spacings (median closest distance), default 2.
    pub support: Option<f64>,
    /// Fixed-radius support in m (instead of `support`).
    pub support_radius: Option<f64>,
    /// Report rule: τ = factor × closest distance (default 4.5).
    pub report_factor: Option<f64>,
    /// Report rule: h = h_factor × farthest neighbour (default 1.01).
    pub report_h_factor: Option<f64>,
    /// Hourglass (zero-energy-mode) weight α ≥ 0, default 0.1.
    pub hourglass: Option<f64>,
    /// Mass-proportional damping coefficient, 1/s (default 0).
    pub damping: Option<f64>,
    /// `projection` (default) or `penalty` contact with the colliders.
    pub contact: Option<String>,
    /// Penalty stiffness, N/m (default 10 × P-wave modulus × spacing).
    pub penalty_stiffness: Option<f64>,
    /// Newton relative residual tolerance (default 1e−6).
    pub newton_tolerance: Option<f64>,
    /// Most Newton iterations per step (default 25).
    pub newton_max_iterations: Option<usize>,
    /// Whether a step without Newton convergence is an error (default false).
    pub newton_strict: Option<bool>,
    /// `auto` (default), `cholesky` or `cg`.
    pub linear_solver: Option<String>,
    /// CG relative tolerance (default 1e−8).
    pub cg_tolerance: Option<f64>,
    /// Backtracking line search (default true).
    pub line_search: Option<bool>,
    /// Reuse the Cholesky factor across Newton iterations and steps, refreshing it when
    /// convergence slows (modified Newton; default false).
    pub reuse_factorisation: Option<bool>,
    /// Initial uniform deformation F0 of every body (rows), applied about
    /// `initial_deformation_anchor` to every non-fixed particle.
    pub initial_deformation: Option<[[f64; 3]; 3]>,
    /// Anchor of F0, m (default origin).
    pub initial_deformation_anchor: Option<[f64; 3]>,
    /// Initial velocity profile (added to the bodies' velocities).
    pub velocity_profile: Option<SphVelocityProfile>,
    /// Fixed regions.
    #[serde(default)]
    pub fixed: Vec<SphRegion>,
    /// Regions with prescribed motion.
    #[serde(default)]
    pub prescribed: Vec<SphPrescribed>,
    /// Loads.
    #[serde(default)]
    pub load: Vec<SphLoad>,
    /// Point files replacing the lattice of a body.
    #[serde(default)]
    pub points: Vec<SphPoints>,
}
