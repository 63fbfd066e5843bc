//! Collider kinematics: static, constant linear + angular velocity, or keyframed pose
//! with linear interpolation of the position and spherical (slerp) interpolation of the
//! orientation.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Position of the collider's local origin and orientation of its local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// World position of the local origin, m.
    pub position: Vector3<f64>,
    /// Rotation from the local to the world frame.
    pub orientation: UnitQuaternion<f64>,
}

impl Pose {
    /// At `position` with identity orientation.
    pub fn at(position: [f64; 3]) -> Self {
        Self {
            position: position.into(),
            orientation: UnitQuaternion::identity(),
        }
    }

    /// From a position (m) and a quaternion `[w, x, y, z]` (normalised here).
    pub fn new(position: [f64; 3], orientation_wxyz: [f64; 4]) -> Self {
        let [w, x, y, z] = orientation_wxyz;
        Self {
            position: position.into(),
            orientation: UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        }
    }
}

/// A keyframe: the pose at `time`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Keyframe {
    /// Time, s.
    pub time: f64,
    /// Position of the local origin, m.
    pub position: [f64; 3],
    /// Orientation quaternion `[w, x, y, z]` (normalised when used).
    pub orientation: [f64; 4],
}

/// How a collider's pose evolves.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// Fixed pose.
    Static {
        /// The pose.
        pose: Pose,
    },
    /// Constant velocities: position p(t) = p₀ + v t, orientation q(t) = exp(ω t) q₀
    /// (ω in the world frame, about the moving local origin).
    Constant {
        /// Pose at t = 0.
        pose: Pose,
        /// Linear velocity of the local origin, m/s.
        linear_velocity: [f64; 3],
        /// Angular velocity, world frame, rad/s.
        angular_velocity: [f64; 3],
    },
    /// Piecewise-linear position and slerped orientation between keyframes (sorted by
    /// time); the pose is held (zero velocity) before the first and after the last.
    Keyframed {
        /// The keyframes, at least one, strictly increasing in time.
        keyframes: Vec<Keyframe>,
    },
}

impl Motion {
    /// Checks finiteness, unit orientations and keyframe order.
    pub fn validate(&self) -> Result<(), String> {
        let finite3 = |v: &[f64]| v.iter().all(|x| x.is_finite());
        // A pose's quaternion is used as a rotation unchecked: it must be unit (a pose
        // made by `Pose::new` is; one read back from a file might not be).
        let unit = |p: &Pose| {
            let q = p.orientation.quaternion();
            let n = q.norm();
            if n.is_finite() && (n - 1.0).abs() <= 1e-9 {
                Ok(())
            } else {
                Err(format!(
                    "orientation must be a unit quaternion, got [{}, {}, {}, {}] (norm {n})",
                    q.w, q.i, q.j, q.k
                ))
            }
        };
        match self {
            Motion::Static { pose } => {
                unit(pose)?;
                if finite3(pose.position.as_slice()) {
                    Ok(())
                } else {
                    Err("position must be finite".into())
                }
            }
            Motion::Constant {
                pose,
                linear_velocity,
                angular_velocity,
            } => {
                unit(pose)?;
                if finite3(pose.position.as_slice())
                    && finite3(linear_velocity)
                    && finite3(angular_velocity)
                {
                    Ok(())
                } else {
                    Err("position and velocities must be finite".into())
                }
            }
            Motion::Keyframed { keyframes } => {
                if keyframes.is_empty() {
                    return Err("keyframed motion needs at least one keyframe".into());
                }
                for k in keyframes {
                    let qn = Vector3::new(k.orientation[1], k.orientation[2], k.orientation[3])
                        .norm_squared()
                        + k.orientation[0].powi(2);
                    if !(k.time.is_finite()
                        && finite3(&k.position)
                        && finite3(&k.orientation)
                        && qn > 0.0)
                    {
                        return Err(format!(
                            "keyframe at t = {} has a non-finite or zero entry",
                            k.time
                        ));
                    }
                }
                for w in keyframes.windows(2) {
                    if w[1].time <= w[0].time {
                        return Err(format!(
                            "keyframe times must increase strictly ({} then {})",
                            w[0].time, w[1].time
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    /// Pose, linear velocity (m/s) and angular velocity (rad/s, world frame) at `t` (s).
    pub fn evaluate(&self, t: f64) -> (Pose, Vector3<f64>, Vector3<f64>) {
        match self {
            Motion::Static { pose } => (*pose, Vector3::zeros(), Vector3::zeros()),
            Motion::Constant {
                pose,
                linear_velocity,
                angular_velocity,
            } => {
                let v = Vector3::from(*linear_velocity);
                let w = Vector3::from(*angular_velocity);
                let p = Pose {
                    position: pose.position + v * t,
                    orientation: UnitQuaternion::from_scaled_axis(w * t) * pose.orientation,
                };
                (p, v, w)
            }
            Motion::Keyframed { keyframes } => {
                let pose_of = |k: &Keyframe| Pose::new(k.position, k.orientation);
                let first = &keyframes[0];
                let last = &keyframes[keyframes.len() - 1];
                if keyframes.len() == 1 || t <= first.time {
                    return (pose_of(first), Vector3::zeros(), Vector3::zeros());
                }
                if t >= last.time {
                    return (pose_of(last), Vector3::zeros(), Vector3::zeros());
                }
                let i = keyframes.partition_point(|k| k.time <= t) - 1;
                let (a, b) = (&keyframes[i], &keyframes[i + 1]);
                let (pa, pb) = (pose_of(a), pose_of(b));
                let span = b.time - a.time;
                let s = (t - a.time) / span;
                let v = (pb.position - pa.position) / span;
                // Shortest rotation from a to b, in the world frame.
                let mut rel = pb.orientation * pa.orientation.inverse();
                if rel.w < 0.0 {
                    rel = UnitQuaternion::new_unchecked(-rel.into_inner());
                }
                let axis_angle = rel.scaled_axis();
                let w = axis_angle / span;
                let p = Pose {
                    position: pa.position + (pb.position - pa.position) * s,
                    orientation: UnitQuaternion::from_scaled_axis(axis_angle * s) * pa.orientation,
                };
                (p, v, w)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keyframes_interpolate_and_hold() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let m = Motion::Keyframed {
            keyframes: vec![
                Keyframe {
                    time: 1.0,
                    position: [0.0, 0.0, 0.0],
                    orientation: [1.0, 0.0, 0.0, 0.0],
                },
                // 90° about z
                Keyframe {
                    time: 3.0,
                    position: [2.0, 0.0, 0.0],
                    orientation: [s, 0.0, 0.0, s],
                },
            ],
        };
        m.validate().unwrap();
        let (p, v, w) = m.evaluate(2.0);
        assert!((p.position - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-14);
        assert!((v - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-14);
        assert!((w - Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_4)).norm() < 1e-14);
        let x = p.orientation * Vector3::x();
        assert!((x - Vector3::new(s, s, 0.0)).norm() < 1e-14);
        let (p, v, _) = m.evaluate(5.0);
        assert!((p.position - Vector3::new(2.0, 0.0, 0.0)).norm() < 1e-14 && v == Vector3::zeros());
        let bad = Motion::Keyframed {
            keyframes: vec![
                Keyframe {
                    time: 1.0,
                    position: [0.0; 3],
                    orientation: [1.0, 0.0, 0.0, 0.0],
                },
                Keyframe {
                    time: 1.0,
                    position: [0.0; 3],
                    orientation: [1.0, 0.0, 0.0, 0.0],
                },
            ],
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn constant_rotation() {
        let m = Motion::Constant {
            pose: Pose::at([0.0; 3]),
            linear_velocity: [0.0; 3],
            angular_velocity: [0.0, 0.0, std::f64::consts::PI],
        };
        let (p, _, _) = m.evaluate(0.5);
        assert!((p.orientation * Vector3::x() - Vector3::y()).norm() < 1e-14);
    }
}
