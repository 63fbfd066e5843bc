//! Shared helpers of the MPM tests.
#![allow(dead_code)]

/// The lattice points `(i + ½) h` (every axis, origin 0) inside the box `[lo, hi]`, x
/// outermost: the scene crate's sampling of a box (`deform_scene::sampling`).
pub fn lattice_box(lo: [f64; 3], hi: [f64; 3], h: f64) -> Vec<[f64; 3]> {
    let cube = deform_scene::Shape::Box { min: lo, max: hi };
    deform_scene::sampling::lattice_points(&cube, [0.0; 3], h, [1; 3])
}
