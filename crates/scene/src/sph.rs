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
//! gradient = "linear"             # linear (default) | quadratic (second-order MLS; support 2.5)
//! quadrature = "volume"           # volume (default) | corrected (exact for quadratic energy densities)
//! neighbour_rule = "fixed-radius" # fixed-radius (default) | adaptive (τ = 4.5 × closest, h = 1.01 × farthest)
//! support = 2.0                   # fixed-radius support, in spacings (default 2)
//! hourglass = 0.1                 # zero-energy-mode weight α (default 0.1; 0 = off)
//! damping = 0.0                   # mass-proportional damping, 1/s
//! newton_tolerance = 1e-6         # relative residual of Newton
//! reuse_factorisation = false     # modified Newton: keep the Cholesky factor while it contracts
//! nonlinear_solver = "newton"     # newton (default) | quasi-newton (L-BFGS, prefactorised Laplacian)
//! lbfgs_history = 8               # L-BFGS pairs of the quasi-Newton solver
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

use std::collections::BTreeMap;
use std::ops::Range;

use toml::Spanned;

use super::error::Location;

/// `neighbour_rule` of the rule that sizes each particle's neighbourhood from its closest
/// and farthest neighbours (`docs/sph.md`).
pub const ADAPTIVE: &str = "adaptive";
/// The old spelling of [`ADAPTIVE`] (the rule came from the technical report deform
/// started from), still accepted; so are the keys `report_factor` and `report_h_factor`
/// for `adaptive_factor` and `adaptive_h_factor`.
pub const OLD_ADAPTIVE: &str = "report";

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
/// Deserialised through [`RawSphSection`] so that every key keeps its place in the file
/// ([`SphSection::location`]).
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(from = "RawSphSection")]
pub struct SphSection {
    /// `symplectic-euler` (alias `explicit`, default), `backward-euler`, `newmark`,
    /// `linearised` (backward Euler with one Newton solve per step).
    pub integrator: Option<String>,
    /// `cubic-spline` (default) or `cosine`.
    pub kernel: Option<String>,
    /// Lattice spacing of the bodies, m.
    pub spacing: Option<f64>,
    /// Lattice spacing per axis, m (instead of `spacing`; e.g. the 40 × 10 × 10 particles of
    /// the 5 m bar).
    pub spacing_per_axis: Option<[f64; 3]>,
    /// `node` (default) or `cell`.
    pub centering: Option<String>,
    /// `node` or `cell` per axis (instead of `centering`; e.g. node-centred along a
    /// clamped beam so a layer lies on the clamped face, cell-centred across).
    pub centering_per_axis: Option<[String; 3]>,
    /// `linear` (Bonet–Lok, default) or `quadratic` (second-order MLS gradient; use a
    /// support of 2.5 spacings).
    pub gradient: Option<String>,
    /// `volume` (default: the energy is Σ V Ψ with the lattice volumes) or `corrected`
    /// (face-corrected lattice quadrature, exact for quadratic energy densities).
    pub quadrature: Option<String>,
    /// Whether fixed particles carry elastic energy (default true).
    pub fixed_energy: Option<bool>,
    /// `fixed-radius` (default) or `adaptive` (per particle, from its closest and farthest
    /// neighbours). The old spelling `report` is read as `adaptive`.
    pub neighbour_rule: Option<String>,
    /// Fixed-radius support in spacings (median closest distance), default 2.
    pub support: Option<f64>,
    /// Fixed-radius support in m (instead of `support`).
    pub support_radius: Option<f64>,
    /// Adaptive rule: neighbours within τ = factor × closest distance (default 4.5).
    /// Key `adaptive_factor`, old spelling `report_factor`.
    pub adaptive_factor: Option<f64>,
    /// Adaptive rule: h = h_factor × farthest neighbour (default 1.01). Key
    /// `adaptive_h_factor`, old spelling `report_h_factor`.
    pub adaptive_h_factor: Option<f64>,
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
    /// How the implicit step is minimised: `newton` or `quasi-newton`.
    pub nonlinear_solver: Option<String>,
    /// L-BFGS pairs kept by the quasi-Newton solver.
    pub lbfgs_history: Option<usize>,
    /// Initial uniform deformation F0 of every body (rows), applied about
    /// `initial_deformation_anchor` to every non-fixed particle.
    pub initial_deformation: Option<[[f64; 3]; 3]>,
    /// Anchor of F0, m (default origin).
    pub initial_deformation_anchor: Option<[f64; 3]>,
    /// Initial velocity profile (added to the bodies' velocities).
    pub velocity_profile: Option<SphVelocityProfile>,
    /// Fixed regions.
    pub fixed: Vec<SphRegion>,
    /// Regions with prescribed motion.
    pub prescribed: Vec<SphPrescribed>,
    /// Loads.
    pub load: Vec<SphLoad>,
    /// Point files replacing the lattice of a body.
    pub points: Vec<SphPoints>,
    /// Byte span of each key's value in the scene text (`fixed.1`, `points.2`, … for the
    /// entries of the arrays of tables, 1-based), set by the parser.
    pub spans: BTreeMap<String, Range<usize>>,
    /// `file:line:column` of each key's value (same keys as `spans`; `""` is the
    /// `[sph]` table itself), set by [`SphSection::locate`].
    pub locations: BTreeMap<String, Location>,
}

/// The `[sph]` table as read, each value with its byte span (private to the parser).
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[doc(hidden)]
pub struct RawSphSection {
    integrator: Option<Spanned<String>>,
    kernel: Option<Spanned<String>>,
    spacing: Option<Spanned<f64>>,
    spacing_per_axis: Option<Spanned<[f64; 3]>>,
    centering: Option<Spanned<String>>,
    centering_per_axis: Option<Spanned<[String; 3]>>,
    gradient: Option<Spanned<String>>,
    quadrature: Option<Spanned<String>>,
    fixed_energy: Option<Spanned<bool>>,
    neighbour_rule: Option<Spanned<String>>,
    support: Option<Spanned<f64>>,
    support_radius: Option<Spanned<f64>>,
    #[serde(alias = "report_factor")]
    adaptive_factor: Option<Spanned<f64>>,
    #[serde(alias = "report_h_factor")]
    adaptive_h_factor: Option<Spanned<f64>>,
    hourglass: Option<Spanned<f64>>,
    damping: Option<Spanned<f64>>,
    contact: Option<Spanned<String>>,
    penalty_stiffness: Option<Spanned<f64>>,
    newton_tolerance: Option<Spanned<f64>>,
    newton_max_iterations: Option<Spanned<usize>>,
    newton_strict: Option<Spanned<bool>>,
    linear_solver: Option<Spanned<String>>,
    cg_tolerance: Option<Spanned<f64>>,
    line_search: Option<Spanned<bool>>,
    reuse_factorisation: Option<Spanned<bool>>,
    nonlinear_solver: Option<Spanned<String>>,
    lbfgs_history: Option<Spanned<usize>>,
    initial_deformation: Option<Spanned<[[f64; 3]; 3]>>,
    initial_deformation_anchor: Option<Spanned<[f64; 3]>>,
    velocity_profile: Option<Spanned<SphVelocityProfile>>,
    #[serde(default)]
    fixed: Vec<Spanned<SphRegion>>,
    #[serde(default)]
    prescribed: Vec<Spanned<SphPrescribed>>,
    #[serde(default)]
    load: Vec<Spanned<SphLoad>>,
    #[serde(default)]
    points: Vec<Spanned<SphPoints>>,
}

impl From<RawSphSection> for SphSection {
    fn from(r: RawSphSection) -> Self {
        let mut s = SphSection::default();
        let mut spans = BTreeMap::new();
        if let Some(v) = r.integrator {
            spans.insert("integrator".to_string(), v.span());
            s.integrator = Some(v.into_inner());
        }
        if let Some(v) = r.kernel {
            spans.insert("kernel".to_string(), v.span());
            s.kernel = Some(v.into_inner());
        }
        if let Some(v) = r.spacing {
            spans.insert("spacing".to_string(), v.span());
            s.spacing = Some(v.into_inner());
        }
        if let Some(v) = r.spacing_per_axis {
            spans.insert("spacing_per_axis".to_string(), v.span());
            s.spacing_per_axis = Some(v.into_inner());
        }
        if let Some(v) = r.centering {
            spans.insert("centering".to_string(), v.span());
            s.centering = Some(v.into_inner());
        }
        if let Some(v) = r.centering_per_axis {
            spans.insert("centering_per_axis".to_string(), v.span());
            s.centering_per_axis = Some(v.into_inner());
        }
        if let Some(v) = r.gradient {
            spans.insert("gradient".to_string(), v.span());
            s.gradient = Some(v.into_inner());
        }
        if let Some(v) = r.quadrature {
            spans.insert("quadrature".to_string(), v.span());
            s.quadrature = Some(v.into_inner());
        }
        if let Some(v) = r.fixed_energy {
            spans.insert("fixed_energy".to_string(), v.span());
            s.fixed_energy = Some(v.into_inner());
        }
        if let Some(v) = r.neighbour_rule {
            spans.insert("neighbour_rule".to_string(), v.span());
            let rule = v.into_inner();
            s.neighbour_rule = Some(match rule.as_str() {
                OLD_ADAPTIVE => ADAPTIVE.to_string(),
                _ => rule,
            });
        }
        if let Some(v) = r.support {
            spans.insert("support".to_string(), v.span());
            s.support = Some(v.into_inner());
        }
        if let Some(v) = r.support_radius {
            spans.insert("support_radius".to_string(), v.span());
            s.support_radius = Some(v.into_inner());
        }
        if let Some(v) = r.adaptive_factor {
            spans.insert("adaptive_factor".to_string(), v.span());
            s.adaptive_factor = Some(v.into_inner());
        }
        if let Some(v) = r.adaptive_h_factor {
            spans.insert("adaptive_h_factor".to_string(), v.span());
            s.adaptive_h_factor = Some(v.into_inner());
        }
        if let Some(v) = r.hourglass {
            spans.insert("hourglass".to_string(), v.span());
            s.hourglass = Some(v.into_inner());
        }
        if let Some(v) = r.damping {
            spans.insert("damping".to_string(), v.span());
            s.damping = Some(v.into_inner());
        }
        if let Some(v) = r.contact {
            spans.insert("contact".to_string(), v.span());
            s.contact = Some(v.into_inner());
        }
        if let Some(v) = r.penalty_stiffness {
            spans.insert("penalty_stiffness".to_string(), v.span());
            s.penalty_stiffness = Some(v.into_inner());
        }
        if let Some(v) = r.newton_tolerance {
            spans.insert("newton_tolerance".to_string(), v.span());
            s.newton_tolerance = Some(v.into_inner());
        }
        if let Some(v) = r.newton_max_iterations {
            spans.insert("newton_max_iterations".to_string(), v.span());
            s.newton_max_iterations = Some(v.into_inner());
        }
        if let Some(v) = r.newton_strict {
            spans.insert("newton_strict".to_string(), v.span());
            s.newton_strict = Some(v.into_inner());
        }
        if let Some(v) = r.linear_solver {
            spans.insert("linear_solver".to_string(), v.span());
            s.linear_solver = Some(v.into_inner());
        }
        if let Some(v) = r.cg_tolerance {
            spans.insert("cg_tolerance".to_string(), v.span());
            s.cg_tolerance = Some(v.into_inner());
        }
        if let Some(v) = r.line_search {
            spans.insert("line_search".to_string(), v.span());
            s.line_search = Some(v.into_inner());
        }
        if let Some(v) = r.reuse_factorisation {
            spans.insert("reuse_factorisation".to_string(), v.span());
            s.reuse_factorisation = Some(v.into_inner());
        }
        if let Some(v) = r.nonlinear_solver {
            spans.insert("nonlinear_solver".to_string(), v.span());
            s.nonlinear_solver = Some(v.into_inner());
        }
        if let Some(v) = r.lbfgs_history {
            spans.insert("lbfgs_history".to_string(), v.span());
            s.lbfgs_history = Some(v.into_inner());
        }
        if let Some(v) = r.initial_deformation {
            spans.insert("initial_deformation".to_string(), v.span());
            s.initial_deformation = Some(v.into_inner());
        }
        if let Some(v) = r.initial_deformation_anchor {
            spans.insert("initial_deformation_anchor".to_string(), v.span());
            s.initial_deformation_anchor = Some(v.into_inner());
        }
        if let Some(v) = r.velocity_profile {
            spans.insert("velocity_profile".to_string(), v.span());
            s.velocity_profile = Some(v.into_inner());
        }
        for (k, v) in r.fixed.into_iter().enumerate() {
            spans.insert(format!("fixed.{}", k + 1), v.span());
            s.fixed.push(v.into_inner());
        }
        for (k, v) in r.prescribed.into_iter().enumerate() {
            spans.insert(format!("prescribed.{}", k + 1), v.span());
            s.prescribed.push(v.into_inner());
        }
        for (k, v) in r.load.into_iter().enumerate() {
            spans.insert(format!("load.{}", k + 1), v.span());
            s.load.push(v.into_inner());
        }
        for (k, v) in r.points.into_iter().enumerate() {
            spans.insert(format!("points.{}", k + 1), v.span());
            s.points.push(v.into_inner());
        }
        s.spans = spans;
        s
    }
}

impl SphSection {
    /// Turns the byte spans into `file:line:column` locations (`table` is the span of
    /// the `[sph]` table itself, stored under the key `""`).
    pub fn locate(&mut self, text: &str, origin: &str, table: Range<usize>) {
        self.locations = self
            .spans
            .iter()
            .map(|(k, r)| (k.clone(), Location::from_offset(origin, text, r.start)))
            .collect();
        self.locations.insert(
            String::new(),
            Location::from_offset(origin, text, table.start),
        );
    }

    /// Where `key` (e.g. `"hourglass"`, `"fixed.2"`) is in the scene file; the `[sph]`
    /// table's place when the key is absent; `None` for a section not read from a file.
    pub fn location(&self, key: &str) -> Option<&Location> {
        self.locations.get(key).or_else(|| self.locations.get(""))
    }
}
