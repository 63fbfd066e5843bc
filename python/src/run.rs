//! `deform.run(scene, out=...)`: `deform run` from Python, the same function the
//! command line calls (`deform_cli::commands::run::run_scene`), so it writes the same
//! frames, `series.csv` and `summary.json`. The run goes on a thread of its own while
//! the calling thread waits with the GIL released and checks for Ctrl-C every 50 ms
//! (a KeyboardInterrupt stops the run at the next step, which writes its last frame
//! and summary, as Ctrl-C does for the command line).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use deform_cli::commands::run::{run_scene, RunArgs};
use pyo3::prelude::*;

use crate::errors;

/// Runs a scene file to its end time, like ``deform run SCENE --out OUT``, and
/// returns the contents of ``summary.json`` as a dict.
///
/// ``out``: output directory (default: the scene's ``[output] dir``, else
/// ``output/<scene name>``). ``threads``: worker threads (default: the scene's
/// ``threads``, else all cores). ``checkpoint_every`` (simulated s) and ``resume``
/// (a checkpoint file) as the command line's ``--checkpoint-every`` and ``--resume``.
/// ``quiet=False`` prints the command line's progress lines.
///
/// Raises :class:`SceneError` / :class:`MaterialError` for bad input (where the
/// command line exits with code 2) and :class:`StepError` for a run that started
/// and failed (exit code 1), with the command line's message.
// `..Default::default()` keeps this call valid when `deform run` gains options.
#[allow(clippy::needless_update)]
#[pyfunction]
#[pyo3(signature = (scene, out=None, *, threads=None, checkpoint_every=None, resume=None, quiet=true))]
pub fn run(
    py: Python<'_>,
    scene: PathBuf,
    out: Option<PathBuf>,
    threads: Option<usize>,
    checkpoint_every: Option<f64>,
    resume: Option<PathBuf>,
    quiet: bool,
) -> PyResult<Py<PyAny>> {
    let args = RunArgs {
        scene: Some(scene),
        out,
        threads,
        quiet,
        checkpoint_every,
        resume,
        ..Default::default()
    };
    let interrupted = AtomicBool::new(false);
    let mut keyboard: Option<PyErr> = None;
    let result = std::thread::scope(|s| {
        let worker = s.spawn(|| errors::catch(|| run_scene(args, &interrupted)));
        while !worker.is_finished() {
            py.detach(|| std::thread::sleep(Duration::from_millis(50)));
            if keyboard.is_none() {
                if let Err(e) = py.check_signals() {
                    keyboard = Some(e);
                    interrupted.store(true, Ordering::SeqCst);
                }
            }
        }
        worker.join()
    });
    if let Some(e) = keyboard {
        return Err(e);
    }
    let summary = match result {
        Ok(Ok(r)) => r.map_err(errors::cli_error)?,
        Ok(Err(text)) => return Err(errors::internal("deform.run", &text)),
        Err(_) => return Err(errors::internal("deform.run", "the run thread died")),
    };
    let json = serde_json::to_string(&summary)
        .map_err(|e| errors::internal("deform.run", &format!("summary to JSON: {e}")))?;
    Ok(py.import("json")?.call_method1("loads", (json,))?.unbind())
}
