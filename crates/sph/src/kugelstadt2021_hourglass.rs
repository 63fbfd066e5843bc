//! Zero-energy-mode (hourglass) control as an energy.
//!
//! The corrected gradient F_i sees only the affine part of the motion of i's stencil;
//! every non-affine pattern that leaves all F_i unchanged costs no elastic energy and
//! grows unchecked (the "flipping and noise" of the source document). Ganzenmüller 2015
//! ("An hourglass control algorithm for Lagrangian Smooth Particle Hydrodynamics",
//! CMAME 286) measures it by the error vector of each pair,
//!
//! ε_ij = F_i X_ij − x_ij,
//!
//! the gap between where i's affine fit puts j and where j is. Kugelstadt, Bender,
//! Fernández-Fernández, Jeske, Löschner & Longva 2021 ("Fast corotated elastic SPH solids
//! with implicit zero-energy mode control", Proc. ACM Comput. Graph. Interact. Tech. 4(3)) penalise it with an energy
//! instead of Ganzenmüller's pairwise force. We use that energy,
//!
//! E_hg = ½ Σ_i Σ_j w_ij |ε_ij|²,  w_ij = α M_i V_i V_j ω_ij / |X_ij|²,
//!
//! with α the user's weight, M_i the P-wave modulus of i's material, and
//! ω_ij = W_ij / Σ_k V_k W_ik the kernel normalised over i's stencil (so the weight means
//! the same for any kernel and near surfaces). With the second-order gradient the
//! weights are the fit's own, scaled so that Σ_j w_ij |X_ij|² = α M_i V_i as above
//! ([`pair_weights`]). ε_ij is linear in x and vanishes for every
//! affine motion (rigid ones included), so E_hg is a constant positive semi-definite
//! quadratic form: its exact gradient, F_i's dependence on x included, enters the forces,
//! and its constant Hessian enters Newton unchanged.
//!
//! The gradient in the gather form used by [`crate::forces`]: with h_ij = w_ij ε_ij and
//! Q_i = Σ_j h_ij ⊗ X_ij,
//!
//! ∂E_hg/∂x_k = Q_i b_ik (from each i with k ∈ N(i)) − Q_i c_i (k = i)
//!             + Σ_j h_kj (k = i) − h_ik (k = j),
//!
//! so Q_i adds to the elastic stress term V_i P_i (both are contracted with b and c).

use deform_core::Vec3;

use crate::corrected_gradient::CorrectedGradients;
use crate::neighbours::NeighbourLists;

/// Per-pair weights w_ij of the hourglass energy, N/m, and for the quadratic order the
/// per-particle factor c_i with w_ij = c_i ω_ij (empty for the linear order).
///
/// Linear order: w_ij = α M_i V_i V_j ω_ij / |X_ij|² (ω of 1/m³, normalised over the
/// stencil). Quadratic order: the fit's own weights ω_ij = V_j W_ij scaled per particle,
/// w_ij = c_i ω_ij with c_i = α M_i V_i / Σ_j ω_ij |X_ij|², so that Σ_j w_ij |X_ij|² =
/// α M_i V_i as for the linear order. With the weights of the least-squares fit, the
/// residual ε_ij is ω-orthogonal to every monomial the fit uses, Q_i = Σ_j h_ij ⊗ z_ij
/// vanishes, and the gradient of E_hg is the pair terms alone (see [`crate::forces`]).
pub fn pair_weights(
    nl: &NeighbourLists,
    cg: &CorrectedGradients,
    vol: &[f64],
    modulus: &[f64],
    alpha: f64,
) -> (Vec<f64>, Vec<f64>) {
    let mut w = vec![0.0; nl.index.len()];
    let mut scale = Vec::new();
    if cg.quadratic() {
        scale = vec![0.0; nl.len()];
    }
    if alpha == 0.0 {
        return (w, scale);
    }
    for i in 0..nl.len() {
        if cg.quadratic() {
            let moment: f64 = nl
                .pairs(i)
                .map(|p| cg.om[p] * cg.xr[p].norm_squared())
                .sum();
            if moment <= 0.0 {
                continue;
            }
            let c = alpha * modulus[i] * vol[i] / moment;
            scale[i] = c;
            for p in nl.pairs(i) {
                w[p] = c * cg.om[p];
            }
            continue;
        }
        let norm: f64 = nl
            .pairs(i)
            .map(|p| vol[nl.index[p] as usize] * cg.w[p])
            .sum();
        if norm <= 0.0 {
            continue;
        }
        for p in nl.pairs(i) {
            let j = nl.index[p] as usize;
            let r2 = cg.xr[p].norm_squared();
            w[p] = alpha * modulus[i] * vol[i] * vol[j] * (cg.w[p] / norm) / r2;
        }
    }
    (w, scale)
}

/// ε_ij = F_i X_ij − x_ij for every pair of i.
#[inline]
pub fn error_vector(
    f_i: &deform_core::Mat3<f64>,
    xr: &Vec3<f64>,
    xi: &Vec3<f64>,
    xj: &Vec3<f64>,
) -> Vec3<f64> {
    f_i * xr - (xj - xi)
}

/// The second-order residual ε_ij = F_i X_ij + H_i p₂(X_ij) − x_ij (H_i the quadratic
/// Taylor coefficients of [`crate::corrected_gradient::GradientOrder::Quadratic`]): the
/// part of the motion of i's stencil that its quadratic fit does not see. It vanishes
/// on every quadratic motion the stencil resolves (bending included), so the control
/// stiffens only the zero-energy patterns and not real bending, unlike the first-order
/// ε, which charges the curvature of a bent beam.
#[inline]
pub fn error_vector_quadratic(
    f_i: &deform_core::Mat3<f64>,
    h_i: &nalgebra::SMatrix<f64, 3, 6>,
    xr: &Vec3<f64>,
    xi: &Vec3<f64>,
    xj: &Vec3<f64>,
) -> Vec3<f64> {
    f_i * xr + h_i * crate::corrected_gradient::quadratic_monomials(xr) - (xj - xi)
}
