//! # deform-sim: a simulator a robot controller can drive
//!
//! [`Simulation`] wraps an MPM solver built from a scene with what a manipulation
//! loop needs (`docs/robotics.md`):
//!
//! * [`Simulation::step`] advances by the scene's fixed `dt`, or by the largest stable
//!   step (CFL) when `dt = "auto"` or in real-time mode ([`Simulation::set_realtime`]),
//!   and keeps the real-time factor (simulated time / wall time spent stepping);
//! * tools (the scene's colliders) are driven per step: [`Simulation::set_tool_velocity`]
//!   (twist of the tool's local origin, held until changed) or
//!   [`Simulation::set_tool_pose`] (hold a pose); a mesh can replace a tool's shape
//!   ([`Simulation::set_tool_mesh`]);
//! * [`Simulation::tool_wrench`] is the force and torque the **material exerts on the
//!   tool** during the last step, about the tool's reference point — what a wrist
//!   force/torque sensor would read;
//! * particle state views ([`Simulation::particles`], [`Simulation::frame`]);
//! * [`Simulation::save_checkpoint`] / [`Simulation::restore`]: every bit of solver
//!   state with a header (format version, scene hash), so a restored simulation
//!   continues bit-identically.
//!
//! ```no_run
//! use deform_sim::Simulation;
//! let mut sim = Simulation::load(std::path::Path::new("scenes/gripper_pinch_dough.toml")).unwrap();
//! let left = sim.tool_index("left_finger").unwrap();
//! sim.set_tool_velocity(left, [0.5, 0.0, 0.0], [0.0; 3]).unwrap();
//! for _ in 0..100 {
//!     sim.step().unwrap();
//! }
//! let w = sim.tool_wrench(left);
//! println!("grip force {:.3} N", -w.force[0]);
//! ```

pub mod build;
pub mod pacing;
pub mod realtime;

use std::path::Path;
use std::time::Instant;

use deform_core::collider::{ColliderState, MeshError, MeshSdf, Motion, Pose, Shape, TriangleMesh};
use deform_core::material::MaterialRegistry;
use deform_core::solver::{Diagnostics, FrameData, Solver, StepError, Wrench};
use deform_mpm::{CheckpointError, MpmError, MpmSolver, Particles};
use deform_scene::{Scene, SceneError, TimeStep};
use nalgebra::{UnitQuaternion, Vector3};

/// Why a simulation could not be built, stepped, saved or restored.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The scene file is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The solver refused the scene's contents.
    #[error(transparent)]
    Solver(#[from] MpmError),
    /// The scene could not become an MPM solver.
    #[error(transparent)]
    Build(#[from] deform_mpm::scene::SceneBuildError),
    /// A step failed (the state is that of the last good step).
    #[error(transparent)]
    Step(#[from] StepError),
    /// No tool of that index.
    #[error("no tool #{index} (the scene has {count})")]
    NoTool {
        /// Requested index.
        index: usize,
        /// Number of tools.
        count: usize,
    },
    /// A command value is not finite.
    #[error("tool command must be finite, got {0}")]
    BadCommand(String),
    /// Reading or writing a file.
    #[error("{path}: {error}")]
    Io {
        /// File path.
        path: String,
        /// The error.
        #[source]
        error: std::io::Error,
    },
    /// A mesh could not be read or turned into a distance field.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The checkpoint is invalid or belongs to another setup.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The checkpoint was written for another scene.
    #[error("checkpoint was written for scene {found}, this simulation runs scene {expected}")]
    SceneMismatch {
        /// Scene hash in the checkpoint.
        found: String,
        /// This simulation's scene hash.
        expected: String,
    },
}

/// First bytes of a checkpoint file (`deform_scene::checkpoint`, shared with
/// `deform run --checkpoint-every`).
pub use deform_scene::checkpoint::MAGIC as CHECKPOINT_MAGIC;
/// Checkpoint file format version (2: the header holds the scene's physics hash,
/// `Scene::physics_hash`, so harmless edits keep checkpoints valid).
pub use deform_scene::checkpoint::VERSION as CHECKPOINT_VERSION;

/// How `step()` chooses dt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepSize {
    /// This dt, s.
    Fixed(f64),
    /// The solver's CFL-stable step, re-evaluated every step.
    Stable,
}

/// What one [`Simulation::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// The step taken, s.
    pub dt: f64,
    /// Simulated time after it, s.
    pub time: f64,
    /// Wall-clock time it took, s.
    pub wall_seconds: f64,
}

/// A steppable MPM simulation with kinematic tools (see the crate docs).
pub struct Simulation {
    solver: MpmSolver<f64>,
    scene_hash: String,
    step_size: StepSize,
    realtime: bool,
    sim_seconds: f64,
    wall_seconds: f64,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("solver", &self.solver)
            .field("scene_hash", &self.scene_hash)
            .field("step_size", &self.step_size)
            .field("realtime", &self.realtime)
            .finish_non_exhaustive()
    }
}

impl Simulation {
    /// Reads a scene file and builds the simulation with the built-in materials
    /// (plus the plugins the scene names).
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let scene = Scene::load(path)?;
        let mut registry = deform_materials::registry();
        scene.load_plugins(&mut registry)?;
        Self::from_scene(&scene, &registry)
    }

    /// Builds the simulation of a validated scene (MPM only), materials from `registry`.
    pub fn from_scene(scene: &Scene, registry: &MaterialRegistry) -> Result<Self, SimError> {
        let solver = build::solver(scene, registry)?;
        let step_size = match scene.simulation.dt {
            TimeStep::Fixed(dt) => StepSize::Fixed(dt),
            TimeStep::Auto => StepSize::Stable,
        };
        Ok(Self::from_solver(
            solver,
            scene.physics_hash.clone(),
            step_size,
        ))
    }

    /// Wraps an existing solver. `scene_hash` identifies the setup in checkpoints
    /// (any string; a scene's SHA-256 when built from one).
    pub fn from_solver(
        solver: MpmSolver<f64>,
        scene_hash: impl Into<String>,
        step_size: StepSize,
    ) -> Self {
        Self {
            solver,
            scene_hash: scene_hash.into(),
            step_size,
            realtime: false,
            sim_seconds: 0.0,
            wall_seconds: 0.0,
        }
    }

    /// The solver (read-only: diagnostics, parameters, colliders).
    pub fn solver(&self) -> &MpmSolver<f64> {
        &self.solver
    }

    /// The scene hash checkpoints are tied to.
    pub fn scene_hash(&self) -> &str {
        &self.scene_hash
    }

    /// Real-time mode: every step uses the largest stable dt (CFL at the scene's
    /// `cfl`), whatever the scene's `dt`. Off by default.
    pub fn set_realtime(&mut self, on: bool) {
        self.realtime = on;
    }

    /// Whether real-time mode is on.
    pub fn realtime(&self) -> bool {
        self.realtime
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.solver.time()
    }

    /// Steps taken (also counts the steps before a restored checkpoint).
    pub fn steps(&self) -> u64 {
        self.solver.steps()
    }

    /// The dt the next `step()` will use, s.
    pub fn next_dt(&self) -> f64 {
        match (self.realtime, self.step_size) {
            (false, StepSize::Fixed(dt)) => dt,
            _ => self.solver.stable_dt(),
        }
    }

    /// Advances one step (see [`Simulation::next_dt`]).
    pub fn step(&mut self) -> Result<StepInfo, SimError> {
        let dt = self.next_dt();
        self.step_dt(dt)
    }

    /// Advances by `dt` seconds.
    pub fn step_dt(&mut self, dt: f64) -> Result<StepInfo, SimError> {
        let t0 = Instant::now();
        self.solver.step(dt)?;
        let wall = t0.elapsed().as_secs_f64();
        self.sim_seconds += dt;
        self.wall_seconds += wall;
        Ok(StepInfo {
            dt,
            time: self.solver.time(),
            wall_seconds: wall,
        })
    }

    /// Simulated seconds per wall-clock second over the steps taken by this object
    /// (≥ 1 is real time or faster); `None` before the first step.
    pub fn realtime_factor(&self) -> Option<f64> {
        (self.wall_seconds > 0.0).then(|| self.sim_seconds / self.wall_seconds)
    }

    /// Zeroes the real-time factor's accumulators (e.g. after a warm-up).
    pub fn reset_realtime_factor(&mut self) {
        self.sim_seconds = 0.0;
        self.wall_seconds = 0.0;
    }

    /// Number of tools (the scene's colliders).
    pub fn tool_count(&self) -> usize {
        self.solver.colliders().len()
    }

    /// Index of the tool named `name`.
    pub fn tool_index(&self, name: &str) -> Option<usize> {
        self.solver.colliders().iter().position(|c| c.name == name)
    }

    /// Tool names in scene order.
    pub fn tool_names(&self) -> Vec<&str> {
        self.solver
            .colliders()
            .iter()
            .map(|c| c.name.as_str())
            .collect()
    }

    fn tool_state(&self, tool: usize) -> Result<ColliderState, SimError> {
        self.solver.collider_state(tool).ok_or(SimError::NoTool {
            index: tool,
            count: self.tool_count(),
        })
    }

    /// Tool pose (position of its local origin, m; orientation) at the current time.
    pub fn tool_pose(&self, tool: usize) -> Result<Pose, SimError> {
        Ok(self.tool_state(tool)?.pose)
    }

    /// The tool evaluated now: pose, velocities, signed distance queries.
    pub fn tool_state_now(&self, tool: usize) -> Result<ColliderState, SimError> {
        self.tool_state(tool)
    }

    /// From the next step on, the tool's local origin moves with `linear` (m/s) and the
    /// tool turns with `angular` (rad/s, world frame, about its origin), starting from
    /// its current pose; held until the next command. (Internally a constant-velocity
    /// motion re-anchored at the current time; poses are exact up to rounding of
    /// p₀ + v t.)
    pub fn set_tool_velocity(
        &mut self,
        tool: usize,
        linear: [f64; 3],
        angular: [f64; 3],
    ) -> Result<(), SimError> {
        if !linear.iter().chain(&angular).all(|x| x.is_finite()) {
            return Err(SimError::BadCommand(format!("{linear:?} {angular:?}")));
        }
        let now = self.tool_state(tool)?.pose;
        let t = self.solver.time();
        let v = Vector3::from(linear);
        let w = Vector3::from(angular);
        let anchor = Pose {
            position: now.position - v * t,
            orientation: UnitQuaternion::from_scaled_axis(-w * t) * now.orientation,
        };
        let mut c = self.solver.colliders()[tool].clone();
        c.motion = Motion::Constant {
            pose: anchor,
            linear_velocity: linear,
            angular_velocity: angular,
        };
        self.solver.set_collider(tool, c)?;
        Ok(())
    }

    /// Puts the tool at `pose` and holds it there (zero velocity) from the next step on.
    /// The material sees a jump if the pose is far from the current one; prefer
    /// velocity commands for smooth motion.
    pub fn set_tool_pose(&mut self, tool: usize, pose: Pose) -> Result<(), SimError> {
        if !(pose.position.iter().all(|x| x.is_finite())
            && pose.orientation.coords.iter().all(|x| x.is_finite()))
        {
            return Err(SimError::BadCommand(format!("{pose:?}")));
        }
        self.tool_state(tool)?;
        let mut c = self.solver.colliders()[tool].clone();
        // A constant motion with zero velocity: held, and still "moving" for the
        // particle push-out.
        c.motion = Motion::Constant {
            pose,
            linear_velocity: [0.0; 3],
            angular_velocity: [0.0; 3],
        };
        self.solver.set_collider(tool, c)?;
        Ok(())
    }

    /// Replaces the tool's shape by a triangle mesh (in the tool's local frame, m),
    /// sampled as a signed distance field with node spacing `spacing` (m).
    pub fn set_tool_mesh(
        &mut self,
        tool: usize,
        mesh: &TriangleMesh,
        spacing: f64,
    ) -> Result<(), SimError> {
        self.tool_state(tool)?;
        let sdf = MeshSdf::from_mesh(mesh, spacing, 2.0 * spacing)?;
        let mut c = self.solver.colliders()[tool].clone();
        c.shape = Shape::Mesh {
            sdf: std::sync::Arc::new(sdf),
        };
        self.solver.set_collider(tool, c)?;
        Ok(())
    }

    /// Sets the point (tool-local frame, m) about which the tool's torque is reported.
    pub fn set_tool_reference_point(
        &mut self,
        tool: usize,
        point: [f64; 3],
    ) -> Result<(), SimError> {
        self.tool_state(tool)?;
        let mut c = self.solver.colliders()[tool].clone();
        c.reference_point = point;
        self.solver.set_collider(tool, c)?;
        Ok(())
    }

    /// Force (N) and torque (N m, about the tool's reference point) that the material
    /// exerted **on the tool** during the last step (zero before the first step).
    pub fn tool_wrench(&self, tool: usize) -> Wrench {
        let w = self.solver.collider_wrench(tool).unwrap_or_default();
        Wrench {
            force: w.force.map(|x| -x),
            torque: w.torque.map(|x| -x),
        }
    }

    /// Every tool's wrench (as [`Simulation::tool_wrench`]), in scene order.
    pub fn tool_wrenches(&self) -> Vec<Wrench> {
        (0..self.tool_count())
            .map(|i| self.tool_wrench(i))
            .collect()
    }

    /// The particle columns (storage order; `ids()` maps slots to particle indices).
    pub fn particles(&self) -> &Particles<f64> {
        self.solver.particles()
    }

    /// Per-particle fields in particle-index order (position, velocity, J, von Mises,
    /// plastic strain, material).
    pub fn frame(&self, out: &mut FrameData) {
        self.solver.frame(out);
    }

    /// Energies, momenta, centre of mass.
    pub fn diagnostics(&self) -> Diagnostics {
        self.solver.diagnostics()
    }

    /// The checkpoint bytes: header (magic, version, scene hash) and the solver state.
    pub fn checkpoint_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        deform_scene::checkpoint::write_header(&mut out, &self.scene_hash);
        self.solver.save_state(&mut out);
        out
    }

    /// Writes a checkpoint file atomically (`deform_scene::output::write_atomic`: a
    /// temporary name unique to the process and the call, then a rename), so a crash
    /// never leaves a half-written checkpoint under `path` and two writers never share
    /// a temporary file.
    pub fn save_checkpoint(&self, path: &Path) -> Result<(), SimError> {
        use deform_scene::output::OutputError;
        deform_scene::output::write_atomic(path, &self.checkpoint_bytes()).map_err(|e| {
            SimError::Io {
                path: path.display().to_string(),
                error: match e {
                    OutputError::Io { error, .. } => error,
                    other => std::io::Error::other(other.to_string()),
                },
            }
        })
    }

    /// Restores from checkpoint bytes written for the same scene.
    pub fn restore_bytes(&mut self, bytes: &[u8]) -> Result<(), SimError> {
        use deform_scene::checkpoint::{read_header, HeaderError};
        let c = read_header(bytes).map_err(|e| {
            SimError::Checkpoint(match e {
                HeaderError::NotACheckpoint => CheckpointError::BadMagic,
                HeaderError::Version(found) => CheckpointError::Version {
                    found,
                    expected: CHECKPOINT_VERSION,
                },
                HeaderError::Truncated => CheckpointError::Corrupt("truncated header".into()),
            })
        })?;
        let hash = String::from_utf8_lossy(c.scene_hash);
        if hash != self.scene_hash {
            return Err(SimError::SceneMismatch {
                found: hash.into_owned(),
                expected: self.scene_hash.clone(),
            });
        }
        self.solver.restore_state(c.state)?;
        Ok(())
    }

    /// Restores a checkpoint file written by [`Simulation::save_checkpoint`] for the
    /// same scene; continuing from it is bit-identical to never having stopped.
    pub fn restore(&mut self, path: &Path) -> Result<(), SimError> {
        let bytes = std::fs::read(path).map_err(|error| SimError::Io {
            path: path.display().to_string(),
            error,
        })?;
        self.restore_bytes(&bytes)
    }
}
