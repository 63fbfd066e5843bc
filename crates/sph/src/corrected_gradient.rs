//! The total-Lagrangian discretisation: corrected kernel gradients in the rest
//! configuration and the deformation gradient they give.
//!
//! With rest positions X, volumes V, kernel gradient g_ij = ∇_{X_i} W(|X_i − X_j|, h_i)
//! and X_ij = X_j − X_i:
//!
//! * L_i = (Σ_j V_j g_ij ⊗ X_ij)⁻¹ (Bonet & Lok 1999, "Variational and momentum
//!   preservation aspects of SPH formulations", eq. 39; the MLS form of the source
//!   source document's eq. 5 is the same first-order consistent gradient);
//! * b_ij = V_j L_i g_ij (the corrected gradient times the volume), c_i = Σ_j b_ij;
//! * F_i = Σ_j (x_j − x_i) ⊗ b_ij, exact for every affine motion x = A X + t
//!   (Σ_j X_ij ⊗ b_ij = I by construction).
//!
//! F_i is linear in the positions: ∂F_i/∂x_j = (·) ⊗ b_ij for j a neighbour and
//! ∂F_i/∂x_i = −(·) ⊗ c_i, which is all the force and Hessian assembly need.
//!
//! ## Second order ([`GradientOrder::Quadratic`])
//!
//! The first-order gradient is exact for affine fields only. Near a free surface the
//! stencil is one-sided, and for a quadratic field (bending: u_y = κ x²/2, u_x = −κ x y)
//! it returns the gradient at the stencil's centroid instead of at the particle: the
//! surface strain of a bent beam comes out 37 / 19 / 12 / 9 % low at 2 / 3 / 4 / 5
//! particles across (`examples/bending_diagnostics.rs`), so beams bend far too easily.
//! The quadratic variant is the weighted least-squares Taylor fit of the moving-least-
//! squares literature (Lancaster & Salkauskas 1981; in SPH form the second-order
//! "modified SPH" of Zhang & Batra 2004, Comput. Mech. 34, and Dilts 1999): per
//! particle, with weights ω_j = V_j W_ij, linear monomials p₁(X) = X and quadratic
//! ones p₂(X) = (ξ², η², ζ², ξη, ηζ, ξζ),
//!
//! min Σ_j ω_j |u_j − u_i − a·p₁(X_ij) − c·p₂(X_ij)|²,
//!
//! whose normal equations [[A, B], [Bᵀ, C]] (A = Σ ω p₁p₁ᵀ, B = Σ ω p₁p₂ᵀ, C = Σ ω p₂p₂ᵀ)
//! are solved through the Schur complement S = C − Bᵀ A⁻¹ B:
//! c = S⁺ Σ_j ω_j (p₂ − Bᵀ A⁻¹ p₁)(u_j − u_i), a = A⁻¹ (Σ_j ω_j p₁ (u_j − u_i) − B c).
//! Hence b_ij = ω_j A⁻¹ (p₁ − B e'_ij), e'_ij = S⁺ (p₂ − Bᵀ A⁻¹ p₁) (the quadratic
//! weights e_ij = ω_j e'_ij are kept for the hourglass residual). S⁺ is a pseudo-inverse
//! that drops the directions a stencil cannot resolve (a beam two particles thick has
//! only two levels across: η² is not separable from η there); because the linear part
//! is eliminated first, affine fields stay exact whatever S⁺ drops (Σ_j X_ij ⊗ b_ij = I),
//! and every resolvable quadratic field is differentiated exactly
//! (Σ_j p₂(X_ij) ⊗ b_ij = 0). F_i is still linear in x with the same b_ij, c_i, so the
//! energy, forces and Hessians are unchanged in form. A stencil needs three levels along
//! an axis to fit its square: near a surface the cubic spline's support must exceed two
//! spacings (W vanishes at r = h), hence the default support of 2.5 spacings with this
//! order.

use deform_core::{Mat3, Vec3};
use nalgebra::{SMatrix, SVector};

use crate::error::SphError;
use crate::kernel::KernelKind;
use crate::neighbours::NeighbourLists;

/// Consistency order of the corrected gradient.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GradientOrder {
    /// Bonet & Lok 1999: exact for affine fields (the default).
    #[default]
    Linear,
    /// Weighted least-squares Taylor fit with quadratic terms (Zhang & Batra 2004's
    /// second-order MSPH, in MLS form): exact for every quadratic field the stencil
    /// resolves.
    Quadratic,
}

impl GradientOrder {
    /// Scene name: `linear` or `quadratic`.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "linear" | "first-order" => Some(Self::Linear),
            "quadratic" | "second-order" => Some(Self::Quadratic),
            _ => None,
        }
    }
}

/// Quadratic monomials (ξ², η², ζ², ξη, ηζ, ξζ) of a rest offset, m².
#[inline]
pub fn quadratic_monomials(x: &Vec3<f64>) -> SVector<f64, 6> {
    SVector::<f64, 6>::from([
        x.x * x.x,
        x.y * x.y,
        x.z * x.z,
        x.x * x.y,
        x.y * x.z,
        x.x * x.z,
    ])
}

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
    /// Quadratic order only (empty otherwise): the weights e_ij of the quadratic Taylor
    /// coefficients per pair (½ ∂²u/∂X² ≈ Σ_j (u_j − u_i) e_ij in the order of
    /// [`quadratic_monomials`]), 1/m².
    pub e: Vec<SVector<f64, 6>>,
    /// Quadratic order only: Σ_j e_ij per particle, 1/m².
    pub ce: Vec<SVector<f64, 6>>,
    /// Quadratic order only: the fit's weight ω_ij = V_j W(|X_ij|, h_i) per pair, 1.
    pub om: Vec<f64>,
    /// Quadratic order only: the fit as per-particle linear maps of the pair's rest
    /// monomials z_ij = (X_ij, p₂(X_ij)) ([`pair_monomials`]): b_ij = ω_ij Kb_i z_ij
    /// (rows of Kb_i, 3 × 9), so F_i = D_i Kb_iᵀ with D_i = Σ_j ω_ij (x_j − x_i) ⊗ z_ij.
    pub kb: Vec<[[f64; 9]; 3]>,
    /// Quadratic order only: e_ij = ω_ij Ke_i z_ij (rows of Ke_i, 6 × 9), so
    /// H_i = D_i Ke_iᵀ.
    pub ke: Vec<[[f64; 9]; 6]>,
    /// Quadratic order only: Σ_j ω_ij z_ij per particle (c_i = Kb_i of it).
    pub mz: Vec<[f64; 9]>,
}

/// The rest monomials z = (ξ, η, ζ, ξ², η², ζ², ξη, ηζ, ξζ) of an offset X (m, m²): the
/// linear ones then [`quadratic_monomials`].
#[inline(always)]
pub fn pair_monomials(x: &Vec3<f64>) -> [f64; 9] {
    [
        x.x,
        x.y,
        x.z,
        x.x * x.x,
        x.y * x.y,
        x.z * x.z,
        x.x * x.y,
        x.y * x.z,
        x.x * x.z,
    ]
}

impl CorrectedGradients {
    /// Builds b, c for rest positions `x0`, volumes `vol`, neighbour lists `nl`.
    pub fn build(
        x0: &[Vec3<f64>],
        vol: &[f64],
        nl: &NeighbourLists,
        kernel: KernelKind,
    ) -> Result<Self, SphError> {
        Self::build_with_order(x0, vol, nl, kernel, GradientOrder::Linear)
    }

    /// Builds b, c (and e, ce for [`GradientOrder::Quadratic`]).
    pub fn build_with_order(
        x0: &[Vec3<f64>],
        vol: &[f64],
        nl: &NeighbourLists,
        kernel: KernelKind,
        order: GradientOrder,
    ) -> Result<Self, SphError> {
        if order == GradientOrder::Quadratic {
            return Self::build_quadratic(x0, vol, nl, kernel);
        }
        let n = x0.len();
        let np = nl.index.len();
        let mut out = CorrectedGradients {
            b: vec![Vec3::zeros(); np],
            xr: vec![Vec3::zeros(); np],
            w: vec![0.0; np],
            c: vec![Vec3::zeros(); n],
            ..Default::default()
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

    /// The second-order weights (see the module docs).
    fn build_quadratic(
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
            e: vec![SVector::zeros(); np],
            ce: vec![SVector::zeros(); n],
            om: vec![0.0; np],
            kb: vec![[[0.0; 9]; 3]; n],
            ke: vec![[[0.0; 9]; 6]; n],
            mz: vec![[0.0; 9]; n],
        };
        for i in 0..n {
            let h = nl.radius[i];
            // Work in offsets scaled by the kernel radius (conditioning).
            let inv = 1.0 / h;
            let mut a = Mat3::zeros();
            let mut bm = SMatrix::<f64, 3, 6>::zeros();
            let mut cm = SMatrix::<f64, 6, 6>::zeros();
            let mut wsum = 0.0;
            for p in nl.pairs(i) {
                let j = nl.index[p] as usize;
                let xij = x0[j] - x0[i];
                let r = xij.norm();
                out.xr[p] = xij;
                out.w[p] = kernel.w(r, h);
                let om = vol[j] * out.w[p];
                wsum += om;
                let p1 = xij * inv;
                let p2 = quadratic_monomials(&p1);
                a += p1 * p1.transpose() * om;
                bm += p1 * p2.transpose() * om;
                cm += p2 * p2.transpose() * om;
            }
            let degenerate = || SphError::DegenerateNeighbourhood {
                particle: i,
                position: [x0[i].x, x0[i].y, x0[i].z],
                neighbours: nl.of(i).len(),
            };
            let scale = a.norm();
            let ainv = a.try_inverse().ok_or_else(degenerate)?;
            if !(scale > 0.0 && wsum > 0.0) || ainv.norm() * scale > 1e8 {
                return Err(degenerate());
            }
            // Schur complement and its truncated pseudo-inverse.
            let ab = ainv * bm; // 3×6
            let schur = cm - bm.transpose() * ab;
            let schur = (schur + schur.transpose()) * 0.5;
            let eig = schur.symmetric_eigen();
            let top = eig.eigenvalues.iter().fold(0.0f64, |m, &v| m.max(v.abs()));
            let mut sinv = SMatrix::<f64, 6, 6>::zeros();
            for k in 0..6 {
                let lam = eig.eigenvalues[k];
                if lam > 1e-6 * top && lam > 0.0 {
                    let v = eig.eigenvectors.column(k);
                    sinv += v * v.transpose() / lam;
                }
            }
            // The same weights as maps of the unscaled monomials z = (X, p₂(X)):
            // e' = Ke' z ω with Ke' = [−S⁺ (A⁻¹B)ᵀ / h, S⁺ / h²], e = e' / h²,
            // b = ω [A⁻¹ / h², 0] z − (A⁻¹B / h) e'.
            let kep_x = -(sinv * ab.transpose()) * inv;
            let kep_q = sinv * (inv * inv);
            let mut kb = [[0.0; 9]; 3];
            let mut ke = [[0.0; 9]; 6];
            let ab_h = ab * inv;
            for r in 0..6 {
                for c in 0..3 {
                    ke[r][c] = kep_x[(r, c)] * (inv * inv);
                }
                for c in 0..6 {
                    ke[r][3 + c] = kep_q[(r, c)] * (inv * inv);
                }
            }
            for r in 0..3 {
                for c in 0..3 {
                    let mut v = ainv[(r, c)] * (inv * inv);
                    for m in 0..6 {
                        v -= ab_h[(r, m)] * kep_x[(m, c)];
                    }
                    kb[r][c] = v;
                }
                for c in 0..6 {
                    let mut v = 0.0;
                    for m in 0..6 {
                        v -= ab_h[(r, m)] * kep_q[(m, c)];
                    }
                    kb[r][3 + c] = v;
                }
            }
            out.kb[i] = kb;
            out.ke[i] = ke;
            let mut mz = [0.0; 9];
            let mut c = Vec3::zeros();
            let mut ce = SVector::<f64, 6>::zeros();
            for p in nl.pairs(i) {
                let j = nl.index[p] as usize;
                let om = vol[j] * out.w[p];
                out.om[p] = om;
                for (m, z) in mz.iter_mut().zip(pair_monomials(&out.xr[p])) {
                    *m += om * z;
                }
                let p1 = out.xr[p] * inv;
                let p2 = quadratic_monomials(&p1);
                let ep = sinv * (p2 - ab.transpose() * p1) * om;
                let b = (ainv * p1 * om - ab * ep) * inv;
                // Back to unscaled monomials: c_scaled · p₂(X/h) = (c_scaled / h²) · p₂(X).
                let e = ep * (inv * inv);
                out.b[p] = b;
                out.e[p] = e;
                c += b;
                ce += e;
            }
            out.c[i] = c;
            out.ce[i] = ce;
            out.mz[i] = mz;
        }
        Ok(out)
    }

    /// Whether the quadratic weights are present.
    #[inline]
    pub fn quadratic(&self) -> bool {
        !self.e.is_empty()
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
        let r = nl.pairs(i);
        // Component sums (no bounds checks on the pair data, one per neighbour position).
        let mut f = [0.0f64; 9];
        for (&j, b) in nl.index[r.clone()].iter().zip(&self.b[r]) {
            let d = x[j as usize] - xi;
            for a in 0..3 {
                f[3 * a] += d[a] * b.x;
                f[3 * a + 1] += d[a] * b.y;
                f[3 * a + 2] += d[a] * b.z;
            }
        }
        Mat3::new(f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbours::NeighbourRule;

    /// The per-particle maps give the stored pair weights: b_ij = ω Kb z, e_ij = ω Ke z
    /// and Σ ω z = mz, on a box whose surface, edge and corner stencils are one-sided
    /// and, two particles thick along z, cannot resolve ζ² (a dropped direction).
    #[test]
    fn per_particle_maps_give_the_pair_weights() {
        let mut x0 = Vec::new();
        for i in 0..6 {
            for j in 0..4 {
                for k in 0..2 {
                    x0.push(Vec3::new(i as f64, j as f64, k as f64) * 0.1);
                }
            }
        }
        let vol = vec![1e-3; x0.len()];
        let nl = NeighbourLists::build(&x0, NeighbourRule::FixedRadius { h: 0.25 });
        let cg = CorrectedGradients::build_with_order(
            &x0,
            &vol,
            &nl,
            KernelKind::CubicSpline,
            GradientOrder::Quadratic,
        )
        .unwrap();
        let (mut db, mut de, mut dm, mut scale) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for i in 0..x0.len() {
            let mut mz = [0.0; 9];
            for p in nl.pairs(i) {
                let z = pair_monomials(&cg.xr[p]);
                let om = cg.om[p];
                assert_eq!(om, vol[nl.index[p] as usize] * cg.w[p]);
                for (r, row) in cg.kb[i].iter().enumerate() {
                    let v: f64 = row.iter().zip(&z).map(|(k, z)| k * z).sum::<f64>() * om;
                    db = db.max((v - cg.b[p][r]).abs());
                    scale = scale.max(cg.b[p][r].abs());
                }
                for (r, row) in cg.ke[i].iter().enumerate() {
                    let v: f64 = row.iter().zip(&z).map(|(k, z)| k * z).sum::<f64>() * om;
                    de = de.max((v - cg.e[p][r]).abs() / cg.e[p].norm().max(1e-300));
                }
                for (m, z) in mz.iter_mut().zip(z) {
                    *m += om * z;
                }
            }
            for (a, b) in mz.iter().zip(&cg.mz[i]) {
                dm = dm.max((a - b).abs());
            }
        }
        assert!(db < 1e-10 * scale, "b: {db} of {scale}");
        assert!(de < 1e-10, "e: {de}");
        assert!(dm < 1e-14, "mz: {dm}");
    }
}
