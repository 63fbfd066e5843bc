//! `deform.curves(model, params, mode, stretches)`: the homogeneous stress–stretch
//! curve of `deform curves`, for one material at given stretches. The law is created
//! by the command line's own `create_law` (same registry, same messages), the curve
//! by `deform_materials::curves::curve`.

use deform_cli::commands::curves::{create_law, MaterialArg};
use deform_materials::curves::{curve, Mode, StressMeasure};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::errors;
use deform_scene::plugin::LoadPlugins;

/// One `NAME=VALUE` assignment as `--param` takes it; a number is written in
/// shortest round-trip form, so the law receives exactly the Python float.
fn assignment(name: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    if value.is_instance_of::<PyString>() {
        let s: String = value.extract()?;
        return Ok(format!("{name}={s}"));
    }
    let x: f64 = value.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "parameter `{name}`: expected a number or a string, got {}",
            value.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })?;
    Ok(format!("{name}={x}"))
}

/// Stress of ``model`` with ``params`` (a dict, e.g. ``{"mu": 100.0, "lambda":
/// 27.78}``, ``{"plasticity": "von-mises", ...}``) at each of ``stretches`` in
/// homogeneous deformation ``mode`` (``"uniaxial"``, ``"equibiaxial"``, ``"planar"``
/// or ``"principal"``): a new float64 array of the nominal stress P11 (or the Cauchy
/// stress σ11 with ``stress="cauchy"``), Pa. A point without a solution (the lateral
/// solve fails) is NaN, where ``deform curves`` leaves the cell empty. ``plugins``:
/// material plugin libraries to load first (as ``--plugin``).
#[pyfunction]
#[pyo3(signature = (model, params, mode, stretches, *, stress="nominal", plugins=Vec::new()))]
pub fn curves<'py>(
    py: Python<'py>,
    model: String,
    params: &Bound<'py, PyDict>,
    mode: &str,
    stretches: Vec<f64>,
    stress: &str,
    plugins: Vec<std::path::PathBuf>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let mode: Mode = mode
        .parse()
        .map_err(|e| PyValueError::new_err(format!("{e}")))?;
    let measure: StressMeasure = stress
        .parse()
        .map_err(|e| PyValueError::new_err(format!("{e}")))?;
    let mut assignments = Vec::new();
    for (k, v) in params.iter() {
        let k: String = k.extract()?;
        assignments.push(assignment(&k, &v)?);
    }
    let arg = MaterialArg {
        name: model,
        params: assignments,
        label: None,
    };
    let values = errors::guarded("deform.curves", || {
        let mut registry = deform_materials::registry();
        for lib in &plugins {
            registry
                .load_plugin(lib)
                .map_err(|e| errors::raise(errors::Kind::Material, errors::message(&e)))?;
        }
        // Every error of create_law is about the model or its parameters.
        let law = create_law(&mut registry, 0, &arg).map_err(|e| {
            let line = e.report();
            let text = line.strip_prefix("error: ").unwrap_or(&line).to_string();
            errors::raise(errors::Kind::Material, text)
        })?;
        Ok(curve(law.as_ref(), mode, measure, &stretches))
    })?;
    let out: Vec<f64> = values.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect();
    Ok(PyArray1::from_vec(py, out))
}
