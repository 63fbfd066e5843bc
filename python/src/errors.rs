//! deform's Python exceptions and the one place Rust errors and panics become them.
//!
//! | exception | raised for |
//! |---|---|
//! | `SceneError` | a scene that cannot be read, parsed, validated or built (located `file:line:column`) |
//! | `MaterialError` | a material model or parameter the registry rejects (in a scene: located at the key) |
//! | `StepError` | a call the simulation cannot carry out: a failed step or run, a tool it does not have, a non-finite command, a checkpoint that is not its own |
//! | `InternalError` | a Rust panic (a bug): caught, never an aborted interpreter |
//!
//! All four derive from `DeformError` (an `Exception`). The message is the command
//! line's `error: …` line without its `error: ` prefix: the error and its `source()`
//! chain joined by `: ` (`deform_cli::CliError::report`).

use std::any::Any;
use std::error::Error;
use std::panic::{catch_unwind, AssertUnwindSafe};

use deform_cli::CliError;
use deform_mpm::scene::SceneBuildError;
use deform_mpm::MpmError;
use deform_scene::SceneError as CoreSceneError;
use deform_sim::SimError;
use pyo3::exceptions::{PyException, PyOSError};
use pyo3::PyErr;

pyo3::create_exception!(
    deform,
    DeformError,
    PyException,
    "Base class of every error deform raises."
);
pyo3::create_exception!(
    deform,
    SceneError,
    DeformError,
    "A scene that cannot be read, parsed, validated or built; the message starts with \
     `file:line:column` where the scene has a location."
);
pyo3::create_exception!(
    deform,
    MaterialError,
    DeformError,
    "A material model or parameter that the registry rejects (unknown model, unknown \
     parameter, value out of range); located at the key for scene files."
);
pyo3::create_exception!(
    deform,
    StepError,
    DeformError,
    "A call the simulation cannot carry out: a step or run that failed (non-finite \
     state, inversion, particle out of the domain, unstable dt), an unknown tool, a \
     non-finite command, a checkpoint of another scene or a corrupt one."
);
pyo3::create_exception!(
    deform,
    InternalError,
    DeformError,
    "A Rust panic inside deform (a bug: please report it with the message). The \
     interpreter goes on; a Simulation that panicked must be restored from a checkpoint."
);

/// Which Python exception an error becomes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `deform.SceneError`.
    Scene,
    /// `deform.MaterialError`.
    Material,
    /// `deform.StepError`.
    Step,
    /// `OSError` (files).
    Io,
}

/// The error and its `source()` chain joined by `: `, as the command line prints it.
pub fn message(e: &(dyn Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(&format!(": {c}"));
        cur = c.source();
    }
    s
}

/// Builds the exception of `kind` with `msg`.
pub fn raise(kind: Kind, msg: String) -> PyErr {
    match kind {
        Kind::Scene => SceneError::new_err(msg),
        Kind::Material => MaterialError::new_err(msg),
        Kind::Step => StepError::new_err(msg),
        Kind::Io => PyOSError::new_err(msg),
    }
}

fn scene_kind(e: &CoreSceneError) -> Kind {
    match e {
        CoreSceneError::Material { .. } => Kind::Material,
        _ => Kind::Scene,
    }
}

fn mpm_kind(e: &MpmError) -> Kind {
    match e {
        MpmError::InvalidMaterial { .. } => Kind::Material,
        _ => Kind::Scene,
    }
}

fn build_kind(e: &SceneBuildError) -> Kind {
    match e {
        SceneBuildError::Scene(s) => scene_kind(s),
        SceneBuildError::Solver { error, .. } => mpm_kind(error),
        _ => Kind::Scene,
    }
}

/// Classifies bad input of any origin: a material error anywhere in it makes it a
/// `MaterialError`, anything else is a `SceneError`.
fn input_kind(e: &(dyn Error + 'static)) -> Kind {
    if let Some(s) = e.downcast_ref::<CoreSceneError>() {
        scene_kind(s)
    } else if let Some(b) = e.downcast_ref::<SceneBuildError>() {
        build_kind(b)
    } else if let Some(m) = e.downcast_ref::<MpmError>() {
        mpm_kind(m)
    } else if e
        .downcast_ref::<deform_core::material::MaterialError>()
        .is_some()
    {
        Kind::Material
    } else {
        Kind::Scene
    }
}

/// A `deform-sim` error as a Python exception.
pub fn sim_error(e: SimError) -> PyErr {
    let kind = match &e {
        SimError::Scene(s) => scene_kind(s),
        SimError::Solver(m) => mpm_kind(m),
        SimError::Build(b) => build_kind(b),
        SimError::Mesh(_) => Kind::Scene,
        SimError::Io { .. } => Kind::Io,
        SimError::Step(_)
        | SimError::NoTool { .. }
        | SimError::BadCommand(_)
        | SimError::Checkpoint(_)
        | SimError::SceneMismatch { .. } => Kind::Step,
    };
    raise(kind, message(&e))
}

/// A command-line error as a Python exception: bad input (exit code 2) is a
/// `SceneError` or `MaterialError`, a run that started and failed (exit code 1) a
/// `StepError`.
pub fn cli_error(e: CliError) -> PyErr {
    let (kind, text) = match &e {
        CliError::Input(inner) => (input_kind(inner.as_ref()), message(inner.as_ref())),
        CliError::Run(inner) => (Kind::Step, message(inner.as_ref())),
    };
    raise(kind, text)
}

/// The text of a panic payload.
pub fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}

/// Runs `f`, turning a Rust panic (also one in a rayon worker, which rayon re-raises
/// on the calling thread) into `Err(text)`.
pub fn catch<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| panic_text(p.as_ref()))
}

/// The `InternalError` of a caught panic in `what`.
pub fn internal(what: &str, text: &str) -> PyErr {
    InternalError::new_err(format!(
        "internal error (Rust panic) in {what}: {text}; this is a bug in deform, please report it"
    ))
}

/// Runs `f` with panics caught: `f`'s own error, or an `InternalError`.
pub fn guarded<T>(what: &str, f: impl FnOnce() -> Result<T, PyErr>) -> Result<T, PyErr> {
    catch(f).unwrap_or_else(|text| Err(internal(what, &text)))
}
