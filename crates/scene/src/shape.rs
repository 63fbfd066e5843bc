//! Shapes of bodies, colliders and probe regions: analytic solids, and (colliders
//! only) triangle meshes through their signed distance field.

use std::path::PathBuf;
use std::sync::Arc;

use deform_core::collider::{MeshSdf, TriangleMesh};

/// A solid shape in world coordinates, m.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Axis-aligned box `min ≤ x ≤ max`.
    Box {
        /// Lower corner, m.
        min: [f64; 3],
        /// Upper corner, m.
        max: [f64; 3],
    },
    /// Ball of radius `radius` about `center`.
    Sphere {
        /// Centre, m.
        center: [f64; 3],
        /// Radius, m.
        radius: f64,
    },
    /// Solid circular cylinder centred on `center`, its axis along the unit vector
    /// `axis`, total length `length`.
    Cylinder {
        /// Centre of the axis segment, m.
        center: [f64; 3],
        /// Unit axis direction.
        axis: [f64; 3],
        /// Radius, m.
        radius: f64,
        /// Length along the axis, m.
        length: f64,
    },
    /// Solid torus about `center` with symmetry axis `axis` (unit): the points within
    /// `minor_radius` of the circle of radius `major_radius` in the plane normal to `axis`.
    Torus {
        /// Centre, m.
        center: [f64; 3],
        /// Unit symmetry axis.
        axis: [f64; 3],
        /// Radius of the centre circle of the tube, m.
        major_radius: f64,
        /// Radius of the tube, m.
        minor_radius: f64,
    },
    /// Half-space `(x − point)·normal ≤ 0` (the solid side is opposite the unit
    /// `normal`); for colliders only (unbounded).
    HalfSpace {
        /// A point on the boundary plane, m.
        point: [f64; 3],
        /// Unit outward normal.
        normal: [f64; 3],
    },
    /// A triangle mesh read from an OBJ or STL file (colliders only). The file's
    /// coordinates, multiplied by `scale`, are the tool's local frame; the mesh's own
    /// origin (the file's (0, 0, 0)) sits at `position`, and is the reference point
    /// that keyframes move and that torques are reported about.
    Mesh {
        /// The file, as resolved against the scene file's folder.
        file: PathBuf,
        /// World position of the mesh's origin at t = 0, m.
        position: [f64; 3],
        /// Scale factor per axis applied to the file's coordinates (> 0).
        scale: [f64; 3],
        /// The scaled mesh, in its local frame, m.
        mesh: Arc<TriangleMesh>,
        /// Its signed distance field (local frame), sampled when the scene is loaded.
        sdf: Arc<MeshSdf>,
    },
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Shape {
    /// Whether the point `p` (m) is inside or on the boundary.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        match *self {
            Shape::Box { min, max } => (0..3).all(|d| p[d] >= min[d] && p[d] <= max[d]),
            Shape::Sphere { center, radius } => {
                let r = sub(p, center);
                dot(r, r) <= radius * radius
            }
            Shape::Cylinder {
                center,
                axis,
                radius,
                length,
            } => {
                let r = sub(p, center);
                let a = dot(r, axis);
                let radial2 = dot(r, r) - a * a;
                a.abs() <= 0.5 * length && radial2 <= radius * radius
            }
            Shape::Torus {
                center,
                axis,
                major_radius,
                minor_radius,
            } => {
                let r = sub(p, center);
                let a = dot(r, axis);
                let radial = (dot(r, r) - a * a).max(0.0).sqrt();
                let d = radial - major_radius;
                d * d + a * a <= minor_radius * minor_radius
            }
            Shape::HalfSpace { point, normal } => dot(sub(p, point), normal) <= 0.0,
            Shape::Mesh {
                position, ref sdf, ..
            } => sdf.signed_distance(&sub(p, position).into()).0 <= 0.0,
        }
    }

    /// Axis-aligned bounding box `(min, max)`, m; `None` for a half-space.
    pub fn bounding_box(&self) -> Option<([f64; 3], [f64; 3])> {
        // Half-extent along world axis d of a disc of radius r normal to `axis`:
        // r sqrt(1 − axis_d²).
        let disc = |axis: [f64; 3], r: f64, d: usize| r * (1.0 - axis[d] * axis[d]).max(0.0).sqrt();
        match *self {
            Shape::Box { min, max } => Some((min, max)),
            Shape::Sphere { center, radius } => {
                Some((center.map(|c| c - radius), center.map(|c| c + radius)))
            }
            Shape::Cylinder {
                center,
                axis,
                radius,
                length,
            } => {
                let h: [f64; 3] =
                    std::array::from_fn(|d| 0.5 * length * axis[d].abs() + disc(axis, radius, d));
                Some((
                    std::array::from_fn(|d| center[d] - h[d]),
                    std::array::from_fn(|d| center[d] + h[d]),
                ))
            }
            Shape::Torus {
                center,
                axis,
                major_radius,
                minor_radius,
            } => {
                let h: [f64; 3] =
                    std::array::from_fn(|d| disc(axis, major_radius, d) + minor_radius);
                Some((
                    std::array::from_fn(|d| center[d] - h[d]),
                    std::array::from_fn(|d| center[d] + h[d]),
                ))
            }
            Shape::HalfSpace { .. } => None,
            Shape::Mesh {
                position, ref mesh, ..
            } => {
                let (lo, hi) = mesh.bounds();
                Some((
                    std::array::from_fn(|d| position[d] + lo[d]),
                    std::array::from_fn(|d| position[d] + hi[d]),
                ))
            }
        }
    }

    /// The shape's reference point (box and torus centre, …; a half-space's `point`; a
    /// mesh's origin placed at `position`), m:
    /// the point kinematic motion rotates about and keyframes place.
    pub fn reference_point(&self) -> [f64; 3] {
        match *self {
            Shape::Box { min, max } => std::array::from_fn(|d| 0.5 * (min[d] + max[d])),
            Shape::Sphere { center, .. }
            | Shape::Cylinder { center, .. }
            | Shape::Torus { center, .. } => center,
            Shape::HalfSpace { point, .. } => point,
            Shape::Mesh { position, .. } => position,
        }
    }

    /// Volume, m³ (infinite for a half-space).
    pub fn volume(&self) -> f64 {
        use std::f64::consts::PI;
        match *self {
            Shape::Box { min, max } => (0..3).map(|d| max[d] - min[d]).product(),
            Shape::Sphere { radius, .. } => 4.0 / 3.0 * PI * radius.powi(3),
            Shape::Cylinder { radius, length, .. } => PI * radius * radius * length,
            Shape::Torus {
                major_radius,
                minor_radius,
                ..
            } => 2.0 * PI * PI * major_radius * minor_radius * minor_radius,
            Shape::HalfSpace { .. } => f64::INFINITY,
            Shape::Mesh { ref mesh, .. } => mesh.volume(),
        }
    }

    /// Thickness of the thinnest part, m: a box's smallest side, a ball's diameter, a
    /// cylinder's smaller of diameter and length, a torus's tube diameter; `None` for a
    /// half-space or a mesh (colliders only).
    pub fn thinnest(&self) -> Option<f64> {
        match *self {
            Shape::Box { min, max } => (0..3).map(|d| max[d] - min[d]).min_by(f64::total_cmp),
            Shape::Sphere { radius, .. } => Some(2.0 * radius),
            Shape::Cylinder { radius, length, .. } => Some((2.0 * radius).min(length)),
            Shape::Torus { minor_radius, .. } => Some(2.0 * minor_radius),
            Shape::HalfSpace { .. } | Shape::Mesh { .. } => None,
        }
    }

    /// The shape's kind as the scene file spells it.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Shape::Box { .. } => "box",
            Shape::Sphere { .. } => "sphere",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Torus { .. } => "torus",
            Shape::HalfSpace { .. } => "half-space",
            Shape::Mesh { .. } => "mesh",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn containment_and_bounds() {
        let t = Shape::Torus {
            center: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            major_radius: 1.0,
            minor_radius: 0.2,
        };
        assert!(t.contains([1.0, 0.0, 0.0]) && t.contains([0.0, -1.1, 0.1]));
        assert!(!t.contains([0.0, 0.0, 0.0]) && !t.contains([1.0, 0.0, 0.25]));
        let (lo, hi) = t.bounding_box().unwrap();
        assert_eq!((lo, hi), ([-1.2, -1.2, -0.2], [1.2, 1.2, 0.2]));
        let c = Shape::Cylinder {
            center: [0.0; 3],
            axis: [1.0, 0.0, 0.0],
            radius: 0.5,
            length: 2.0,
        };
        assert!(
            c.contains([0.99, 0.3, 0.3])
                && !c.contains([1.01, 0.0, 0.0])
                && !c.contains([0.0, 0.4, 0.4])
        );
        assert_eq!(
            c.bounding_box().unwrap(),
            ([-1.0, -0.5, -0.5], [1.0, 0.5, 0.5])
        );
        let h = Shape::HalfSpace {
            point: [0.0, 0.1, 0.0],
            normal: [0.0, 1.0, 0.0],
        };
        assert!(h.contains([5.0, 0.0, 5.0]) && !h.contains([0.0, 0.2, 0.0]));
    }
}
