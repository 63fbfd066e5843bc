//! Particle columns as NumPy arrays.
//!
//! The MPM solver stores particles struct-of-arrays and re-orders them by grid block
//! every few steps (`Particles::ids()` maps a storage slot to the particle's index,
//! its position in the order the scene's bodies sampled them). Every array here is a
//! **new, C-contiguous copy in particle-index order**: row `i` is particle `i` for the
//! whole run, whatever the storage order, and the array stays valid (and unchanged)
//! after later steps. A view could not offer either: the re-ordering swaps the
//! columns' buffers. One copy costs N × 24 bytes for a vector column (19,405 dough
//! particles: 0.47 MB), a few hundred µs at most, against milliseconds per step.

use deform_mpm::Particles;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;

/// (N, 3) float64 of a vector column, row = particle index.
pub fn vectors<'py>(
    py: Python<'py>,
    p: &Particles<f64>,
    column: &[deform_core::Vec3<f64>],
) -> Bound<'py, PyArray2<f64>> {
    let mut out = Array2::<f64>::zeros((p.len(), 3));
    for (slot, &id) in p.ids().iter().enumerate() {
        let v = &column[slot];
        let mut row = out.row_mut(id as usize);
        row[0] = v.x;
        row[1] = v.y;
        row[2] = v.z;
    }
    out.into_pyarray(py)
}

/// (N, 3, 3) float64 of the elastic deformation gradients: `F[i, r, c]` is row r,
/// column c of particle i's Fe.
pub fn matrices<'py>(py: Python<'py>, p: &Particles<f64>) -> Bound<'py, PyArray3<f64>> {
    let f = p.deformation_gradients();
    let mut out = Array3::<f64>::zeros((p.len(), 3, 3));
    for (slot, &id) in p.ids().iter().enumerate() {
        let m = &f[slot];
        for r in 0..3 {
            for c in 0..3 {
                out[[id as usize, r, c]] = m[(r, c)];
            }
        }
    }
    out.into_pyarray(py)
}

/// (N,) uint32 material index of each particle (into the scene's `[[material]]` list).
pub fn material_ids<'py>(py: Python<'py>, p: &Particles<f64>) -> Bound<'py, PyArray1<u32>> {
    let m = p.materials();
    let mut out = Array1::<u32>::zeros(p.len());
    for (slot, &id) in p.ids().iter().enumerate() {
        out[id as usize] = m[slot];
    }
    out.into_pyarray(py)
}

/// (3,) float64 from three values.
pub fn vec3<'py>(py: Python<'py>, v: [f64; 3]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &v)
}
