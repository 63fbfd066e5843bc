//! Rigid colliders shared by the MPM and SPH solvers: geometry ([`Shape`]), kinematics
//! ([`Motion`]), and the velocity projection a grid node (or particle) in contact gets
//! ([`Boundary`], Coulomb friction).
//!
//! Everything here is `f64` and SI. A collider is a rigid solid with a pose (position
//! of its local origin, orientation as a unit quaternion) that is static, moves with a
//! constant linear and angular velocity, or follows keyframes. Once per step the solver
//! evaluates a [`ColliderState`] at the step's time; per node it asks
//! [`ColliderState::contact`] whether the point is inside the solid (signed distance
//! φ ≤ 0) and, if so, projects the node velocity with [`project_velocity`].
//!
//! Conventions: the material may not move *into* the solid. With the outward normal n
//! of the solid at the point, the collider's velocity v_c there and the relative velocity
//! v_r = v − v_c, v_n = v_r·n:
//! * `Sticky`: v ← v_c;
//! * `Slip`: the normal part is removed always (v_r ← v_r − v_n n), then friction;
//! * `Separate`: if v_n < 0 as `Slip`, otherwise unchanged (the material may leave).
//!
//! Coulomb friction with coefficient μ on the tangential part v_t after the normal part
//! −v_n was removed: v_t ← v_t max(0, 1 + μ v_n / |v_t|) (Stomakhin et al. 2013, "A
//! material point method for snow simulation", §8).

pub mod mesh;
mod motion;
pub mod sdf;
mod shape;

pub use mesh::{MeshError, TriangleMesh};
pub use motion::{Keyframe, Motion, Pose};
pub use sdf::MeshSdf;
pub use shape::Shape;

use nalgebra::{UnitQuaternion, Vector3};

/// How the material interacts with a collider surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Boundary {
    /// The material takes the collider's velocity (no slip, no separation).
    #[default]
    Sticky,
    /// The normal relative velocity is removed; tangential motion with Coulomb friction.
    Slip,
    /// Like `Slip` when approaching, free when separating.
    Separate,
}

/// A rigid collider.
#[derive(Clone, Debug, PartialEq)]
pub struct Collider {
    /// Name, used for output columns (`<name>_fx` …).
    pub name: String,
    /// Geometry in the collider's local frame.
    pub shape: Shape,
    /// How the pose evolves in time.
    pub motion: Motion,
    /// Contact condition.
    pub boundary: Boundary,
    /// Coulomb friction coefficient μ ≥ 0 (dimensionless; unused for `Sticky`).
    pub friction: f64,
    /// Point about which the torque is reported, in the collider's local frame, m
    /// (a robot's wrist sensor). Default: the local origin.
    pub reference_point: [f64; 3],
}

impl Collider {
    /// A static collider at `position` with identity orientation, sticky, no friction.
    pub fn new_static(name: impl Into<String>, shape: Shape, position: [f64; 3]) -> Self {
        Self {
            name: name.into(),
            shape,
            motion: Motion::Static {
                pose: Pose::at(position),
            },
            boundary: Boundary::Sticky,
            friction: 0.0,
            reference_point: [0.0; 3],
        }
    }

    /// Sets the boundary condition and friction coefficient (builder style).
    pub fn with_boundary(mut self, boundary: Boundary, friction: f64) -> Self {
        self.boundary = boundary;
        self.friction = friction;
        self
    }

    /// Pose, linear and angular velocity at time `t` (s).
    pub fn state(&self, t: f64) -> ColliderState {
        let (pose, linear_velocity, angular_velocity) = self.motion.evaluate(t);
        let shape = self.shape.prepared();
        let bounds = shape.local_bounds().map(|(centre, half)| {
            // The rotated local box: centre R c + p, half extents Σ_j |R_ij| e_j, padded
            // by a relative 1e-9 so that rounding never moves a face inward.
            let r = pose.orientation.to_rotation_matrix();
            let c = pose.position + r * centre;
            let e = r.matrix().abs() * half;
            let pad = 1e-9 * (e.amax() + c.amax()) + f64::MIN_POSITIVE;
            (
                std::array::from_fn(|d| c[d] - e[d] - pad),
                std::array::from_fn(|d| c[d] + e[d] + pad),
            )
        });
        ColliderState {
            shape,
            bounds,
            rotation_inv: pose.orientation.inverse(),
            reference: pose.position + pose.orientation * Vector3::from(self.reference_point),
            pose,
            linear_velocity,
            angular_velocity,
            boundary: self.boundary,
            friction: self.friction,
        }
    }

    /// Checks the parameters: finite values, positive sizes, μ ≥ 0, keyframes ordered.
    pub fn validate(&self) -> Result<(), ColliderError> {
        self.shape
            .validate()
            .map_err(|why| ColliderError::new(&self.name, why))?;
        self.motion
            .validate()
            .map_err(|why| ColliderError::new(&self.name, why))?;
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(ColliderError::new(
                &self.name,
                format!("friction must be finite and ≥ 0, got {}", self.friction),
            ));
        }
        if !self.reference_point.iter().all(|x| x.is_finite()) {
            return Err(ColliderError::new(
                &self.name,
                "reference_point must be finite".into(),
            ));
        }
        Ok(())
    }
}

/// An invalid collider description.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("collider `{name}`: {why}")]
pub struct ColliderError {
    /// Collider name.
    pub name: String,
    /// What is wrong.
    pub why: String,
}

impl ColliderError {
    fn new(name: &str, why: String) -> Self {
        Self {
            name: name.into(),
            why,
        }
    }
}

/// A collider evaluated at one instant: what the per-node contact test needs.
#[derive(Clone, Debug, PartialEq)]
pub struct ColliderState {
    /// Pose at that instant.
    pub pose: Pose,
    /// Velocity of the local origin, m/s.
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity (world frame), rad/s.
    pub angular_velocity: Vector3<f64>,
    /// Contact condition.
    pub boundary: Boundary,
    /// Coulomb coefficient.
    pub friction: f64,
    /// Torque reference point in world coordinates, m.
    pub reference: Vector3<f64>,
    shape: Shape,
    rotation_inv: UnitQuaternion<f64>,
    /// World-frame box (low, high corners, m) that holds the solid at this instant;
    /// `None` when it is unbounded.
    bounds: Option<([f64; 3], [f64; 3])>,
}

/// A point inside a collider: outward surface normal and the collider's velocity there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Signed distance (≤ 0 inside), m.
    pub distance: f64,
    /// Outward unit normal of the solid (world frame).
    pub normal: Vector3<f64>,
    /// Velocity of the collider's material point at the query point, m/s.
    pub velocity: Vector3<f64>,
}

impl ColliderState {
    /// Whether world point `x` is certainly farther than `margin` (m, ≥ 0) from the
    /// solid: outside its bounding box grown by `margin`. A cheap test to skip
    /// [`Self::signed_distance`], whose φ is then > `margin`.
    #[inline]
    pub fn is_far(&self, x: &Vector3<f64>, margin: f64) -> bool {
        match &self.bounds {
            None => false,
            Some((lo, hi)) => (0..3).any(|d| x[d] < lo[d] - margin || x[d] > hi[d] + margin),
        }
    }

    /// Signed distance and outward normal (world frame) at world point `x`.
    pub fn signed_distance(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let local = self.rotation_inv * (x - self.pose.position);
        let (phi, n_local) = self.shape.signed_distance(&local);
        (phi, self.pose.orientation * n_local)
    }

    /// Velocity of the collider's material point at world point `x`, m/s.
    pub fn velocity_at(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.linear_velocity + self.angular_velocity.cross(&(x - self.pose.position))
    }

    /// `Some(contact)` when `x` is inside the solid or on its surface (φ ≤ 0).
    #[inline]
    pub fn contact(&self, x: &Vector3<f64>) -> Option<Contact> {
        if self.is_far(x, 0.0) {
            return None;
        }
        let (distance, normal) = self.signed_distance(x);
        (distance <= 0.0).then(|| Contact {
            distance,
            normal,
            velocity: self.velocity_at(x),
        })
    }

    /// The projected velocity of material moving at `v` at a contact point.
    #[inline]
    pub fn project(&self, v: &Vector3<f64>, contact: &Contact) -> Vector3<f64> {
        project_velocity(
            self.boundary,
            self.friction,
            v,
            &contact.velocity,
            &contact.normal,
        )
    }
}

/// Projects velocity `v` of material in contact with a surface of outward normal `n`
/// moving at `v_c` (see the module docs for the rules).
#[inline]
pub fn project_velocity(
    boundary: Boundary,
    friction: f64,
    v: &Vector3<f64>,
    v_c: &Vector3<f64>,
    n: &Vector3<f64>,
) -> Vector3<f64> {
    if boundary == Boundary::Sticky {
        return *v_c;
    }
    let vr = v - v_c;
    let vn = vr.dot(n);
    if boundary == Boundary::Separate && vn >= 0.0 {
        return *v;
    }
    let vt = vr - n * vn;
    let vt_norm = vt.norm();
    let vt = if friction > 0.0 && vt_norm > 0.0 {
        // vn ≤ 0 for an approaching contact; a separating one under `Slip` has no friction.
        let scale = (1.0 + friction * vn.min(0.0) / vt_norm).max(0.0);
        vt * scale
    } else {
        vt
    };
    vt + v_c
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn projection_rules() {
        let n = v(0.0, 1.0, 0.0);
        let zero = Vector3::zeros();
        let down = v(1.0, -2.0, 0.0);
        assert_eq!(
            project_velocity(Boundary::Sticky, 0.0, &down, &zero, &n),
            zero
        );
        assert_eq!(
            project_velocity(Boundary::Slip, 0.0, &down, &zero, &n),
            v(1.0, 0.0, 0.0)
        );
        assert_eq!(
            project_velocity(Boundary::Separate, 0.0, &down, &zero, &n),
            v(1.0, 0.0, 0.0)
        );
        let up = v(1.0, 2.0, 0.0);
        assert_eq!(
            project_velocity(Boundary::Separate, 0.3, &up, &zero, &n),
            up
        );
        assert_eq!(
            project_velocity(Boundary::Slip, 0.0, &up, &zero, &n),
            v(1.0, 0.0, 0.0)
        );
        // Coulomb: |Δv_t| = μ |v_n| until the tangential part stops.
        let p = project_velocity(Boundary::Separate, 0.25, &down, &zero, &n);
        assert!((p - v(0.5, 0.0, 0.0)).norm() < 1e-15);
        let p = project_velocity(Boundary::Separate, 1.0, &down, &zero, &n);
        assert_eq!(p, zero);
        // Relative to a moving surface.
        let vc = v(0.0, 1.0, 0.0);
        assert_eq!(
            project_velocity(Boundary::Slip, 0.0, &v(2.0, 0.0, 0.0), &vc, &n),
            v(2.0, 1.0, 0.0)
        );
    }

    /// The bounding-box reject never skips a point the solid reaches: wherever
    /// `is_far(x, margin)` holds, φ(x) > margin, for every shape under a rotated pose
    /// (the mesh through its sampled field); and it does reject far points.
    #[test]
    fn the_bounding_box_reject_is_conservative() {
        let mesh = TriangleMesh::cuboid([0.03, 0.01, 0.02]);
        let shapes = [
            Shape::Box {
                half_extents: [0.03, 0.01, 0.02],
            },
            Shape::Sphere { radius: 0.02 },
            Shape::Cylinder {
                radius: 0.01,
                half_height: 0.03,
                axis: [1.0, 2.0, 0.5],
            },
            Shape::Mesh {
                sdf: Arc::new(MeshSdf::from_mesh(&mesh, 0.004, 0.008).unwrap()),
            },
            Shape::HalfSpace {
                normal: [0.0, 1.0, 0.0],
            },
        ];
        let pose = Pose::new([0.1, -0.05, 0.02], {
            let q = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1);
            [q.w, q.i, q.j, q.k]
        });
        // A fixed pseudo-random sequence of points around the pose.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for shape in shapes {
            let bounded = !matches!(shape, Shape::HalfSpace { .. });
            let c = Collider {
                name: "c".into(),
                shape,
                motion: Motion::Static { pose },
                boundary: Boundary::Slip,
                friction: 0.0,
                reference_point: [0.0; 3],
            }
            .state(0.0);
            let (mut far, mut tested) = (0, 0);
            for _ in 0..20_000 {
                let x = pose.position + v(next() - 0.5, next() - 0.5, next() - 0.5) * 0.16;
                for margin in [0.0, 0.003] {
                    tested += 1;
                    if c.is_far(&x, margin) {
                        far += 1;
                        let (phi, _) = c.signed_distance(&x);
                        assert!(phi > margin, "{:?}: φ = {phi} at {x:?}", c.shape);
                    }
                }
            }
            if bounded {
                assert!(far > tested / 2, "{:?}: only {far} of {tested}", c.shape);
            } else {
                assert_eq!(far, 0);
            }
        }
    }

    #[test]
    fn rotating_collider_velocity_field() {
        let c = Collider {
            name: "spin".into(),
            shape: Shape::Sphere { radius: 1.0 },
            motion: Motion::Constant {
                pose: Pose::at([1.0, 0.0, 0.0]),
                linear_velocity: [0.0, 0.0, 1.0],
                angular_velocity: [0.0, 0.0, 2.0],
            },
            boundary: Boundary::Sticky,
            friction: 0.0,
            reference_point: [0.0; 3],
        };
        c.validate().unwrap();
        let s = c.state(0.5);
        assert!((s.pose.position - v(1.0, 0.0, 0.5)).norm() < 1e-15);
        let u = s.velocity_at(&v(1.5, 0.0, 0.5));
        assert!((u - v(0.0, 1.0, 1.0)).norm() < 1e-14);
        let ct = s.contact(&v(1.5, 0.0, 0.5)).unwrap();
        assert!((ct.distance + 0.5).abs() < 1e-14);
        assert!((ct.normal - v(1.0, 0.0, 0.0)).norm() < 1e-14);
        assert!(s.contact(&v(2.5, 0.0, 0.5)).is_none());
    }
}
