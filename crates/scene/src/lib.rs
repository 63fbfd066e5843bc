//! # deform-scene: what a user writes and what a run writes
//!
//! The application layer between the user's files and the solvers, above
//! `deform-core` (which holds only what a solver or a plugin needs):
//!
//! * **scene files** (this module): the TOML a user writes, deserialised and validated.
//!   [`Scene::parse`] reads the text (keeping every value's span), checks types, unknown
//!   keys, missing values and physical validity, and returns a [`Scene`] of plain typed
//!   settings, or a [`SceneError`] that points at `file:line:column` and says what was
//!   expected. Material parameters are checked by the material registry in
//!   [`Scene::resolve_materials`], with errors pointing at the offending parameter.
//!   Every key is documented in `docs/scenes.md`. Solvers never see TOML: the MPM and
//!   SPH crates build themselves from a [`Scene`];
//! * [`sampling`]: particles from a body's shape;
//! * [`plugin`]: the plugin host (loading libraries, the UMAT bridge);
//! * [`output`]: `series.csv`, VTK frames, `summary.json`, written atomically;
//! * [`checkpoint`]: the header of checkpoint files (magic, version, scene hash).

pub mod checkpoint;
mod error;
pub mod output;
pub mod plugin;
mod raw;
pub mod sampling;
mod shape;
pub mod sph;
mod validate;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use error::{Location, SceneError};
pub use shape::Shape;
pub use sph::SphSection;
pub use validate::SDF_PADDING_NODES;

use deform_core::material::{FactoryScalar, Material, MaterialRegistry, Params};

use crate::plugin::LoadPlugins;

/// Which solver runs the scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// Material Point Method (`crates/mpm`), configured by `[mpm]`.
    Mpm,
    /// Total-Lagrangian SPH for solids (`crates/sph`), configured by `[sph]`.
    Sph,
}

/// Time-step choice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeStep {
    /// A fixed step, s.
    Fixed(f64),
    /// `cfl × ` the solver's stable step, re-evaluated every step.
    Auto,
}

/// Floating-point precision of the solver state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Precision {
    /// 64-bit (default).
    F64,
    /// 32-bit.
    F32,
}

/// Where a solver runs (`[simulation] device`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Device {
    /// The CPU solvers (default).
    #[default]
    Cpu,
    /// The GPU backend of the MPM solver (`deform-mpm-gpu`, f32).
    Gpu,
}

/// `[simulation]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulation {
    /// Solver.
    pub solver: SolverKind,
    /// Simulated duration, s (> 0).
    pub end_time: f64,
    /// Time step (default `Auto`).
    pub dt: TimeStep,
    /// CFL number for `dt = "auto"`, 0 < cfl ≤ 1 (default 0.5).
    pub cfl: f64,
    /// Gravity, m/s² (default (0, −9.81, 0)).
    pub gravity: [f64; 3],
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// Precision (default f64).
    pub precision: Precision,
    /// Real-time budget mode (default false): every step uses the largest stable dt
    /// (the CFL limit at `cfl`), whatever `dt` says; the run reports its real-time
    /// factor (`docs/robotics.md`).
    pub realtime: bool,
    /// Whether a split of a body whose law cannot fracture stops the run with an error
    /// (default false: the run reports it and goes on; `docs/scenes.md`).
    pub must_stay_whole: bool,
    /// Device (default CPU); `deform run --device` overrides it.
    pub device: Device,
    /// Where `precision` is written, if it is (the GPU refuses an explicit f64 there).
    pub precision_at: Option<Location>,
    /// Where `device` is written, if it is.
    pub device_at: Option<Location>,
}

/// MPM interpolation kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kernel {
    /// Quadratic B-spline, 3×3×3 nodes (default).
    Quadratic,
    /// Cubic B-spline, 4×4×4 nodes.
    Cubic,
}

/// MPM particle–grid transfer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Transfer {
    /// Affine particle-in-cell (default).
    Apic,
    /// PIC/FLIP blend with `flip_ratio` (0 is PIC, 1 is FLIP).
    Flip,
}

/// How a wall or collider constrains the material at contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Boundary {
    /// The material takes the collider's velocity.
    Sticky,
    /// The normal relative velocity is removed; the tangential part slides (Coulomb
    /// friction if `friction` > 0).
    Slip,
    /// Like slip, but only an approaching normal velocity is removed: the material may
    /// leave the surface.
    Separate,
}

impl Boundary {
    /// The name as written in a scene.
    pub fn name(self) -> &'static str {
        match self {
            Boundary::Sticky => "sticky",
            Boundary::Slip => "slip",
            Boundary::Separate => "separate",
        }
    }
}

/// `[mpm]`.
#[derive(Clone, Debug, PartialEq)]
pub struct MpmSettings {
    /// Lower corner of the grid, m.
    pub domain_min: [f64; 3],
    /// Upper corner of the grid, m.
    pub domain_max: [f64; 3],
    /// Grid spacing, m.
    pub dx: f64,
    /// Kernel (default quadratic).
    pub kernel: Kernel,
    /// Transfer (default APIC).
    pub transfer: Transfer,
    /// FLIP fraction for `transfer = "flip"`, 0…1 (default 0.95).
    pub flip_ratio: f64,
    /// Boundary condition of the domain walls (default separate).
    pub wall: Wall,
    /// Wall thickness, m (default 3 dx): nodes within round(wall_thickness / dx)
    /// nodes of a domain face are wall nodes.
    pub wall_thickness: f64,
    /// Whether particles that crept into a moving collider are pushed back out after
    /// each step (default true: no particle ends a step inside a tool). The push-out
    /// does not change F, so under a sustained press it compacts the material near
    /// the tool (`docs/validation.md`, compression case); `false` keeps the grid
    /// contact alone, which keeps the volume measure.
    pub particle_pushout: bool,
    /// How colliders act on the material (`tool_contact`, default grid).
    pub tool_contact: ToolContact,
}

/// How colliders act on the material (`[mpm] tool_contact = "…"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ToolContact {
    /// Velocity projection at the grid nodes inside a collider (and the push-out).
    #[default]
    Grid,
    /// Per particle: normal impulse and a Coulomb friction cone.
    Particle,
}

/// The domain walls' condition (`wall = "…"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Wall {
    /// No walls: material reaching the domain boundary stops the run.
    None,
    /// Wall nodes have zero velocity.
    Sticky,
    /// The normal velocity at the wall is removed.
    Slip,
    /// The normal velocity into the wall is removed (the `docs/reference-cases.md` rule).
    Separate,
}

impl MpmSettings {
    /// Wall thickness in nodes, round(wall_thickness / dx).
    pub fn wall_nodes(&self) -> usize {
        (self.wall_thickness / self.dx).round() as usize
    }

    /// Grid nodes per axis: nodes sit at `domain_min + i dx` for `0 ≤ i < n`, with
    /// n = round((domain_max − domain_min) / dx) (the grid of `docs/reference-cases.md`).
    pub fn grid_nodes(&self) -> [usize; 3] {
        std::array::from_fn(|d| {
            ((self.domain_max[d] - self.domain_min[d]) / self.dx)
                .round()
                .max(1.0) as usize
        })
    }
}

/// Where a material's law comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialSource {
    /// A model registered by name (built in, or by an already loaded plugin).
    Model(String),
    /// A plugin library (path resolved against the scene file's directory) and
    /// optionally which of its models to use.
    Plugin {
        /// Library path.
        path: PathBuf,
        /// Model name inside the plugin, if given.
        model: Option<String>,
    },
}

/// `[[material]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialSpec {
    /// Name bodies refer to.
    pub name: String,
    /// Model or plugin.
    pub source: MaterialSource,
    /// The law's parameters (every key of the table except name, model, plugin, density).
    pub params: Params,
    /// Rest density, kg/m³.
    pub density: f64,
    table: Location,
    model_at: Location,
    param_at: BTreeMap<String, Location>,
}

impl MaterialSpec {
    /// Where the material's `model` (or `plugin`) is written.
    pub fn model_location(&self) -> &Location {
        &self.model_at
    }

    /// Where the material's table starts.
    pub fn table_location(&self) -> &Location {
        &self.table
    }

    /// Where parameter `name` is written, if it is.
    pub fn param_location(&self, name: &str) -> Option<&Location> {
        self.param_at.get(name)
    }

    /// The model name to look up in the registry (for a plugin without `model`, the
    /// library's file stem).
    pub fn model_name(&self) -> String {
        match &self.source {
            MaterialSource::Model(m) => m.clone(),
            MaterialSource::Plugin {
                path,
                model: Some(m),
            } if m == crate::plugin::umat::UMAT_MODEL => crate::plugin::umat::umat_model_name(path),
            MaterialSource::Plugin { model: Some(m), .. } => m.clone(),
            MaterialSource::Plugin { path, model: None } => path
                .file_stem()
                .map(|s| {
                    s.to_string_lossy()
                        .trim_start_matches("lib")
                        .replace('_', "-")
                })
                .unwrap_or_default(),
        }
    }

    /// Creates the law from `registry`, turning its errors into located scene errors.
    pub fn create<T: FactoryScalar>(
        &self,
        registry: &MaterialRegistry,
    ) -> Result<Arc<dyn Material<T>>, SceneError> {
        let name = self.model_name();
        let mut params = self.params.clone();
        // The scene's density becomes the law's `density` parameter when the model's
        // schema has one, so `Material::density` agrees with the scene.
        let takes_density = registry
            .get(&name)
            .is_ok_and(|f| f.info().params.iter().any(|p| p.name == "density"));
        if takes_density && !params.contains("density") {
            params.insert("density", self.density);
        }
        registry
            .create::<T>(&name, params)
            .map_err(|error| self.locate(error))
    }

    fn locate(&self, error: deform_core::material::MaterialError) -> SceneError {
        use deform_core::material::MaterialError as E;
        let location = match &error {
            E::UnknownParameter { param, .. }
            | E::OutOfRange { param, .. }
            | E::WrongType { param, .. } => self.param_at.get(param).unwrap_or(&self.table).clone(),
            E::UnknownModel { .. } | E::Plugin { .. } => self.model_at.clone(),
            E::MissingParameter { .. } | E::Conflict { .. } => self.table.clone(),
        };
        SceneError::Material {
            location,
            material: self.name.clone(),
            error: Box::new(error),
        }
    }
}

/// `[[body]]`: a solid filled with particles.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// Shape (not a half-space).
    pub shape: Shape,
    /// Particles per grid cell along x, y, z (the lattice spacing is dx / n).
    pub particles_per_cell: [usize; 3],
    /// Initial velocity, m/s.
    pub velocity: [f64; 3],
    /// Initial angular velocity about the shape's reference point, rad/s.
    pub angular_velocity: Option<[f64; 3]>,
    /// The largest principal stretch the body is expected to take (≥ 1), if the scene
    /// says: `deform check` compares it with what the body's MPM resolution holds.
    pub expected_stretch: Option<f64>,
}

impl Body {
    /// Initial velocity of a particle at `x`: v + ω × (x − reference point), m/s.
    pub fn velocity_at(&self, x: [f64; 3]) -> [f64; 3] {
        let v = self.velocity;
        match self.angular_velocity {
            None => v,
            Some(w) => {
                let c = self.shape.reference_point();
                let r = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
                [
                    v[0] + w[1] * r[2] - w[2] * r[1],
                    v[1] + w[2] * r[0] - w[0] * r[2],
                    v[2] + w[0] * r[1] - w[1] * r[0],
                ]
            }
        }
    }
}

/// One keyframe of a collider: the pose of its reference point at `time`.
#[derive(Clone, Debug, PartialEq)]
pub struct Keyframe {
    /// Time, s.
    pub time: f64,
    /// Position of the shape's reference point, m.
    pub position: [f64; 3],
    /// Rotation from the shape as written, as a rotation vector (axis × angle), rad.
    pub rotation: [f64; 3],
}

/// How a collider moves.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// Never moves.
    Static,
    /// Constant linear velocity (m/s) of the reference point and angular velocity
    /// (rad/s) about it.
    Kinematic {
        /// Linear velocity, m/s.
        velocity: [f64; 3],
        /// Angular velocity, rad/s.
        angular_velocity: [f64; 3],
    },
    /// Poses at increasing times, interpolated linearly (position) and by slerp
    /// (rotation); held constant before the first and after the last.
    Keyframes(Vec<Keyframe>),
}

/// `motion = "…"` as written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotionKind {
    /// See [`Motion::Static`].
    Static,
    /// See [`Motion::Kinematic`].
    Kinematic,
    /// See [`Motion::Keyframes`].
    Keyframes,
}

/// `shape = "…"` as written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeKind {
    /// See [`Shape::Box`].
    Box,
    /// See [`Shape::Sphere`].
    Sphere,
    /// See [`Shape::Cylinder`].
    Cylinder,
    /// See [`Shape::Torus`].
    Torus,
    /// See [`Shape::HalfSpace`].
    HalfSpace,
    /// See [`Shape::Mesh`] (colliders only).
    Mesh,
}

/// `[[collider]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct ColliderSpec {
    /// Name (prefix of its force columns in `series.csv`).
    pub name: String,
    /// Shape at t = 0.
    pub shape: Shape,
    /// Motion.
    pub motion: Motion,
    /// Contact condition (default sticky).
    pub boundary: Boundary,
    /// Coulomb friction coefficient for slip / separate, ≥ 0 (default 0).
    pub friction: f64,
}

impl ColliderSpec {
    /// The collider's kinematics for [`deform_core::collider`]: the pose is that of the
    /// shape's reference point ([`Shape::reference_point`]), unrotated at t = 0;
    /// keyframe rotations (rotation vectors) become quaternions.
    pub fn motion(&self) -> deform_core::collider::Motion {
        use deform_core::collider::{Keyframe as K, Motion as M, Pose};
        let pose = Pose::at(self.shape.reference_point());
        match &self.motion {
            Motion::Static => M::Static { pose },
            Motion::Kinematic {
                velocity,
                angular_velocity,
            } => M::Constant {
                pose,
                linear_velocity: *velocity,
                angular_velocity: *angular_velocity,
            },
            Motion::Keyframes(k) => M::Keyframed {
                keyframes: k
                    .iter()
                    .map(|k| {
                        let q = nalgebra::UnitQuaternion::from_scaled_axis(
                            nalgebra::Vector3::from(k.rotation),
                        );
                        K {
                            time: k.time,
                            position: k.position,
                            orientation: [q.w, q.i, q.j, q.k],
                        }
                    })
                    .collect(),
            },
        }
    }
}

/// `[[probe]]`: a box region whose particles' mean position and velocity and total force
/// are recorded every series row. Membership is decided at t = 0 (the particles
/// initially inside are followed).
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// Name (prefix of its columns in `series.csv`).
    pub name: String,
    /// Region (a box).
    pub region: Shape,
}

/// A per-particle field of the output frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Field {
    /// Velocity, m/s.
    Velocity,
    /// det F.
    #[serde(rename = "J")]
    J,
    /// von Mises stress, Pa.
    VonMises,
    /// Equivalent plastic strain.
    PlasticStrain,
    /// Material index.
    MaterialId,
    /// Cauchy stress σ, Pa: 9 components, row-major (σ_xx, σ_xy, σ_xz, σ_yx, …).
    Stress,
    /// Deformation gradient F (the elastic part Fe for plastic materials): 9
    /// components, row-major (F_xx, F_xy, F_xz, F_yx, …).
    #[serde(rename = "F")]
    F,
    /// The particle's index in the order the bodies were sampled; it follows the
    /// particle through the solver's re-ordering.
    Id,
}

impl Field {
    /// Every field, in output order.
    pub const ALL: [Field; 8] = [
        Field::Velocity,
        Field::J,
        Field::VonMises,
        Field::PlasticStrain,
        Field::MaterialId,
        Field::Stress,
        Field::F,
        Field::Id,
    ];

    /// The fields written when `[output] fields` is not given (the tensors and the
    /// id only on request: they more than double the size of a frame).
    pub const DEFAULT: [Field; 5] = [
        Field::Velocity,
        Field::J,
        Field::VonMises,
        Field::PlasticStrain,
        Field::MaterialId,
    ];

    /// Name of the array in the `.vtu` files (as written in `fields`).
    pub fn name(self) -> &'static str {
        match self {
            Field::Velocity => "velocity",
            Field::J => "J",
            Field::VonMises => "von_mises",
            Field::PlasticStrain => "plastic_strain",
            Field::MaterialId => "material_id",
            Field::Stress => "stress",
            Field::F => "F",
            Field::Id => "id",
        }
    }
}

/// `[output]`.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputSettings {
    /// Output directory (default `output/<scene file stem>`), relative to the working
    /// directory.
    pub dir: PathBuf,
    /// Simulated time between frames, s (default end_time / 50).
    pub frame_every: f64,
    /// Fields written to frames besides position (default [`Field::DEFAULT`]).
    pub fields: Vec<Field>,
    /// Steps between rows of `series.csv` (default 1: every step).
    pub series_every: usize,
}

/// A validated scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file name used in messages.
    pub origin: String,
    /// SHA-256 of the scene text, hex.
    pub hash: String,
    /// SHA-256 of what the physics depends on (the tables without comments, layout,
    /// `end_time`, `threads` and `[output]`), hex: checkpoints are tied to it, so a
    /// run can be continued past its end time or after a comment was edited.
    pub physics_hash: String,
    /// `[simulation]`.
    pub simulation: Simulation,
    /// `[mpm]` (required when solver = "mpm").
    pub mpm: Option<MpmSettings>,
    /// `[sph]`.
    pub sph: Option<SphSection>,
    /// `[[material]]`s in file order.
    pub materials: Vec<MaterialSpec>,
    /// `[[body]]`s in file order.
    pub bodies: Vec<Body>,
    /// `[[collider]]`s in file order.
    pub colliders: Vec<ColliderSpec>,
    /// `[[probe]]`s in file order.
    pub probes: Vec<Probe>,
    /// `[output]`.
    pub output: OutputSettings,
}

impl Scene {
    /// Parses and validates scene text. `origin` names the file in error locations;
    /// relative plugin paths are resolved against `origin`'s directory.
    pub fn parse(text: &str, origin: &str) -> Result<Scene, SceneError> {
        validate::parse(text, origin)
    }

    /// Reads and parses a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|error| SceneError::Io {
            path: path.display().to_string(),
            error,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Loads what the materials need beyond `registry` (call before
    /// [`Scene::resolve_materials`]): every `plugin = "path"` library, and for a
    /// `model` name that is not registered, a plugin found on `DEFORM_PLUGIN_PATH`
    /// ([`MaterialRegistry::resolve`]). Errors are located at the material's
    /// `model`/`plugin` key. (Added by the plugins helper, issue 5.)
    pub fn load_plugins(&self, registry: &mut MaterialRegistry) -> Result<(), SceneError> {
        for m in &self.materials {
            match &m.source {
                MaterialSource::Plugin {
                    path,
                    model: Some(model),
                } if model == crate::plugin::umat::UMAT_MODEL => {
                    crate::plugin::umat::load_umat(registry, path).map_err(|e| m.locate(e))?;
                }
                MaterialSource::Plugin { path, .. } => {
                    let loaded = registry.load_plugin(path).map_err(|e| m.locate(e))?;
                    let want = m.model_name();
                    if want != loaded {
                        return Err(m.locate(deform_core::material::MaterialError::Plugin {
                            plugin: path.display().to_string(),
                            why: format!(
                                "provides model `{loaded}`, not `{want}` (set model = \"{loaded}\")"
                            ),
                        }));
                    }
                }
                MaterialSource::Model(name) => {
                    registry.resolve(name).map_err(|e| m.locate(e))?;
                }
            }
        }
        Ok(())
    }

    /// Creates every material's law from `registry` in precision `T`, in scene order.
    /// Bad parameters are errors located at the parameter.
    pub fn resolve_materials<T: FactoryScalar>(
        &self,
        registry: &MaterialRegistry,
    ) -> Result<Vec<Arc<dyn Material<T>>>, SceneError> {
        self.materials
            .iter()
            .map(|m| m.create::<T>(registry))
            .collect()
    }

    /// Names of the series columns after the fixed ones: `<collider>_fx,_fy,_fz` per
    /// collider, then `<probe>_x,…,_fz` per probe, then (MPM only, where the solver
    /// computes them) each collider's torque about its reference point
    /// `<collider>_tx,_ty,_tz`. The torque columns come last so that every earlier
    /// column keeps its name and its position.
    pub fn extra_series_columns(&self) -> Vec<String> {
        let mut cols = Vec::new();
        for c in &self.colliders {
            for s in ["fx", "fy", "fz"] {
                cols.push(format!("{}_{s}", c.name));
            }
        }
        for p in &self.probes {
            for s in ["x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz"] {
                cols.push(format!("{}_{s}", p.name));
            }
        }
        if self.simulation.solver == SolverKind::Mpm {
            for c in &self.colliders {
                for s in ["tx", "ty", "tz"] {
                    cols.push(format!("{}_{s}", c.name));
                }
            }
        }
        cols
    }
}

#[cfg(test)]
mod tests;
