//! Collider geometry in the collider's local frame: signed distance φ (negative inside
//! the solid) and the outward unit normal ∇φ.

use std::sync::Arc;

use nalgebra::Vector3;

use super::sdf::MeshSdf;

/// A rigid solid, described in its local frame (origin = the collider's position).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// The solid half-space {x : n·x ≤ 0}: the plane through the origin with outward
    /// normal `normal` (need not be unit length; the material lives on the side it
    /// points to).
    HalfSpace {
        /// Outward normal.
        normal: [f64; 3],
    },
    /// Axis-aligned (in the local frame) box centred at the origin.
    Box {
        /// Half side lengths, m.
        half_extents: [f64; 3],
    },
    /// Ball centred at the origin.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// Capped cylinder centred at the origin.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Half of the length along the axis, m.
        half_height: f64,
        /// Axis direction (need not be unit length).
        axis: [f64; 3],
    },
    /// A triangle mesh, through its sampled signed distance field (mesh coordinates
    /// are the local frame; see [`super::sdf`]).
    Mesh {
        /// The field.
        sdf: Arc<MeshSdf>,
    },
}

impl Shape {
    /// Normalises directions once, so per-point queries don't.
    pub(crate) fn prepared(&self) -> Self {
        match *self {
            Shape::HalfSpace { normal } => Shape::HalfSpace {
                normal: unit(normal),
            },
            Shape::Cylinder {
                radius,
                half_height,
                axis,
            } => Shape::Cylinder {
                radius,
                half_height,
                axis: unit(axis),
            },
            ref s => s.clone(),
        }
    }

    /// Checks sizes and directions.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |name: &str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} must be finite and > 0, got {x}"))
            }
        };
        let dir = |name: &str, d: [f64; 3]| {
            let n = Vector3::from(d).norm();
            if n.is_finite() && n > 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "{name} must be a finite non-zero vector, got {d:?}"
                ))
            }
        };
        match *self {
            Shape::HalfSpace { normal } => dir("normal", normal),
            Shape::Box { half_extents } => {
                for h in half_extents {
                    pos("half_extents", h)?;
                }
                Ok(())
            }
            Shape::Sphere { radius } => pos("radius", radius),
            Shape::Cylinder {
                radius,
                half_height,
                axis,
            } => {
                pos("radius", radius)?;
                pos("half_height", half_height)?;
                dir("axis", axis)
            }
            Shape::Mesh { .. } => Ok(()),
        }
    }

    /// Signed distance (m, negative inside) and outward unit normal at local point `p`.
    /// Centre and half extents (m, local frame) of an axis-aligned box that holds the
    /// solid; `None` for the unbounded half-space. Directions must have been
    /// normalised ([`Shape::prepared`]).
    pub(crate) fn local_bounds(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        match *self {
            Shape::HalfSpace { .. } => None,
            Shape::Box { half_extents } => Some((Vector3::zeros(), half_extents.into())),
            Shape::Sphere { radius } => Some((Vector3::zeros(), Vector3::repeat(radius))),
            Shape::Cylinder {
                radius,
                half_height,
                axis,
            } => Some((
                Vector3::zeros(),
                Vector3::from(
                    axis.map(|a| a.abs() * half_height + radius * (1.0 - a * a).max(0.0).sqrt()),
                ),
            )),
            Shape::Mesh { ref sdf } => Some(sdf.bounds()),
        }
    }

    /// Directions must have been normalised ([`Shape::prepared`]).
    pub fn signed_distance(&self, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
        match *self {
            Shape::HalfSpace { normal } => {
                let n = Vector3::from(normal);
                (n.dot(p), n)
            }
            Shape::Sphere { radius } => {
                let r = p.norm();
                let n = if r > 0.0 { p / r } else { Vector3::y() };
                (r - radius, n)
            }
            Shape::Box { half_extents } => {
                let h = Vector3::from(half_extents);
                let q = p.abs() - h;
                let outside = q.map(|x| x.max(0.0));
                let on = outside.norm();
                if on > 0.0 {
                    let n = outside.component_mul(&p.map(sign)) / on;
                    (on, n)
                } else {
                    // Inside: distance to the nearest face.
                    let (axis, d) =
                        q.iter()
                            .enumerate()
                            .fold((0, f64::NEG_INFINITY), |(ba, bd), (a, &d)| {
                                if d > bd {
                                    (a, d)
                                } else {
                                    (ba, bd)
                                }
                            });
                    let mut n = Vector3::zeros();
                    n[axis] = sign(p[axis]);
                    (d, n)
                }
            }
            Shape::Cylinder {
                radius,
                half_height,
                axis,
            } => {
                let a = Vector3::from(axis);
                let h = a.dot(p);
                let radial = p - a * h;
                let r = radial.norm();
                let er = if r > 0.0 {
                    radial / r
                } else {
                    // any unit vector orthogonal to the axis
                    let t = if a.x.abs() < 0.9 {
                        Vector3::x()
                    } else {
                        Vector3::y()
                    };
                    (t - a * a.dot(&t)).normalize()
                };
                let dr = r - radius;
                let dh = h.abs() - half_height;
                let ea = a * sign(h);
                if dr > 0.0 && dh > 0.0 {
                    let d = (dr * dr + dh * dh).sqrt();
                    (d, (er * dr + ea * dh) / d)
                } else if dr > dh {
                    (dr, er)
                } else {
                    (dh, ea)
                }
            }
            Shape::Mesh { ref sdf } => sdf.signed_distance(p),
        }
    }
}

fn sign(x: f64) -> f64 {
    if x < 0.0 {
        -1.0
    } else {
        1.0
    }
}

fn unit(d: [f64; 3]) -> [f64; 3] {
    let v = Vector3::from(d);
    let n = v.norm();
    if n > 0.0 {
        (v / n).into()
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(s: Shape, p: [f64; 3], phi: f64, n: [f64; 3]) {
        let (d, g) = s.prepared().signed_distance(&Vector3::from(p));
        assert!(
            (d - phi).abs() < 1e-14,
            "{s:?} at {p:?}: φ = {d}, want {phi}"
        );
        assert!(
            (g - Vector3::from(n)).norm() < 1e-14,
            "{s:?} at {p:?}: n = {g}, want {n:?}"
        );
    }

    #[test]
    fn distances_and_normals() {
        check(
            Shape::HalfSpace {
                normal: [0.0, 2.0, 0.0],
            },
            [3.0, -0.5, 1.0],
            -0.5,
            [0.0, 1.0, 0.0],
        );
        check(
            Shape::Sphere { radius: 1.0 },
            [0.0, 0.0, 3.0],
            2.0,
            [0.0, 0.0, 1.0],
        );
        let b = Shape::Box {
            half_extents: [1.0, 2.0, 3.0],
        };
        check(b.clone(), [0.5, -1.9, 0.0], -0.1, [0.0, -1.0, 0.0]);
        check(b.clone(), [4.0, 6.0, 0.0], 5.0, [0.6, 0.8, 0.0]);
        check(b.clone(), [-1.5, 0.0, 0.0], 0.5, [-1.0, 0.0, 0.0]);
        let c = Shape::Cylinder {
            radius: 1.0,
            half_height: 2.0,
            axis: [0.0, 0.0, 5.0],
        };
        check(c.clone(), [0.5, 0.0, 0.0], -0.5, [1.0, 0.0, 0.0]);
        check(c.clone(), [0.0, 0.1, -1.9], -0.1, [0.0, 0.0, -1.0]);
        check(c.clone(), [0.0, 4.0, 6.0], 5.0, [0.0, 0.6, 0.8]);
    }

    #[test]
    fn validation() {
        assert!(Shape::Sphere { radius: -1.0 }.validate().is_err());
        assert!(Shape::HalfSpace { normal: [0.0; 3] }.validate().is_err());
        assert!(Shape::Box {
            half_extents: [1.0, f64::NAN, 1.0]
        }
        .validate()
        .is_err());
        assert!(Shape::Cylinder {
            radius: 1.0,
            half_height: 1.0,
            axis: [0.0, 1.0, 0.0]
        }
        .validate()
        .is_ok());
    }
}
