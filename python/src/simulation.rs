//! `deform.Simulation`: the `deform-sim` stepping API for Python.
//!
//! One Python object owns one `deform_sim::Simulation` (MPM, f64), the scene text it
//! was built from (for pickling) and its thread count (`threads=N`: a step runs on the
//! calling thread and N − 1 workers of a rayon pool the calling thread joins; see
//! [`Pool`]). `step` releases the GIL for each step and checks for Ctrl-C between
//! steps. Tools are addressed by their scene names.

use std::cell::RefCell;
use std::sync::{Arc, OnceLock};

use deform_core::collider::Pose;
use deform_scene::Scene;
use deform_sim::{SimError, Simulation as Sim};
use nalgebra::{UnitQuaternion, Vector3};
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};

use crate::arrays;
use crate::errors::{self, guarded, sim_error, StepError};

/// Two (3,) float64 arrays: (force, torque) or (position, rotation vector).
type Pair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// The worker threads a simulation steps on.
///
/// With `threads = N`, a step runs on the **calling thread** as worker 0 of a rayon pool
/// of N threads that belongs to that thread (built the first time, kept for the
/// thread's life, shared by every simulation with N threads stepped there). The step
/// thus starts and ends without handing work to another thread and waiting for it: the
/// same structure as a Rust loop inside `ThreadPool::install`. Handing each step to a
/// pool of other threads (`install` from outside the pool) cost two thread wake-ups
/// per step, 0.3 to 2 ms on a loaded 2-core machine (`docs/python.md`, benchmarks).
/// A thread can be worker 0 of one pool only: a simulation with another N stepped on
/// the same thread uses a pool of its own, reached by that hand-off.
#[derive(Clone)]
struct Pool {
    threads: Option<usize>,
    /// The pool for calls from a thread whose own pool has another size.
    fallback: Arc<OnceLock<Result<Arc<rayon::ThreadPool>, String>>>,
}

thread_local! {
    /// This thread's own pool (it is worker 0 of it); `None` until a simulation with
    /// `threads = N` runs here.
    static OWN_POOL: RefCell<Option<Arc<rayon::ThreadPool>>> = const { RefCell::new(None) };
}

/// The calling thread's own pool if it has `n` threads: built on first use (the
/// calling thread joins it), unless the thread already is a worker of another pool.
fn own_pool(n: usize) -> Option<Arc<rayon::ThreadPool>> {
    OWN_POOL.with(|own| {
        let mut own = own.borrow_mut();
        if own.is_none() && rayon::current_thread_index().is_none() {
            *own = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .use_current_thread()
                .build()
                .ok()
                .map(Arc::new);
        }
        own.as_ref()
            .filter(|p| p.current_num_threads() == n)
            .cloned()
    })
}

/// A process-wide pool, one thread per core, for `threads = None` on a thread that
/// is worker 0 of its own pool (where rayon's global pool is out of reach).
fn process_pool() -> Option<&'static rayon::ThreadPool> {
    static POOL: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();
    POOL.get_or_init(|| rayon::ThreadPoolBuilder::new().build().ok())
        .as_ref()
}

impl Pool {
    fn new(threads: Option<usize>) -> PyResult<Self> {
        let pool = Self {
            threads,
            fallback: Arc::new(OnceLock::new()),
        };
        match threads {
            Some(0) => return Err(PyValueError::new_err("threads must be at least 1")),
            // Start the threads now, so that a failure is an error of the constructor.
            Some(n) if own_pool(n).is_none() => {
                pool.fallback(n).map_err(StepError::new_err)?;
            }
            _ => {}
        }
        Ok(pool)
    }

    fn fallback(&self, n: usize) -> Result<Arc<rayon::ThreadPool>, String> {
        self.fallback
            .get_or_init(|| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map(Arc::new)
                    .map_err(|e| format!("cannot start {n} worker threads: {e}"))
            })
            .clone()
    }

    /// Runs `f` on this simulation's threads; `Err`: the threads could not start.
    fn install<T: Send>(&self, f: impl FnOnce() -> T + Send) -> Result<T, String> {
        match self.threads {
            Some(n) => match own_pool(n) {
                Some(p) => Ok(p.install(f)),
                None => Ok(self.fallback(n)?.install(f)),
            },
            None => match rayon::current_thread_index().and_then(|_| process_pool()) {
                Some(p) => Ok(p.install(f)),
                None => Ok(f()),
            },
        }
    }
}

/// A steppable MPM simulation with kinematic tools, built from a scene file.
///
/// ``Simulation(path, threads=None)`` reads the scene (its ``[mpm]`` section; SPH
/// scenes run through :func:`deform.run`). ``threads``: worker threads of this
/// simulation (default: the process-wide pool, one per core). Results are
/// bit-identical for any thread count.
#[pyclass(module = "deform", name = "Simulation")]
pub struct Simulation {
    sim: Sim,
    pool: Pool,
    scene_text: String,
    origin: String,
    /// Set when a step panicked: the state may be half-updated until `restore`.
    poisoned: Option<String>,
}

impl Simulation {
    fn build(text: String, origin: String, threads: Option<usize>) -> PyResult<Self> {
        let pool = Pool::new(threads)?;
        let sim = guarded("building the simulation", || {
            pool.install(|| -> Result<Sim, SimError> {
                let scene = Scene::parse(&text, &origin)?;
                let mut registry = deform_materials::registry();
                scene.load_plugins(&mut registry)?;
                Sim::from_scene(&scene, &registry)
            })
            .map_err(StepError::new_err)?
            .map_err(sim_error)
        })?;
        Ok(Self {
            sim,
            pool,
            scene_text: text,
            origin,
            poisoned: None,
        })
    }

    fn usable(&self) -> PyResult<()> {
        match &self.poisoned {
            None => Ok(()),
            Some(why) => Err(StepError::new_err(format!(
                "this simulation stopped on an internal error ({why}); restore a checkpoint to go on"
            ))),
        }
    }

    fn tool(&self, name: &str) -> PyResult<usize> {
        self.sim.tool_index(name).ok_or_else(|| {
            StepError::new_err(format!(
                "no tool named `{name}`; this scene's tools are: {}",
                self.sim.tool_names().join(", ")
            ))
        })
    }
}

fn finite3(what: &str, v: [f64; 3]) -> PyResult<[f64; 3]> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(StepError::new_err(format!(
            "tool command must be finite, got {what} = {v:?}"
        )))
    }
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (path, *, threads=None))]
    fn new(path: std::path::PathBuf, threads: Option<usize>) -> PyResult<Self> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|error| {
            errors::sim_error(SimError::Scene(deform_scene::SceneError::Io {
                path: origin.clone(),
                error,
            }))
        })?;
        Self::build(text, origin, threads)
    }

    /// Builds a simulation from scene text. ``origin`` names the scene in error
    /// locations, and relative paths in it (meshes, plugins) are resolved against
    /// ``origin``'s folder.
    #[staticmethod]
    #[pyo3(signature = (text, *, origin="<string>".to_string(), threads=None))]
    fn from_toml(text: String, origin: String, threads: Option<usize>) -> PyResult<Self> {
        Self::build(text, origin, threads)
    }

    /// Advances ``n`` steps of the scene's ``dt`` (or of the largest stable dt for
    /// ``dt = "auto"``). The GIL is released during each step; Ctrl-C is honoured
    /// between steps. A failed step raises :class:`StepError` with the step's number
    /// and time, and leaves the state of the last good step.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<()> {
        if n < 0 {
            return Err(PyValueError::new_err(format!("n must be >= 0, got {n}")));
        }
        self.usable()?;
        for _ in 0..n {
            let t = self.sim.time();
            let number = self.sim.steps() + 1;
            let sim = &mut self.sim;
            let pool = &self.pool;
            let result = py.detach(|| errors::catch(|| pool.install(|| sim.step())));
            match result {
                Ok(Ok(Ok(_))) => {}
                Ok(Err(why)) => return Err(StepError::new_err(why)),
                Ok(Ok(Err(e))) => {
                    return Err(errors::raise(
                        errors::Kind::Step,
                        format!(
                            "step {number} from t = {t:.6} s failed: {}",
                            errors::message(&e)
                        ),
                    ))
                }
                Err(text) => {
                    self.poisoned = Some(text.clone());
                    return Err(errors::internal(&format!("step {number}"), &text));
                }
            }
            py.check_signals()?;
        }
        Ok(())
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// The size of the next step, s: the scene's fixed ``dt``, or the current largest
    /// stable step for ``dt = "auto"``.
    #[getter]
    fn dt(&self) -> f64 {
        self.sim.next_dt()
    }

    /// Steps taken since t = 0 (restoring a checkpoint restores the count).
    #[getter]
    fn steps(&self) -> u64 {
        self.sim.steps()
    }

    /// Number of particles.
    #[getter]
    fn particle_count(&self) -> usize {
        self.sim.particles().len()
    }

    /// The tools (the scene's colliders) by name, in scene order.
    #[getter]
    fn tool_names(&self) -> Vec<String> {
        self.sim
            .tool_names()
            .into_iter()
            .map(String::from)
            .collect()
    }

    /// The scene's material names; ``material_ids()`` indexes this list.
    #[getter]
    fn material_names(&self) -> Vec<String> {
        self.sim
            .solver()
            .materials()
            .iter()
            .map(|m| m.name.clone())
            .collect()
    }

    /// The scene text this simulation was built from.
    #[getter]
    fn scene_toml(&self) -> &str {
        &self.scene_text
    }

    /// The name of the scene in messages (its path, or ``origin``).
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }

    /// SHA-256 of the scene text; checkpoints only restore into the same scene.
    #[getter]
    fn scene_hash(&self) -> &str {
        self.sim.scene_hash()
    }

    /// Worker threads given at construction (``None``: the process-wide pool).
    #[getter]
    fn threads(&self) -> Option<usize> {
        self.pool.threads
    }

    /// From the next step on, the tool's local origin moves at ``linear`` (m/s) and it
    /// turns at ``angular`` (rad/s, world frame, about its origin), starting from its
    /// current pose; held until the next command.
    #[pyo3(signature = (name, linear, angular=[0.0, 0.0, 0.0]))]
    fn set_tool_velocity(
        &mut self,
        name: &str,
        linear: [f64; 3],
        angular: [f64; 3],
    ) -> PyResult<()> {
        self.usable()?;
        let tool = self.tool(name)?;
        let linear = finite3("linear", linear)?;
        let angular = finite3("angular", angular)?;
        self.sim
            .set_tool_velocity(tool, linear, angular)
            .map_err(sim_error)
    }

    /// Puts the tool's local origin at ``position`` (m) with orientation
    /// ``rotation_vector`` (axis × angle, rad, local to world) and holds it there (zero
    /// velocity) from the next step on.
    #[pyo3(signature = (name, position, rotation_vector=[0.0, 0.0, 0.0]))]
    fn set_tool_pose(
        &mut self,
        name: &str,
        position: [f64; 3],
        rotation_vector: [f64; 3],
    ) -> PyResult<()> {
        self.usable()?;
        let tool = self.tool(name)?;
        let position = finite3("position", position)?;
        let rotation_vector = finite3("rotation_vector", rotation_vector)?;
        let pose = Pose {
            position: Vector3::from(position),
            orientation: UnitQuaternion::from_scaled_axis(Vector3::from(rotation_vector)),
        };
        self.sim.set_tool_pose(tool, pose).map_err(sim_error)
    }

    /// The tool's pose now: ``(position, rotation_vector)``, two (3,) float64 arrays
    /// (m; axis × angle, rad).
    fn tool_pose<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Pair<'py>> {
        let tool = self.tool(name)?;
        let pose = self.sim.tool_pose(tool).map_err(sim_error)?;
        let r = pose.orientation.scaled_axis();
        Ok((
            arrays::vec3(py, pose.position.into()),
            arrays::vec3(py, [r.x, r.y, r.z]),
        ))
    }

    /// ``(force, torque)`` the material exerted **on the tool** during the last step,
    /// two (3,) float64 arrays (N; N m about the tool's reference point): what a
    /// wrist force/torque sensor reads. Zero before the first step. ``series.csv``
    /// of ``deform run`` has the opposite sign (the force on the material).
    fn tool_wrench<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Pair<'py>> {
        let w = self.sim.tool_wrench(self.tool(name)?);
        Ok((arrays::vec3(py, w.force), arrays::vec3(py, w.torque)))
    }

    /// Particle positions, m: a new (N, 3) float64 array, row i = particle i.
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = self.sim.particles();
        arrays::vectors(py, p, p.positions())
    }

    /// Particle velocities, m/s: a new (N, 3) float64 array, row i = particle i.
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = self.sim.particles();
        arrays::vectors(py, p, p.velocities())
    }

    /// Elastic deformation gradients Fe: a new (N, 3, 3) float64 array,
    /// ``F[i, r, c]`` = row r, column c of particle i's Fe.
    fn deformation_gradients<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        arrays::matrices(py, self.sim.particles())
    }

    /// Material of each particle: a new (N,) uint32 array of indices into
    /// :attr:`material_names`.
    fn material_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        arrays::material_ids(py, self.sim.particles())
    }

    /// Energies (J), momenta and centre of mass of all particles, as a dict.
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = self.sim.diagnostics();
        let out = PyDict::new(py);
        out.set_item("kinetic_energy", d.kinetic_energy)?;
        out.set_item("elastic_energy", d.elastic_energy)?;
        out.set_item("potential_energy", d.potential_energy)?;
        out.set_item("momentum", arrays::vec3(py, d.momentum))?;
        out.set_item("angular_momentum", arrays::vec3(py, d.angular_momentum))?;
        out.set_item("center_of_mass", arrays::vec3(py, d.center_of_mass))?;
        out.set_item("min_jacobian", d.min_jacobian)?;
        Ok(out)
    }

    /// The whole state as bytes (the checkpoint file format of ``deform run
    /// --checkpoint-every``): restoring them continues bit-identically.
    fn save_checkpoint<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        self.usable()?;
        Ok(PyBytes::new(py, &self.sim.checkpoint_bytes()))
    }

    /// Restores bytes from :meth:`save_checkpoint` (or a ``deform run`` checkpoint
    /// file) of the same scene. A rejected checkpoint leaves the state unchanged.
    fn restore(&mut self, py: Python<'_>, bytes: &[u8]) -> PyResult<()> {
        let sim = &mut self.sim;
        let pool = &self.pool;
        let bytes = bytes.to_vec();
        let result = py.detach(|| errors::catch(|| pool.install(|| sim.restore_bytes(&bytes))));
        match result {
            Ok(Err(why)) => Err(StepError::new_err(why)),
            Ok(Ok(r)) => {
                r.map_err(sim_error)?;
                self.poisoned = None;
                Ok(())
            }
            Err(text) => Err(errors::internal("restore", &text)),
        }
    }

    /// Pickling: the scene text, origin, thread count and a checkpoint; unpickling
    /// rebuilds the scene and restores the state (scene files it names, meshes and
    /// plugins, must be where ``origin`` says).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let this = slf.borrow();
        this.usable()?;
        let rebuild = py
            .import("deform._deform")?
            .getattr("_unpickle_simulation")?;
        let args = (
            this.scene_text.clone(),
            this.origin.clone(),
            this.pool.threads,
            PyBytes::new(py, &this.sim.checkpoint_bytes()),
        );
        PyTuple::new(py, [rebuild.into_any(), args.into_pyobject(py)?.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation({:?}, particles={}, t={} s, steps={}, tools={:?})",
            self.origin,
            self.sim.particles().len(),
            self.sim.time(),
            self.sim.steps(),
            self.sim.tool_names()
        )
    }
}

/// Rebuilds a pickled :class:`Simulation` (see ``Simulation.__reduce__``).
#[pyfunction]
#[pyo3(signature = (text, origin, threads, checkpoint))]
pub fn _unpickle_simulation(
    py: Python<'_>,
    text: String,
    origin: String,
    threads: Option<usize>,
    checkpoint: &[u8],
) -> PyResult<Simulation> {
    let mut sim = Simulation::build(text, origin, threads)?;
    sim.restore(py, checkpoint)?;
    Ok(sim)
}
