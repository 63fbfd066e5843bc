//! The total-Lagrangian discretisation: corrected kernel gradients in the rest
//! configuration and the deformation gradient they give.
//!
//! With rest positions X, volumes V, kernel gradient g_ij = ∇_{X_i} W(|X_i − X_j|, h_i)
//! and X_ij = X_j − X_i:
//!
//! * L_i = (Σ_j V_j g_ij ⊗ X_ij)⁻¹ (Bonet & Lok 1999, "Variational and momentum
//!   preservation aspects of SPH formulations", eq. 39; the MLS form of the source
//!   report's eq. 5 is the same first-order consistent gradient);
//! * b_ij = V_j L_i g_ij (the corrected gradient times the volume), c_i = Σ_j b_ij;
//! * F_i = Σ_j (x_j − x_i) ⊗ b_ij, exact for every affine motion x = A X + t
//!   (Σ_j X_ij ⊗ b_ij = I by construction).
//!
//! F_i is linear in the positions: ∂F_i/∂x_j = (·) ⊗ b_ij for j a neighbour and
//! ∂F_i/∂x_i = −(·) ⊗ c_i, which is all the force and Hessian assembly need.

use deform_core::{Mat3, Vec3};

use crate::error::SphError;
use crate::kernel::KernelKind;
use crate::neighbours::NeighbourLists;

/// The constant part of the discretisation, per pair and per particle.
#[derive(Clone, Debug, Default)]
pub struct CorrectedGradients {
    /// b_ij per pair (index as in [`NeighbourLists::index`]), 1/m.
    pub b: Vec<Vec3<f64>>,
    /// X_ij = X_j − X_i per pair, m.
    pub xr: Vec<Vec3<f64>>,
    /// W(|X_ij|, h_i) per pair, 1/m³.
    pub w: Vec<f64>,
    /// c_i = Σ_j b_ij per particle, 1/m.
    pub c: Vec<Vec3<f64>>,
}

impl CorrectedGradients {
    /// Builds b, c for rest positions `x0`, volumes `vol`, neighbour lists `nl`.
    pub fn build(
        x0: &[Vec3<f64>],
        vol: &[f64],
        nl: &NeighbourLists,
        kernel: KernelKind,
    ) -> Result<Self, SphError> {
        let n = x0.len();
        let np = nl.index.len();
        let mut out = CorrectedGradients {
            b: vec![Vec3::zeros(); np],
            xr: vec![Vec3::zeros(); np],
            w: vec![0.0; np],
            c: vec![Vec3::zeros(); n],
        };
        for i in 0..n {
            let h = nl.radius[i];
            let mut m = Mat3::zeros();
            for p in nl.pairs(i) {
                let j = nl.index[p] as usize;
                let xij = x0[j] - x0[i];
                let r = xij.norm();
                // ∇_{X_i} W(|X_i − X_j|) = W'(r) (X_i − X_j)/r = −W'(r) X_ij / r.
                let g = if r > 0.0 {
                    xij * (-kernel.dw(r, h) / r)
                } else {
                    Vec3::zeros()
                };
                out.xr[p] = xij;
                out.w[p] = kernel.w(r, h);
                out.b[p] = g * vol[j];
                m += out.b[p] * xij.transpose();
            }
            let degenerate = || SphError::DegenerateNeighbourhood {
                particle: i,
                position: [x0[i].x, x0[i].y, x0[i].z],
                neighbours: nl.of(i).len(),
            };
            // Reject near-singular correction matrices (coplanar neighbourhoods).
            let scale = m.norm();
            let l = m.try_inverse().ok_or_else(degenerate)?;
            if !(scale > 0.0) || l.norm() * scale > 1e8 {
                return Err(degenerate());
            }
            let mut c = Vec3::zeros();
            for p in nl.pairs(i) {
                out.b[p] = l * out.b[p];
                c += out.b[p];
            }
            out.c[i] = c;
        }
        Ok(out)
    }

    /// F_i = Σ_j (x_j − x_i) ⊗ b_ij.
    #[inline]
    pub fn deformation_gradient(
        &self,
        nl: &NeighbourLists,
        x: &[Vec3<f64>],
        i: usize,
    ) -> Mat3<f64> {
        let xi = x[i];
        let mut f = Mat3::zeros();
        for p in nl.pairs(i) {
            let j = nl.index[p] as usize;
            f += (x[j] - xi) * self.b[p].transpose();
        }
        f
    }
}
