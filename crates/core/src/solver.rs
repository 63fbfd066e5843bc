//! The interface between a solver (MPM, SPH) and the step loop that drives it (the
//! CLI's `run`, the validation cases, a robot's control loop).
//!
//! Everything crossing it is `f64` and SI, whatever precision the solver computes in.
//! Colliders and probes are reported in the order the scene lists them; the driver
//! knows their names.

use thiserror::Error;

/// Scalar summaries of the whole state after a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// Σ ½ m |v|², J.
    pub kinetic_energy: f64,
    /// Σ V⁰ Ψ(F), J.
    pub elastic_energy: f64,
    /// Gravitational potential energy −Σ m g·x (relative to the origin), J.
    pub potential_energy: f64,
    /// Σ m v, kg m/s.
    pub momentum: [f64; 3],
    /// Σ m x × v (+ the affine part for APIC), about the origin, kg m²/s.
    pub angular_momentum: [f64; 3],
    /// Σ m x / Σ m, m.
    pub center_of_mass: [f64; 3],
    /// Smallest det F over all particles.
    pub min_jacobian: f64,
}

/// Force and torque, N and N m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// Force, N.
    pub force: [f64; 3],
    /// Torque about the body's reference point, N m.
    pub torque: [f64; 3],
}

/// What a probe region reports: mean position and velocity of its particles, and the
/// total force on them (internal + external + contact), N.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProbeReading {
    /// Mean position, m.
    pub position: [f64; 3],
    /// Mean velocity, m/s.
    pub velocity: [f64; 3],
    /// Total force, N.
    pub force: [f64; 3],
}

/// Per-particle fields for an output frame. Buffers are reused between frames.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameData {
    /// Positions, m.
    pub position: Vec<[f64; 3]>,
    /// Velocities, m/s.
    pub velocity: Vec<[f64; 3]>,
    /// det F (of the elastic part for plastic materials times det Fp).
    pub jacobian: Vec<f64>,
    /// von Mises equivalent of the Cauchy stress, Pa.
    pub von_mises: Vec<f64>,
    /// Accumulated equivalent plastic strain.
    pub plastic_strain: Vec<f64>,
    /// Index of the particle's material in the scene's material list.
    pub material_id: Vec<u32>,
    /// Cauchy stress σ = P Fᵀ / det F (of the elastic part), Pa, row-major.
    pub stress: Vec<[f64; 9]>,
    /// Deformation gradient F (the elastic part Fe for plastic materials), row-major.
    pub deformation_gradient: Vec<[f64; 9]>,
    /// The particle's index in the order the bodies were sampled (constant for the
    /// particle, whatever order the solver keeps its particles in).
    pub id: Vec<u32>,
}

/// A 3×3 matrix as 9 numbers, row-major (the order of the `stress` and `F` arrays).
pub fn row_major(m: &nalgebra::Matrix3<f64>) -> [f64; 9] {
    std::array::from_fn(|k| m[(k / 3, k % 3)])
}

impl FrameData {
    /// Empties every column, keeping capacity.
    pub fn clear(&mut self) {
        self.position.clear();
        self.velocity.clear();
        self.jacobian.clear();
        self.von_mises.clear();
        self.plastic_strain.clear();
        self.material_id.clear();
        self.stress.clear();
        self.deformation_gradient.clear();
        self.id.clear();
    }
}

/// Why a step failed. The state is left as it was before the step where possible;
/// the driver keeps the last good frame either way.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum StepError {
    /// A position, velocity or deformation gradient became NaN or infinite.
    #[error("non-finite state at particle {particle} (material `{material}`) near {position:?}")]
    NonFinite {
        /// Particle index.
        particle: usize,
        /// Material name.
        material: String,
        /// Last finite position known, m.
        position: [f64; 3],
    },
    /// det F ≤ 0 for a material that cannot handle inversion.
    #[error("particle {particle} (material `{material}`) inverted: det F = {jacobian:.3e} at {position:?}; this model is not invertible (use fixed-corotated or a smaller dt)")]
    Inverted {
        /// Particle index.
        particle: usize,
        /// Material name.
        material: String,
        /// det F.
        jacobian: f64,
        /// Position, m.
        position: [f64; 3],
    },
    /// A particle left the simulation domain.
    #[error("particle {particle} (material `{material}`) left the domain at {position:?}")]
    LeftDomain {
        /// Particle index.
        particle: usize,
        /// Material name.
        material: String,
        /// Position, m.
        position: [f64; 3],
    },
    /// The time step exceeds the stable limit by too much.
    #[error("time step {dt:.3e} s exceeds the stable limit {limit:.3e} s ({why})")]
    Unstable {
        /// The dt used.
        dt: f64,
        /// The estimated limit.
        limit: f64,
        /// Which criterion.
        why: String,
    },
    /// An implicit solve did not converge.
    #[error("implicit solve did not converge: {0}")]
    NoConvergence(String),
    /// A material law failed (a plugin call that panicked or returned NaN): the state
    /// became non-finite and the law said why ([`crate::Material::take_error`]).
    #[error("material `{material}` failed at particle {particle}: {why}")]
    MaterialFailed {
        /// Particle index.
        particle: usize,
        /// Material name.
        material: String,
        /// The law's own message.
        why: String,
    },
}

/// A simulation that can be stepped and observed.
pub trait Solver: Send {
    /// Number of particles.
    fn particle_count(&self) -> usize;
    /// Simulated time, s.
    fn time(&self) -> f64;
    /// Largest stable time step for the current state (CFL and solver-specific limits), s.
    fn stable_dt(&self) -> f64;
    /// Advances by `dt` seconds.
    fn step(&mut self, dt: f64) -> Result<(), StepError>;
    /// Energies, momenta, centre of mass.
    fn diagnostics(&self) -> Diagnostics;
    /// The wrench each collider exerted on the material during the last step, in
    /// scene order (`out` is cleared first).
    fn collider_wrenches(&self, out: &mut Vec<Wrench>);
    /// Probe readings after the last step, in scene order (`out` is cleared first).
    fn probe_readings(&self, out: &mut Vec<ProbeReading>);
    /// Fills `frame` with the current particle fields.
    fn frame(&self, frame: &mut FrameData);
    /// Steps taken since t = 0, including those before a restored checkpoint, if the
    /// solver counts them (a driver numbers its series rows with it).
    fn step_count(&self) -> Option<u64> {
        None
    }
    /// Appends the complete state (for a bit-identical continuation) to `out`; returns
    /// false, writing nothing, if this solver cannot checkpoint.
    fn save_state(&self, out: &mut Vec<u8>) -> bool {
        let _ = out;
        false
    }
    /// Restores a state written by [`Solver::save_state`] of a solver built from the
    /// same scene; on error the state is unchanged.
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        let _ = bytes;
        Err("this solver cannot restore checkpoints".into())
    }
}

/// Steps `solver` while its time is below `t_end − tol`, each step `dt(solver)` s long,
/// calling `after(solver)` after every step: the loop of the validation studies and the
/// tests that record a trajectory. Returns the steps taken; a failed step stops the loop
/// with its error (the steps before it have been observed by `after`).
pub fn run_until<S: Solver + ?Sized>(
    solver: &mut S,
    t_end: f64,
    tol: f64,
    mut dt: impl FnMut(&S) -> f64,
    mut after: impl FnMut(&S),
) -> Result<usize, StepError> {
    let mut steps = 0;
    while solver.time() < t_end - tol {
        let h = dt(solver);
        solver.step(h)?;
        steps += 1;
        after(solver);
    }
    Ok(steps)
}

#[cfg(test)]
mod run_until_tests {
    use super::*;

    /// A clock: time advances by dt; steps at or after `fail_at` s fail.
    struct Clock {
        t: f64,
        fail_at: f64,
    }

    impl Solver for Clock {
        fn particle_count(&self) -> usize {
            0
        }
        fn time(&self) -> f64 {
            self.t
        }
        fn stable_dt(&self) -> f64 {
            0.3
        }
        fn step(&mut self, dt: f64) -> Result<(), StepError> {
            if self.t >= self.fail_at {
                return Err(StepError::NoConvergence("stop".into()));
            }
            self.t += dt;
            Ok(())
        }
        fn diagnostics(&self) -> Diagnostics {
            Diagnostics::default()
        }
        fn collider_wrenches(&self, out: &mut Vec<Wrench>) {
            out.clear();
        }
        fn probe_readings(&self, out: &mut Vec<ProbeReading>) {
            out.clear();
        }
        fn frame(&self, _frame: &mut FrameData) {}
    }

    #[test]
    fn steps_to_the_end_observing_each_step_and_stops_at_a_failure() {
        let mut c = Clock {
            t: 0.0,
            fail_at: f64::INFINITY,
        };
        let mut seen = Vec::new();
        let end = 1.0;
        let n = run_until(
            &mut c,
            end,
            1e-12,
            |s| s.stable_dt().min(end - s.time()),
            |s| seen.push(s.time()),
        )
        .unwrap();
        // 0.3, 0.6, 0.9, then the last 0.1 up to the end.
        assert_eq!(n, 4);
        assert_eq!(seen.len(), 4);
        assert!((seen[3] - 1.0).abs() < 1e-15, "{seen:?}");
        let mut c = Clock {
            t: 0.0,
            fail_at: 0.5,
        };
        let mut count = 0;
        let e = run_until(&mut c, 1.0, 0.0, |_| 0.3, |_| count += 1).unwrap_err();
        assert_eq!((e, count), (StepError::NoConvergence("stop".into()), 2));
    }
}
