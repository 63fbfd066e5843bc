//! `deform._deform`: the extension module of the `deform` Python package
//! (`python/deform/`, which re-exports everything here; `docs/python.md`).
//!
//! * [`simulation`]: `deform.Simulation`, the `deform-sim` stepping API;
//! * [`run`], [`curves`], [`materials`]: `deform run`, `deform curves` and
//!   `deform materials` as functions, through the command line's own library;
//! * [`arrays`]: particle columns as NumPy arrays (copies, in particle-index order);
//! * [`errors`]: the exceptions, and panics caught at every entry point.
//!
//! Built with pyo3's stable ABI (abi3, CPython ≥ 3.9) by maturin (`python/pyproject.toml`).

mod arrays;
mod curves;
mod errors;
mod materials;
mod run;
mod simulation;

use pyo3::prelude::*;

/// Triggers a Rust panic on purpose, to test that panics become exceptions: `"call"`
/// panics on the calling thread, `"pool"` inside a rayon worker with the GIL released
/// (the path a panic in a step takes). Not part of the API.
#[pyfunction]
fn _panic_for_tests(py: Python<'_>, place: &str) -> PyResult<()> {
    errors::guarded("_panic_for_tests", || match place {
        "call" => panic!("deliberate panic on the calling thread"),
        "pool" => py.detach(|| {
            use rayon::prelude::*;
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(2)
                .build()
                .expect("pool");
            pool.install(|| {
                (0..64).into_par_iter().for_each(|i| {
                    if i == 37 {
                        panic!("deliberate panic in a worker thread");
                    }
                })
            });
            Ok(())
        }),
        other => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "place must be \"call\" or \"pool\", got {other:?}"
        ))),
    })
}

/// deform's native module; use it through ``import deform``.
#[pymodule]
fn _deform(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<simulation::Simulation>()?;
    m.add_function(wrap_pyfunction!(simulation::_unpickle_simulation, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(curves::curves, m)?)?;
    m.add_function(wrap_pyfunction!(materials::materials, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add("DeformError", py.get_type::<errors::DeformError>())?;
    m.add("SceneError", py.get_type::<errors::SceneError>())?;
    m.add("MaterialError", py.get_type::<errors::MaterialError>())?;
    m.add("StepError", py.get_type::<errors::StepError>())?;
    m.add("InternalError", py.get_type::<errors::InternalError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
