//! Newton's method on Φ: the SPD-projected assembled Hessian (material tangents
//! projected per particle, the constant hourglass Hessian, penalty blocks), solved by
//! [`super::linear`], with a backtracking (Armijo) line search; optionally the factor
//! kept across iterations and steps (modified Newton).

use rayon::prelude::*;

use deform_core::solver::StepError;

use super::params::NewtonStats;
use super::system::{project_psd, ImplicitState};
use super::{dot, place, Problem};
use crate::params::Integrator;

/// Minimises Φ by Newton from the current positions; `st.grad` holds −∇Φ on entry.
pub(super) fn solve(
    p: &mut Problem,
    st: &mut ImplicitState,
    w: f64,
    cd: f64,
    mut phi: f64,
) -> Result<NewtonStats, StepError> {
    let integ = p.integrator;
    let newton = p.newton.clone();
    let mut stats = NewtonStats::default();
    let mut r0 = 0.0;
    let max_it = if integ == Integrator::Linearised {
        1
    } else {
        newton.max_iterations
    };
    let reuse = newton.reuse_factor && st.cholesky.is_some();
    if reuse {
        st.factor_age += 1;
        if st.factor_weight != Some(w + cd) || st.factor_age > newton.refactor_steps {
            st.factor_weight = None;
        }
    }
    let mut r_prev = f64::INFINITY;
    loop {
        let r = dot(&st.grad, &st.grad).sqrt();
        if stats.iterations == 0 {
            r0 = r.max(p.load_norm(st)).max(f64::MIN_POSITIVE);
        }
        if reuse && r > 0.5 * r_prev {
            // The old factor no longer contracts fast enough: refresh it.
            st.factor_weight = None;
        }
        r_prev = r;
        stats.relative_residual = r / r0;
        if r == 0.0 || (stats.iterations > 0 && r <= newton.tolerance * r0) {
            stats.converged = true;
            break;
        }
        if stats.iterations >= max_it {
            stats.converged = integ == Integrator::Linearised;
            break;
        }
        if reuse && st.factor_weight.is_some() && st.solve_reused() {
            stats.iterations += 1;
        } else {
            stats.factorisations += 1;
            // Tangents at the current Fe.
            let fe = &p.fields.fe;
            let model = p.model;
            st.tangents
                .par_iter_mut()
                .enumerate()
                .with_min_len(64)
                .for_each(|(i, c)| {
                    let g = model
                        .groups
                        .iter()
                        .find(|g| g.range.contains(&i))
                        .expect("groups cover all");
                    *c = project_psd(&g.material.tangent(&fe[i]));
                });
            st.assemble(p.model, p.plastic.map(|pl| &pl.fp_inv[..]), w + cd);
            // Penalty diagonal blocks.
            let k = p.contact.stiffness;
            for (f, i, _, _) in p.contact.terms(p.x) {
                let l = st.dof[i] as usize;
                let n = f.normalize();
                let len = st.ring_start[l + 1] - st.ring_start[l];
                let base = st.symbolic.col_ptr()[3 * l];
                let p = st.diag_pos[l] as usize;
                for a in 0..3 {
                    for a2 in 0..3 {
                        st.values[base + a * 3 * len + 3 * p + a2] += k * n[a] * n[a2];
                    }
                }
            }
            let (k, used_cg) = st.solve(&newton).map_err(|e| {
                StepError::NoConvergence(format!(
                    "linear solve at t = {:.6} s: {e}",
                    p.contact.time
                ))
            })?;
            stats.cg_iterations += k;
            stats.used_cg |= used_cg;
            stats.iterations += 1;
            if reuse && !used_cg {
                st.factor_weight = Some(w + cd);
                st.factor_age = 0;
            }
        }
        // Line search on Φ along dx.
        let slope = -dot(&st.dx, &st.grad);
        st.x_trial.copy_from_slice(p.x);
        let mut s = 1.0;
        let do_ls = newton.line_search && integ != Integrator::Linearised;
        loop {
            place(p.x, &st.x_trial, &st.dx, &st.free, s);
            if !do_ls {
                break;
            }
            let trial = p.potential(st, w, cd, false);
            if trial.is_finite() && trial <= phi + 1e-4 * s * slope {
                break;
            }
            s *= 0.5;
            if s < 1e-4 {
                break;
            }
        }
        phi = p.potential(st, w, cd, true);
    }
    Ok(stats)
}
