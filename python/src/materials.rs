//! `deform.materials()`: the model catalogue of `deform materials` as data.

use deform_core::material::ParamSpec;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn param<'py>(py: Python<'py>, p: &ParamSpec) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", p.name)?;
    d.set_item("unit", p.unit)?;
    d.set_item("doc", p.doc)?;
    d.set_item("default", p.default)?;
    d.set_item("min", p.min)?;
    d.set_item("min_inclusive", p.min_inclusive)?;
    d.set_item("max", p.max)?;
    d.set_item("max_inclusive", p.max_inclusive)?;
    d.set_item("range", p.range_text())?;
    Ok(d)
}

fn params<'py>(py: Python<'py>, ps: &[ParamSpec]) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for p in ps {
        l.append(param(py, p)?)?;
    }
    Ok(l)
}

/// Every material model, as ``deform materials`` lists them: a list of dicts with
/// ``kind`` (``"elastic"``: a model for ``model = NAME``; ``"plastic"``: a return map
/// for ``plasticity = NAME``, combinable with any elastic model), ``name``,
/// ``summary``, ``source``, ``params`` (each with ``name``, ``unit``, ``doc``,
/// ``default`` (None when required), ``min``/``max`` and whether they are
/// inclusive, and ``range`` as text), and for elastic models ``energy`` (Ψ in plain
/// text) and ``origin`` (``built-in`` or a plugin's path).
#[pyfunction]
pub fn materials(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let out = PyList::empty(py);
    for info in deform_materials::registry().infos() {
        let d = PyDict::new(py);
        d.set_item("kind", "elastic")?;
        d.set_item("name", &info.name)?;
        d.set_item("summary", &info.summary)?;
        d.set_item("energy", &info.energy)?;
        d.set_item("source", &info.source)?;
        d.set_item("origin", &info.origin)?;
        d.set_item("params", params(py, &info.params)?)?;
        out.append(d)?;
    }
    for p in deform_materials::plastic::infos() {
        let d = PyDict::new(py);
        d.set_item("kind", "plastic")?;
        d.set_item("name", p.name)?;
        d.set_item("summary", p.summary)?;
        d.set_item("source", p.source)?;
        d.set_item("params", params(py, &p.params)?)?;
        out.append(d)?;
    }
    Ok(out)
}
