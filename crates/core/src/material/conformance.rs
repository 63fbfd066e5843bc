//! Conformance checks every constitutive law must pass, as public functions so that
//! the built-ins (`deform-materials`), plugin laws seen through the ABI, and the stress
//! tests all run the same maths.
//!
//! Each `check_*` function takes one law in `f64` and one sample point and returns
//! `Ok` with the measured error or a [`ConformanceError`] saying which property failed,
//! where and by how much. [`check_material`] runs them all over seeded random
//! deformation gradients. The checks (`docs/conventions.md`, issue 2):
//!
//! * rest state: Ψ(I) = 0 and P(I) = 0 ([`check_rest_state`]);
//! * P = ∂Ψ/∂F by central differences, also at J < 0 when [`Material::invertible`]
//!   ([`check_stress_gradient`]);
//! * dP(F)[dF] = central difference of P along dF, and the 9×9 tangent agrees with dP
//!   ([`check_differential`]); the batched Kirchhoff stress equals P Fᵀ
//!   ([`check_kirchhoff`]);
//! * objectivity Ψ(RF) = Ψ(F), P(RF) = R P(F) ([`check_objectivity`]) and isotropy
//!   Ψ(FR) = Ψ(F), P(FR) = P(F) R ([`check_isotropy`]);
//! * small-strain limit: dP(I)[H] = 2μ sym H + λ tr H I (the linear law with the same
//!   μ, λ) and P(I + εH)/ε → the same ([`check_small_strain`]);
//! * plastic return: the result is on or inside the yield surface, the map is
//!   idempotent, det F = det Fe · det Fp is kept, det Fp stays 1 for isochoric models,
//!   the equivalent plastic strain never decreases ([`check_plastic_return`]).
//!
//! **Error measure.** Stress errors are relative to the stress scale
//! `max(‖P‖, 10⁻³ M)` (M = [`Material::p_wave_modulus`]; the floor keeps the rest state
//! from dividing by zero); the default tolerance is 10⁻⁶ ([`Tolerances`]).
//!
//! Random gradients are `R₁ diag(σ) R₂ᵀ` with the stretches drawn log-uniformly and
//! kept at least a few per cent apart ([`GradientRange`]): at J < 0 a principal-stretch
//! law is only C⁰ where two stretches have equal magnitude (the sign of det F moves
//! between them), and a finite difference across that seam measures nothing useful.

// `!(err < tol)` is deliberate throughout: a NaN error must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{Material, PlasticState};
use crate::math::{Mat3, Vec3};

/// A failed conformance check.
#[derive(Clone, Debug, PartialEq)]
pub struct ConformanceError {
    /// Which property failed (e.g. `"P = dPsi/dF"`).
    pub check: &'static str,
    /// The deformation gradient (or trial Fe) at which it failed.
    pub f: Mat3<f64>,
    /// What was measured.
    pub detail: String,
}

impl std::fmt::Display for ConformanceError {
    fn fmt(&self, fm: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let f = &self.f;
        write!(
            fm,
            "{} failed at F = [[{:.6}, {:.6}, {:.6}], [{:.6}, {:.6}, {:.6}], [{:.6}, {:.6}, {:.6}]] (det {:.4}): {}",
            self.check,
            f[(0, 0)],
            f[(0, 1)],
            f[(0, 2)],
            f[(1, 0)],
            f[(1, 1)],
            f[(1, 2)],
            f[(2, 0)],
            f[(2, 1)],
            f[(2, 2)],
            f.determinant(),
            self.detail
        )
    }
}

impl std::error::Error for ConformanceError {}

/// Tolerances of the checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Relative error allowed between P and the difference quotient of Ψ, and between
    /// dP and the difference quotient of P (default 10⁻⁶).
    pub derivative: f64,
    /// Relative error allowed in Ψ(RF) = Ψ(F) and its stress counterpart (default 10⁻⁹).
    pub symmetry: f64,
    /// Relative error allowed between the tangent at rest and the linear law (10⁻⁶).
    pub small_strain: f64,
    /// Absolute tolerance on the normalised yield function after a return (10⁻⁹).
    pub yield_surface: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            derivative: 1e-6,
            symmetry: 1e-9,
            small_strain: 1e-6,
            yield_surface: 1e-9,
        }
    }
}

/// A small deterministic generator (SplitMix64) for reproducible samples.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// A uniformly distributed rotation (from a random unit quaternion).
    pub fn rotation(&mut self) -> Mat3<f64> {
        loop {
            let q = [
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
            ];
            let n2: f64 = q.iter().map(|x| x * x).sum();
            if !(1e-4..=1.0).contains(&n2) {
                continue;
            }
            return rotation_from_quaternion(q);
        }
    }

    /// A matrix with entries uniform in `[-1, 1)`, scaled to unit Frobenius norm.
    pub fn direction(&mut self) -> Mat3<f64> {
        let m = Mat3::from_fn(|_, _| self.uniform(-1.0, 1.0));
        m / m.norm()
    }

    /// A random deformation gradient `R₁ diag(σ) R₂ᵀ` with stretches in `range`; with
    /// `inverted` the smallest stretch is negated, so det F < 0.
    pub fn gradient(&mut self, range: &GradientRange, inverted: bool) -> Mat3<f64> {
        let s = self.stretches(range);
        let mut s = Vec3::new(s[0], s[1], s[2]);
        if inverted {
            let k = s.imin();
            s[k] = -s[k];
        }
        self.rotation() * Mat3::from_diagonal(&s) * self.rotation().transpose()
    }

    /// Three stretches drawn log-uniformly in `range`, pairwise apart by `min_gap`
    /// (relative).
    pub fn stretches(&mut self, range: &GradientRange) -> [f64; 3] {
        let (lo, hi) = (range.min_stretch.ln(), range.max_stretch.ln());
        for _ in 0..1000 {
            let s = [
                self.uniform(lo, hi).exp(),
                self.uniform(lo, hi).exp(),
                self.uniform(lo, hi).exp(),
            ];
            let apart = |a: f64, b: f64| (a - b).abs() >= range.min_gap * a.max(b);
            if apart(s[0], s[1]) && apart(s[0], s[2]) && apart(s[1], s[2]) {
                return s;
            }
        }
        [
            range.max_stretch,
            range.min_stretch.sqrt() * range.max_stretch.sqrt(),
            range.min_stretch,
        ]
    }
}

/// Rotation matrix of a (not necessarily normalised) quaternion `[w, x, y, z]`.
pub fn rotation_from_quaternion(q: [f64; 4]) -> Mat3<f64> {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    Mat3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Range of the principal stretches of random gradients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradientRange {
    /// Smallest stretch magnitude (> 0).
    pub min_stretch: f64,
    /// Largest stretch magnitude.
    pub max_stretch: f64,
    /// Minimum relative distance between two stretches.
    pub min_gap: f64,
}

impl Default for GradientRange {
    /// Stretches in [0.5, 2], at least 3 % apart.
    fn default() -> Self {
        Self {
            min_stretch: 0.5,
            max_stretch: 2.0,
            min_gap: 0.03,
        }
    }
}

/// What the plastic checks may expect of a plastic model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlasticExpectation {
    /// The return lands on or inside the yield surface in one application and is
    /// idempotent (exact return maps: von Mises radial return, snow clamping). A
    /// heuristic return (Bargteil 2007) only has to converge when iterated: its fixed
    /// points are the admissible states.
    pub exact: bool,
    /// Plastic flow keeps det Fp (and so det Fe) unchanged.
    pub isochoric: bool,
}

/// Options of [`check_material`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConformanceOptions {
    /// Number of random gradients per check.
    pub samples: usize,
    /// Seed of the sample generator.
    pub seed: u64,
    /// Stretches of the random gradients.
    pub range: GradientRange,
    /// Whether the law is objective (Ψ(RF) = Ψ(F)); false only for the small-strain
    /// linear law, which is then checked for Ψ(RᵀFR) = Ψ(F) instead.
    pub objective: bool,
    /// Lamé parameters (μ, λ) in Pa for the small-strain check, if known.
    pub lame: Option<(f64, f64)>,
    /// Plastic expectations; `None` skips the plastic checks (they also need
    /// [`Material::has_plasticity`]).
    pub plastic: Option<PlasticExpectation>,
    /// Tolerances.
    pub tolerances: Tolerances,
}

impl Default for ConformanceOptions {
    fn default() -> Self {
        Self {
            samples: 50,
            seed: 0x5EED,
            range: GradientRange::default(),
            objective: true,
            lame: None,
            plastic: None,
            tolerances: Tolerances::default(),
        }
    }
}

/// Largest errors seen by [`check_material`] (all below their tolerances).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ConformanceSummary {
    /// Worst relative error of P against the difference quotient of Ψ.
    pub stress: f64,
    /// Worst relative error of dP against the difference quotient of P.
    pub differential: f64,
    /// Worst relative objectivity / isotropy error.
    pub symmetry: f64,
    /// Relative error of the tangent at rest against the linear law.
    pub small_strain: f64,
    /// Number of trial states that flowed plastically.
    pub plastic_flows: usize,
    /// Number of gradients with J < 0 checked.
    pub inverted_samples: usize,
}

fn fail(check: &'static str, f: &Mat3<f64>, detail: String) -> ConformanceError {
    ConformanceError {
        check,
        f: *f,
        detail,
    }
}

/// The stress scale errors are measured against: `max(‖P‖, 10⁻³ M)`.
pub fn stress_scale<M: Material<f64> + ?Sized>(m: &M, p: &Mat3<f64>) -> f64 {
    p.norm().max(1e-3 * m.p_wave_modulus().abs())
}

/// Ψ(I) = 0 and P(I) = 0 (to 10⁻¹² of M).
pub fn check_rest_state<M: Material<f64> + ?Sized>(m: &M) -> Result<(), ConformanceError> {
    let i = Mat3::identity();
    let scale = m.p_wave_modulus().abs().max(f64::MIN_POSITIVE);
    let psi = m.energy_density(&i);
    if !(psi.abs() <= 1e-12 * scale) {
        return Err(fail(
            "Psi(I) = 0",
            &i,
            format!("Psi(I) = {psi:e} (M = {scale:e})"),
        ));
    }
    let p = m.first_piola(&i);
    if !(p.norm() <= 1e-12 * scale) {
        return Err(fail(
            "P(I) = 0",
            &i,
            format!("|P(I)| = {:e} (M = {scale:e})", p.norm()),
        ));
    }
    Ok(())
}

/// Central-difference step for a gradient: 10⁻⁶ of its smallest stretch magnitude
/// (at most 10⁻⁶).
fn fd_step(f: &Mat3<f64>) -> f64 {
    let s = crate::math::svd3(f).sigma;
    1e-6 * s[2].abs().clamp(1e-3, 1.0)
}

/// P(F) against the central difference of Ψ in each of the nine entries of F; returns
/// the relative error.
pub fn check_stress_gradient<M: Material<f64> + ?Sized>(
    m: &M,
    f: &Mat3<f64>,
    tol: &Tolerances,
) -> Result<f64, ConformanceError> {
    let p = m.first_piola(f);
    let h = fd_step(f);
    let fd = Mat3::from_fn(|r, c| {
        let mut fp = *f;
        let mut fm = *f;
        fp[(r, c)] += h;
        fm[(r, c)] -= h;
        (m.energy_density(&fp) - m.energy_density(&fm)) / (2.0 * h)
    });
    let err = (p - fd).norm() / stress_scale(m, &p);
    if err < tol.derivative {
        Ok(err)
    } else {
        Err(fail(
            "P = dPsi/dF",
            f,
            format!(
                "relative error {err:e} >= {:e}; P = {p:?}, difference quotient = {fd:?}",
                tol.derivative
            ),
        ))
    }
}

/// dP(F)[dF] against the central difference of P along dF, and the 9×9 tangent
/// against dP; returns the relative error.
pub fn check_differential<M: Material<f64> + ?Sized>(
    m: &M,
    f: &Mat3<f64>,
    df: &Mat3<f64>,
    tol: &Tolerances,
) -> Result<f64, ConformanceError> {
    let dp = m.first_piola_differential(f, df);
    let h = fd_step(f) / df.norm().max(f64::MIN_POSITIVE);
    let fd = (m.first_piola(&(f + df * h)) - m.first_piola(&(f - df * h))) / (2.0 * h);
    let scale = dp.norm().max(1e-3 * m.p_wave_modulus().abs() * df.norm());
    let err = (dp - fd).norm() / scale;
    if !(err < tol.derivative) {
        return Err(fail(
            "dP = d(P)[dF]",
            f,
            format!(
                "relative error {err:e} >= {:e}; dP = {dp:?}, difference quotient = {fd:?}",
                tol.derivative
            ),
        ));
    }
    let k = m.tangent(f);
    let v = nalgebra::SVector::<f64, 9>::from_fn(|i, _| df[(i % 3, i / 3)]);
    let kv = k * v;
    let kdp = Mat3::from_fn(|r, c| kv[3 * c + r]);
    let terr = (kdp - dp).norm() / scale;
    if !(terr < 1e-10) {
        return Err(fail(
            "tangent = dP",
            f,
            format!("relative error {terr:e} between tangent(F) vec(dF) and dP"),
        ));
    }
    Ok(err)
}

/// The batched Kirchhoff stress (what MPM scatters; laws may override it with a fast
/// path) equals P(F) Fᵀ to `tol.symmetry` relative to ‖P‖ ‖F‖.
pub fn check_kirchhoff<M: Material<f64> + ?Sized>(
    m: &M,
    f: &Mat3<f64>,
    tol: &Tolerances,
) -> Result<f64, ConformanceError> {
    let p = m.first_piola(f);
    let want = p * f.transpose();
    let mut got = [Mat3::zeros()];
    m.kirchhoff_batch(std::slice::from_ref(f), &mut got);
    let err = (got[0] - want).norm() / (stress_scale(m, &p) * f.norm());
    if err < tol.symmetry {
        Ok(err)
    } else {
        Err(fail(
            "kirchhoff_batch = P F^T",
            f,
            format!("relative error {err:e}: {:?} vs {want:?}", got[0]),
        ))
    }
}

/// Ψ(RF) = Ψ(F) and P(RF) = R P(F); returns the relative error.
pub fn check_objectivity<M: Material<f64> + ?Sized>(
    m: &M,
    f: &Mat3<f64>,
    r: &Mat3<f64>,
    tol: &Tolerances,
) -> Result<f64, ConformanceError> {
    symmetry(m, f, &(r * f), |p| r * p, "Psi(RF) = Psi(F)", tol)
}

/// Ψ(FR) = Ψ(F) and P(FR) = P(F) R; returns the relative error.
pub fn check_isotropy<M: Material<f64> + ?Sized>(
    m: &M,
    f: &Mat3<f64>,
    r: &Mat3<f64>,
    tol: &Tolerances,
) -> Result<f64, ConformanceError> {
    symmetry(m, f, &(f * r), |p| p * r, "Psi(FR) = Psi(F)", tol)
}

/// Ψ(RᵀFR) = Ψ(F) and P(RᵀFR) = Rᵀ P(F) R: the material symmetry of a small-strain law,
/// which is isotropic but not objective. Returns the relative error.
pub fn check_small_strain_isotropy<M: Material<f64> + ?Sized>(
    m: &M,
    f: &Mat3<f64>,
    r: &Mat3<f64>,
    tol: &Tolerances,
) -> Result<f64, ConformanceError> {
    symmetry(
        m,
        f,
        &(r.transpose() * f * r),
        |p| r.transpose() * p * r,
        "Psi(R^T F R) = Psi(F)",
        tol,
    )
}

fn symmetry<M: Material<f64> + ?Sized>(
    m: &M,
    f: &Mat3<f64>,
    g: &Mat3<f64>,
    map_p: impl Fn(&Mat3<f64>) -> Mat3<f64>,
    check: &'static str,
    tol: &Tolerances,
) -> Result<f64, ConformanceError> {
    let (a, b) = (m.energy_density(f), m.energy_density(g));
    let escale = a.abs().max(1e-3 * m.p_wave_modulus().abs());
    let e_err = (a - b).abs() / escale;
    let pf = m.first_piola(f);
    let pg = m.first_piola(g);
    let p_err = (map_p(&pf) - pg).norm() / stress_scale(m, &pf);
    let err = e_err.max(p_err);
    if err < tol.symmetry {
        Ok(err)
    } else {
        Err(fail(
            check,
            f,
            format!(
                "energy {a:e} vs {b:e}, stress relative error {p_err:e} (tolerance {:e})",
                tol.symmetry
            ),
        ))
    }
}

/// The small-strain limit equals the linear law with Lamé parameters μ, λ (Pa):
/// dP(I)[H] = 2μ sym H + λ tr H I to `tol.small_strain`, and the secant
/// P(I + εH)/ε (ε = 10⁻⁷) to 10⁻⁵, for a direction `h`. Returns the tangent's error.
pub fn check_small_strain<M: Material<f64> + ?Sized>(
    m: &M,
    mu: f64,
    lambda: f64,
    h: &Mat3<f64>,
    tol: &Tolerances,
) -> Result<f64, ConformanceError> {
    let i = Mat3::identity();
    let linear = (h + h.transpose()) * mu + i * (lambda * h.trace());
    let scale = linear
        .norm()
        .max(1e-3 * (lambda + 2.0 * mu).abs() * h.norm());
    let dp = m.first_piola_differential(&i, h);
    let err = (dp - linear).norm() / scale;
    if !(err < tol.small_strain) {
        return Err(fail(
            "small-strain limit (tangent at rest)",
            &(i + h),
            format!("dP(I)[H] = {dp:?}, linear law 2mu sym H + lambda tr H I = {linear:?}, relative error {err:e}"),
        ));
    }
    let eps = 1e-7;
    let secant = m.first_piola(&(i + h * eps)) / eps;
    let serr = (secant - linear).norm() / scale;
    if !(serr < 1e-5) {
        return Err(fail(
            "small-strain limit (secant)",
            &(i + h * eps),
            format!(
                "P(I + eps H)/eps = {secant:?}, linear law = {linear:?}, relative error {serr:e}"
            ),
        ));
    }
    Ok(err)
}

/// Checks one plastic return from trial `fe` and `state`; returns whether it flowed.
///
/// * admissible trial (yield function ≤ 0): no flow;
/// * det Fe · det Fp is kept (F = Fe Fp is not changed by the return), and det Fp is
///   unchanged for isochoric models; the equivalent plastic strain does not decrease;
/// * exact models: the result is on or inside the yield surface (yield function ≤
///   `tol.yield_surface`) and a second return changes nothing;
/// * heuristic models: iterating the return (at most 200 times) reaches the yield
///   surface (the yield function need not fall at every step).
pub fn check_plastic_return<M: Material<f64> + ?Sized>(
    m: &M,
    fe: &Mat3<f64>,
    state: &PlasticState<f64>,
    expect: &PlasticExpectation,
    tol: &Tolerances,
) -> Result<bool, ConformanceError> {
    let Some(f0) = m.yield_function(fe, state) else {
        return Err(fail(
            "yield function",
            fe,
            "a plastic law must report its yield function".into(),
        ));
    };
    let Some((fe1, s1)) = m.plastic_return(fe, state) else {
        if f0 > tol.yield_surface && fe.determinant() > 0.0 {
            return Err(fail(
                "plastic return",
                fe,
                format!("no flow although the yield function is {f0:e} > 0"),
            ));
        }
        return Ok(false);
    };
    if f0 <= 0.0 {
        return Err(fail(
            "plastic return",
            fe,
            format!("flowed although admissible (yield function {f0:e})"),
        ));
    }
    check_one_step(fe, state, &fe1, &s1, expect)?;
    let Some(f1) = m.yield_function(&fe1, &s1) else {
        return Err(fail(
            "yield function",
            &fe1,
            "yield function vanished after the return".into(),
        ));
    };
    if expect.exact {
        if !(f1 <= tol.yield_surface) {
            return Err(fail(
                "return onto the yield surface",
                fe,
                format!("yield function {f0:e} before, {f1:e} after the return"),
            ));
        }
        if let Some((fe2, s2)) = m.plastic_return(&fe1, &s1) {
            let d = (fe2 - fe1).norm() / fe1.norm();
            let ds = (s2.plastic_strain - s1.plastic_strain).abs()
                + (s2.volume_ratio - s1.volume_ratio).abs();
            if !(d < 1e-10 && ds < 1e-10) {
                return Err(fail(
                    "idempotent return",
                    fe,
                    format!("second return moved Fe by {d:e} (relative) and the state by {ds:e}"),
                ));
            }
        }
    } else {
        let (mut fe_k, mut s_k, mut f_k) = (fe1, s1, f1);
        let mut iterations = 1;
        while f_k > tol.yield_surface {
            if iterations >= 200 {
                return Err(fail(
                    "iterated return converges",
                    fe,
                    format!("yield function still {f_k:e} after 200 returns"),
                ));
            }
            let Some((fe_n, s_n)) = m.plastic_return(&fe_k, &s_k) else {
                break;
            };
            check_one_step(&fe_k, &s_k, &fe_n, &s_n, expect)?;
            // Not required to fall at every step: with a law that softens (StVK in
            // strong compression) the heuristic can overshoot before it settles.
            let f_n = m.yield_function(&fe_n, &s_n).unwrap_or(f64::NAN);
            if !f_n.is_finite() {
                return Err(fail(
                    "iterated return stays finite",
                    fe,
                    format!("yield function {f_n} after return {iterations}"),
                ));
            }
            (fe_k, s_k, f_k) = (fe_n, s_n, f_n);
            iterations += 1;
        }
    }
    Ok(true)
}

fn check_one_step(
    fe: &Mat3<f64>,
    state: &PlasticState<f64>,
    fe1: &Mat3<f64>,
    s1: &PlasticState<f64>,
    expect: &PlasticExpectation,
) -> Result<(), ConformanceError> {
    if !(fe1.iter().all(|x| x.is_finite())
        && s1.plastic_strain.is_finite()
        && s1.volume_ratio.is_finite())
    {
        return Err(fail(
            "finite return",
            fe,
            format!("non-finite result {fe1:?}, {s1:?}"),
        ));
    }
    let j_total_before = fe.determinant() * state.volume_ratio;
    let j_total_after = fe1.determinant() * s1.volume_ratio;
    if !((j_total_after - j_total_before).abs() <= 1e-10 * j_total_before.abs()) {
        return Err(fail(
            "det F = det Fe det Fp kept",
            fe,
            format!("det Fe det Fp = {j_total_before:e} before, {j_total_after:e} after"),
        ));
    }
    if expect.isochoric
        && !((s1.volume_ratio - state.volume_ratio).abs() <= 1e-10 * state.volume_ratio.abs())
    {
        return Err(fail(
            "isochoric flow keeps det Fp",
            fe,
            format!(
                "det Fp went from {} to {}",
                state.volume_ratio, s1.volume_ratio
            ),
        ));
    }
    if !(s1.plastic_strain >= state.plastic_strain) {
        return Err(fail(
            "plastic strain never decreases",
            fe,
            format!("{} -> {}", state.plastic_strain, s1.plastic_strain),
        ));
    }
    Ok(())
}

/// Runs every check on `m` over `opts.samples` seeded random gradients (and as many
/// with J < 0 when the law is invertible), plus the plastic checks on trial states
/// from mildly to far beyond yield. Returns the worst errors seen.
pub fn check_material<M: Material<f64> + ?Sized>(
    m: &M,
    opts: &ConformanceOptions,
) -> Result<ConformanceSummary, ConformanceError> {
    let tol = &opts.tolerances;
    let mut rng = Rng::new(opts.seed);
    let mut sum = ConformanceSummary::default();
    check_rest_state(m)?;
    let inversions: &[bool] = if m.invertible() {
        &[false, true]
    } else {
        &[false]
    };
    for &inverted in inversions {
        for _ in 0..opts.samples {
            let f = rng.gradient(&opts.range, inverted);
            sum.inverted_samples += inverted as usize;
            sum.stress = sum.stress.max(check_stress_gradient(m, &f, tol)?);
            let df = rng.direction();
            sum.differential = sum.differential.max(check_differential(m, &f, &df, tol)?);
            check_kirchhoff(m, &f, tol)?;
            let r = rng.rotation();
            let e = if opts.objective {
                check_objectivity(m, &f, &r, tol)?.max(check_isotropy(m, &f, &r, tol)?)
            } else {
                check_small_strain_isotropy(m, &f, &r, tol)?
            };
            sum.symmetry = sum.symmetry.max(e);
        }
    }
    if let Some((mu, lambda)) = opts.lame {
        for _ in 0..opts.samples.min(10) {
            let h = rng.direction();
            sum.small_strain = sum
                .small_strain
                .max(check_small_strain(m, mu, lambda, &h, tol)?);
        }
    }
    if let Some(expect) = &opts.plastic {
        if !m.has_plasticity() {
            return Err(fail(
                "has_plasticity",
                &Mat3::identity(),
                "plastic checks asked of an elastic law".into(),
            ));
        }
        for k in 0..opts.samples {
            // From tiny to large deviatoric strains, with and without prior hardening.
            let spread: f64 = [1e-4, 1e-3, 1e-2, 0.1, 0.3, 0.6][k % 6];
            let range = GradientRange {
                min_stretch: (-spread).exp(),
                max_stretch: spread.exp(),
                min_gap: 0.0,
            };
            let fe = rng.gradient(&range, false);
            let state = PlasticState {
                plastic_strain: if k % 2 == 0 {
                    0.0
                } else {
                    rng.uniform(0.0, 0.5)
                },
                volume_ratio: if expect.isochoric {
                    1.0
                } else {
                    rng.uniform(0.8, 1.2)
                },
            };
            if check_plastic_return(m, &fe, &state, expect, tol)? {
                sum.plastic_flows += 1;
            }
        }
    }
    Ok(sum)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A law with a deliberate error in P, which the gradient check must catch.
    struct Wrong;
    impl Material<f64> for Wrong {
        fn energy_density(&self, f: &Mat3<f64>) -> f64 {
            let e = (f.transpose() * f - Mat3::identity()) * 0.5;
            e.norm_squared()
        }
        fn first_piola(&self, f: &Mat3<f64>) -> Mat3<f64> {
            let e = (f.transpose() * f - Mat3::identity()) * 0.5;
            f * e * 2.1 // should be 2.0
        }
        fn first_piola_differential(&self, _f: &Mat3<f64>, _df: &Mat3<f64>) -> Mat3<f64> {
            Mat3::zeros()
        }
        fn p_wave_modulus(&self) -> f64 {
            2.0
        }
    }

    #[test]
    fn catches_a_wrong_stress() {
        let mut rng = Rng::new(1);
        let f = rng.gradient(&GradientRange::default(), false);
        let err = check_stress_gradient(&Wrong, &f, &Tolerances::default()).unwrap_err();
        assert_eq!(err.check, "P = dPsi/dF");
        assert!(check_differential(&Wrong, &f, &rng.direction(), &Tolerances::default()).is_err());
        check_rest_state(&Wrong).unwrap();
    }

    #[test]
    fn random_gradients_have_the_asked_sign_and_stretches() {
        let mut rng = Rng::new(2);
        let range = GradientRange::default();
        for k in 0..200 {
            let inv = k % 2 == 1;
            let f = rng.gradient(&range, inv);
            assert_eq!(f.determinant() < 0.0, inv);
            let s = crate::math::svd3(&f).sigma;
            assert!(
                s[0] <= range.max_stretch * (1.0 + 1e-12)
                    && s[2].abs() >= range.min_stretch * (1.0 - 1e-12)
            );
            let r = rng.rotation();
            assert!((r.transpose() * r - Mat3::identity()).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
        }
    }
}
