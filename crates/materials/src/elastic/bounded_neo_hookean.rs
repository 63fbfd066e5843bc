//! Bounded Neo-Hookean: the Neo-Hookean (ln J) law whose principal nominal stresses
//! (the principal values ∂Ψ/∂σᵢ of P) never exceed a user bound b in magnitude (a
//! stress–stretch curve that flattens at ±b), with an energy that stays exactly consistent with the stress.
//!
//! **Construction.** Let ψ(σ) = μ/2 (Σσᵢ² − 3) − μ Σ ln σᵢ + λ/2 (Σ ln σᵢ)² be the
//! Neo-Hookean energy in principal stretches and gᵢ = ∂ψ/∂σᵢ =
//! μ(σᵢ − 1/σᵢ) + λ ln J / σᵢ. Where every |gᵢ| ≤ b the law *is* Neo-Hookean. Past the
//! bound, the energy is continued C¹ along each principal direction with constant slope
//! ±b: Ψ_b(σ) = ψ(y) + b Σ_{i∈A} |σᵢ − yᵢ|, where A is the set of clamped directions
//! and y agrees with σ off A and solves gᵢ(y) = ±b on A (the point where that
//! direction's stress reached the bound, with the other stretches as they are). This is
//! the infimal convolution of ψ with b‖·‖₁; by the envelope theorem
//! ∂Ψ_b/∂σᵢ = gᵢ(y) off A and ±b on A, so **P = ∂Ψ_b/∂F holds exactly** and |∂Ψ_b/∂σᵢ| ≤ b.
//! The principal Hessian is the Schur complement of ∂²ψ/∂σ² on the free directions
//! (zero rows and columns on A), which gives the exact tangent. A and y come from a
//! small active-set Newton solve (≤ 3 unknowns, in log stretches). With one clamped
//! direction in the principal mode F = diag(s, 1, 1) this is P11 = min(P11_NH, b).
//!
//! It is well defined while each principal stress grows with its own stretch
//! (∂²ψ/∂σᵢ² > 0 on A), true for the Neo-Hookean law unless λ ≫ μ at stretches above e;
//! if the solve fails Ψ and P are NaN (`deform curves` then omits the point).
//!
//! **J ≤ 0.** A compressed direction is clamped at −b before its stretch reaches zero,
//! so y stays positive and Ψ_b is finite for every F, inverted ones included, with a
//! restoring stress of magnitude b: [`Material::invertible`] is true.

use std::sync::Arc;

use deform_core::material::{
    isotropic, lame_from_params, MaterialError, MaterialInfo, ParamSpec, Params,
};
use deform_core::math::{Mat3, Real, Vec3};
use deform_core::Material;

/// Name users type.
pub const NAME: &str = "bounded-neo-hookean";

/// The bound b on the principal nominal stresses, Pa.
pub const STRESS_BOUND: ParamSpec = ParamSpec::positive(
    "stress_bound",
    "Pa",
    "bound b on the magnitude of the principal nominal stresses",
);

/// Neo-Hookean (ln J) law with principal stresses bounded by `bound` (Pa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundedNeoHookean<T> {
    /// Shear modulus μ, Pa.
    pub mu: T,
    /// First Lamé parameter λ, Pa.
    pub lambda: T,
    /// Stress bound b, Pa.
    pub bound: T,
}

/// Clamped directions (0 free, ±1 clamped at ±b) and the unclamped point y.
struct Envelope<T> {
    y: Vec3<T>,
    active: [i8; 3],
}

impl<T: Real> BoundedNeoHookean<T> {
    /// From Lamé parameters and the bound (Pa).
    pub fn new(mu: f64, lambda: f64, bound: f64) -> Self {
        Self {
            mu: T::lit(mu),
            lambda: T::lit(lambda),
            bound: T::lit(bound),
        }
    }

    fn nh_psi(&self, y: &Vec3<T>) -> T {
        let l = y[0].ln() + y[1].ln() + y[2].ln();
        T::lit(0.5) * self.mu * (y.norm_squared() - T::lit(3.0)) - self.mu * l
            + T::lit(0.5) * self.lambda * l * l
    }

    fn nh_grad(&self, y: &Vec3<T>) -> Vec3<T> {
        let l = y[0].ln() + y[1].ln() + y[2].ln();
        y.map(|yi| self.mu * (yi - T::one() / yi) + self.lambda * l / yi)
    }

    fn nh_hess(&self, y: &Vec3<T>) -> Mat3<T> {
        let l = y[0].ln() + y[1].ln() + y[2].ln();
        Mat3::from_fn(|i, j| {
            if i == j {
                self.mu * (T::one() + T::one() / (y[i] * y[i]))
                    + self.lambda * (T::one() - l) / (y[i] * y[i])
            } else {
                self.lambda / (y[i] * y[j])
            }
        })
    }

    /// Solves gᵢ(y) = aᵢ b on the active set for y (yᵢ = σᵢ off it), Newton in ln y
    /// from the current y. ψ is not convex everywhere (far from rest when λ ≫ μ, or
    /// when the free stretches are extreme), and Newton can stall where gᵢ falls with
    /// its own stretch; if it does, it restarts from yᵢ = 1 and then from
    /// yᵢ = 10^(±k/2), k = 1…16, on the active set (+ for directions clamped at +b,
    /// − for those at −b), which brackets the root from the convex side.
    fn solve_active(&self, s: &Vec3<T>, active: &[i8; 3], y: &mut Vec3<T>) -> bool {
        let y0 = *y;
        if self.newton_active(s, active, y) {
            return true;
        }
        for k in 0..=16 {
            *y = y0;
            for i in 0..3 {
                if active[i] != 0 {
                    y[i] = T::lit(10f64.powf(active[i] as f64 * k as f64 * 0.5));
                }
            }
            if self.newton_active(s, active, y) {
                return true;
            }
        }
        false
    }

    /// One Newton solve of [`Self::solve_active`] from the given y.
    fn newton_active(&self, s: &Vec3<T>, active: &[i8; 3], y: &mut Vec3<T>) -> bool {
        let b = self.bound;
        // The residual is measured relative to the size of the terms of gᵢ, which can
        // exceed b by many orders of magnitude when a free stretch is extreme (an
        // absolute tolerance is then below their round-off and is never met).
        let tol = T::eps() * T::lit(64.0);
        let residual = |y: &Vec3<T>| -> (Vec3<T>, T) {
            let g = self.nh_grad(y);
            let l = (y[0].ln() + y[1].ln() + y[2].ln()).abs();
            let mut r = Vec3::zeros();
            let mut n = T::zero();
            for i in 0..3 {
                if active[i] != 0 {
                    r[i] = g[i] - T::lit(active[i] as f64) * b;
                    let scale = b
                        + self.mu * (y[i] + T::one() / y[i])
                        + self.lambda.abs() * (T::one() + l) / y[i];
                    n = n.max(r[i].abs() / scale);
                }
            }
            (r, n)
        };
        for i in 0..3 {
            if active[i] == 0 {
                y[i] = s[i];
            }
        }
        let (mut r, mut rn) = residual(y);
        for _ in 0..100 {
            if rn.is_finite() && rn <= tol {
                return true;
            }
            // Jacobian of r with respect to u = ln y on the active set; identity elsewhere.
            let h = self.nh_hess(y);
            let jac = Mat3::from_fn(|i, j| {
                if active[i] != 0 && active[j] != 0 {
                    h[(i, j)] * y[j]
                } else if i == j {
                    T::one()
                } else {
                    T::zero()
                }
            });
            let Some(inv) = jac.try_inverse() else {
                return false;
            };
            let mut du = -(inv * r);
            let cap = du.amax();
            if cap > T::one() {
                du /= cap;
            }
            let mut t = T::one();
            let mut improved = false;
            for _ in 0..40 {
                let yn = Vec3::from_fn(|i, _| {
                    if active[i] != 0 {
                        y[i] * (du[i] * t).exp()
                    } else {
                        y[i]
                    }
                });
                let (rn_new_vec, rn_new) = residual(&yn);
                if rn_new.is_finite() && rn_new < rn {
                    *y = yn;
                    r = rn_new_vec;
                    rn = rn_new;
                    improved = true;
                    break;
                }
                t *= T::lit(0.5);
            }
            if !improved {
                return rn.is_finite() && rn <= tol * T::lit(1e3);
            }
        }
        rn <= tol
    }

    /// The clamped set and the point y of the envelope at stretches `s`.
    fn envelope(&self, s: &Vec3<T>) -> Option<Envelope<T>> {
        let b = self.bound;
        let mut active = [0i8; 3];
        if s.iter().all(|&x| x > T::zero()) {
            let g = self.nh_grad(s);
            for i in 0..3 {
                if g[i] > b {
                    active[i] = 1;
                } else if g[i] < -b {
                    active[i] = -1;
                }
            }
        }
        for i in 0..3 {
            if !(s[i] > T::zero()) {
                active[i] = -1;
            }
        }
        let mut y = s.map(|x| if x > T::zero() { x } else { T::one() });
        let slack = T::eps() * T::lit(64.0);
        for _ in 0..12 {
            if !self.solve_active(s, &active, &mut y) {
                return None;
            }
            let g = self.nh_grad(&y);
            let mut changed = false;
            for i in 0..3 {
                let a = active[i];
                if a != 0 {
                    // A clamped direction whose stretch has not passed y is released.
                    if T::lit(a as f64) * (s[i] - y[i]) < -slack * s[i].abs().max(T::one()) {
                        active[i] = 0;
                        changed = true;
                    }
                } else if g[i].abs() > b * (T::one() + slack) {
                    active[i] = if g[i] > T::zero() { 1 } else { -1 };
                    y[i] = s[i];
                    changed = true;
                }
            }
            if !changed {
                return Some(Envelope { y, active });
            }
        }
        None
    }
}

impl<T: Real> isotropic::PrincipalEnergy<T> for BoundedNeoHookean<T> {
    fn psi(&self, s: &Vec3<T>) -> T {
        match self.envelope(s) {
            Some(e) => {
                let mut psi = self.nh_psi(&e.y);
                for i in 0..3 {
                    if e.active[i] != 0 {
                        psi += self.bound * T::lit(e.active[i] as f64) * (s[i] - e.y[i]);
                    }
                }
                psi
            }
            None => T::lit(f64::NAN),
        }
    }
    fn dpsi(&self, s: &Vec3<T>) -> Vec3<T> {
        match self.envelope(s) {
            Some(e) => {
                let mut g = self.nh_grad(&e.y);
                for i in 0..3 {
                    if e.active[i] != 0 {
                        g[i] = self.bound * T::lit(e.active[i] as f64);
                    }
                }
                g
            }
            None => Vec3::repeat(T::lit(f64::NAN)),
        }
    }
    fn d2psi(&self, s: &Vec3<T>) -> Mat3<T> {
        let Some(e) = self.envelope(s) else {
            return Mat3::repeat(T::lit(f64::NAN));
        };
        // Schur complement of the Neo-Hookean Hessian on the free directions.
        let mut h = self.nh_hess(&e.y);
        for k in 0..3 {
            if e.active[k] == 0 {
                continue;
            }
            let pivot = h[(k, k)];
            for i in 0..3 {
                for j in 0..3 {
                    if i != k && j != k {
                        let d = h[(i, k)] * h[(k, j)] / pivot;
                        h[(i, j)] -= d;
                    }
                }
            }
            for i in 0..3 {
                h[(i, k)] = T::zero();
                h[(k, i)] = T::zero();
            }
        }
        h
    }
}

impl<T: Real> Material<T> for BoundedNeoHookean<T> {
    fn energy_density(&self, f: &Mat3<T>) -> T {
        isotropic::energy_density(self, f)
    }
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> {
        isotropic::first_piola(self, f)
    }
    fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
        isotropic::first_piola_differential(self, f, df)
    }
    fn p_wave_modulus(&self) -> T {
        self.lambda + T::lit(2.0) * self.mu
    }
    fn stress_bound(&self) -> Option<T> {
        Some(self.bound)
    }
    fn invertible(&self) -> bool {
        true
    }
}

/// Description for the registry.
pub fn info() -> MaterialInfo {
    super::info(
        NAME,
        "Neo-Hookean (ln J) with principal nominal stresses bounded by stress_bound; energy continued C¹ past the bound",
        "μ/2 (I1 − 3) − μ ln J + λ/2 (ln J)² where |∂Ψ/∂σᵢ| ≤ b, continued with slope ±b beyond",
        "principal nominal stresses clamped at ±b; construction: infimal convolution of Neo-Hookean with b‖σ‖₁ (docs/materials.md)",
        &[STRESS_BOUND],
    )
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let (mu, lambda) = lame_from_params(NAME, &mut p)?;
    let bound = p.take_spec(NAME, &STRESS_BOUND)?;
    crate::plastic::compose(
        NAME,
        BoundedNeoHookean::<T>::new(mu, lambda, bound),
        mu,
        lambda,
        p,
        &[STRESS_BOUND.name],
    )
}
