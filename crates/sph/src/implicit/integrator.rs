//! The implicit time integrators around the minimisation: the potential's weights, the
//! inertial prediction x̃ and the initial guess before it, the velocities (and Newmark's
//! accelerations) from the minimiser after it (formulas in the module docs of
//! [`super`]).

use deform_core::Vec3;

use super::params::{NewtonParams, NonlinearMethod};
use super::system::ImplicitState;
use crate::params::Integrator;

/// Newmark's β (average acceleration).
const BETA: f64 = 0.25;
/// Newmark's γ.
const GAMMA: f64 = 0.5;

/// Whether the step is minimised by the quasi-Newton method (not with the linearised
/// scheme, which is one Newton solve by definition).
pub(crate) fn quasi_newton(newton: &NewtonParams, integrator: Integrator) -> bool {
    newton.method == NonlinearMethod::QuasiNewton && integrator != Integrator::Linearised
}

/// The weights of Φ for a step of `dt`: (w, c / dt) with w = 1/(β dt²) for Newmark and
/// 1/dt² otherwise, c the mass-proportional damping (1/s).
pub(crate) fn weights(integrator: Integrator, dt: f64, damping: f64) -> (f64, f64) {
    let w = match integrator {
        Integrator::Newmark => 1.0 / (BETA * dt * dt),
        _ => 1.0 / (dt * dt),
    };
    (w, damping / dt)
}

/// Keeps x_n and sets the inertial prediction x̃ = x_n + dt v_n (+ dt² (½ − β) a_n for
/// Newmark), for every particle, before the kinematic particles are moved.
pub(crate) fn predict(
    st: &mut ImplicitState,
    integrator: Integrator,
    dt: f64,
    x: &[Vec3<f64>],
    v: &[Vec3<f64>],
    a: &[Vec3<f64>],
) {
    st.x_n.copy_from_slice(x);
    for i in 0..x.len() {
        st.x_tilde[i] = x[i] + v[i] * dt;
        if integrator == Integrator::Newmark {
            st.x_tilde[i] += a[i] * (dt * dt * (0.5 - BETA));
        }
    }
}

/// The initial guess of the free particles: the inertial prediction x_n + dt v_n; the
/// quasi-Newton method, which converges linearly, starts from the constant-acceleration
/// one with Newmark (about 12× smaller residual on the cantilever). Starting it from
/// x_n instead, where the forces are known, saves a force evaluation but was 3–10× less
/// accurate for the same work (tip of the cantilever).
pub(crate) fn initial_guess(
    st: &ImplicitState,
    integrator: Integrator,
    newton: &NewtonParams,
    dt: f64,
    x: &mut [Vec3<f64>],
    v: &[Vec3<f64>],
    a: &[Vec3<f64>],
) {
    let quasi = quasi_newton(newton, integrator);
    for &pi in &st.free {
        let i = pi as usize;
        x[i] = st.x_n[i] + v[i] * dt;
        if quasi && integrator == Integrator::Newmark {
            x[i] += a[i] * (0.5 * dt * dt);
        }
    }
}

/// Puts the positions back to the start of the step (a step that failed).
pub(crate) fn restore(st: &ImplicitState, x: &mut [Vec3<f64>]) {
    x.copy_from_slice(&st.x_n);
}

/// The free particles' velocities (and Newmark's accelerations) from the minimiser `x`.
pub(crate) fn finish(
    st: &ImplicitState,
    integrator: Integrator,
    dt: f64,
    w: f64,
    x: &[Vec3<f64>],
    v: &mut [Vec3<f64>],
    a: &mut [Vec3<f64>],
) {
    for &pi in &st.free {
        let i = pi as usize;
        match integrator {
            Integrator::Newmark => {
                let a_new = (x[i] - st.x_tilde[i]) * w;
                v[i] += (a[i] * (1.0 - GAMMA) + a_new * GAMMA) * dt;
                a[i] = a_new;
            }
            _ => v[i] = (x[i] - st.x_n[i]) / dt,
        }
    }
}
