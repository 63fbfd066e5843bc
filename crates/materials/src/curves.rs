//! Homogeneous stress–stretch curves: the engine of `deform curves`.
//!
//! For a stretch s along x the deformation gradient is diagonal:
//!
//! | [`Mode`] | F | unknowns, solved so that |
//! |---|---|---|
//! | `uniaxial` | diag(s, a, b) | P22 = P33 = 0 (free lateral faces) |
//! | `equibiaxial` | diag(s, s, c) | P33 = 0 |
//! | `planar` | diag(s, 1, c) | P33 = 0 (planar / pure shear) |
//! | `principal` | diag(s, 1, 1) | nothing (one principal stretch, the others held at 1) |
//!
//! and the reported stress is P11 (nominal, Pa) or σ11 = P11 F11 / J (Cauchy, Pa).
//! The lateral stretches are found by Newton's method in log stretches with the
//! material's own tangent dP and a backtracking line search, iterated to round-off,
//! with a bisection fallback on the symmetric branch (a = b for uniaxial). A sweep
//! starts at the stretch nearest 1 and continues outwards in both directions, each
//! point starting from its neighbour's solution, so the curve follows the branch that
//! passes through the rest state. A point where the solve fails, or where the stress is
//! not finite (e.g. J ≤ 0 for a log-J law), is reported as a [`PointFailure`], never as
//! a number.

use deform_core::math::{Mat3, Real, Vec3};
use deform_core::Material;

/// Which homogeneous deformation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// F = diag(s, a, b), lateral stresses zero.
    Uniaxial,
    /// F = diag(s, s, c), P33 = 0.
    Equibiaxial,
    /// F = diag(s, 1, c), P33 = 0.
    Planar,
    /// F = diag(s, 1, 1).
    Principal,
}

impl Mode {
    /// Every mode, in the order of the docs.
    pub const ALL: [Mode; 4] = [
        Mode::Uniaxial,
        Mode::Equibiaxial,
        Mode::Planar,
        Mode::Principal,
    ];

    /// The name users type.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Uniaxial => "uniaxial",
            Mode::Equibiaxial => "equibiaxial",
            Mode::Planar => "planar",
            Mode::Principal => "principal",
        }
    }

    /// Diagonal indices solved for (stress zero there).
    fn free(self) -> &'static [usize] {
        match self {
            Mode::Uniaxial => &[1, 2],
            Mode::Equibiaxial | Mode::Planar => &[2],
            Mode::Principal => &[],
        }
    }

    /// The diagonal of F for stretch `s` and free stretches `lateral` (used at
    /// [`Mode::free`] indices).
    fn diagonal<T: Real>(self, s: T, lateral: &[T; 2]) -> Vec3<T> {
        match self {
            Mode::Uniaxial => Vec3::new(s, lateral[0], lateral[1]),
            Mode::Equibiaxial => Vec3::new(s, s, lateral[0]),
            Mode::Planar => Vec3::new(s, T::one(), lateral[0]),
            Mode::Principal => Vec3::new(s, T::one(), T::one()),
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = CurveError;
    fn from_str(s: &str) -> Result<Self, CurveError> {
        Mode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| CurveError::UnknownMode(s.to_string()))
    }
}

/// Which stress is reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StressMeasure {
    /// First Piola–Kirchhoff P11, force per reference area, Pa.
    Nominal,
    /// Cauchy σ11, force per current area, Pa.
    Cauchy,
}

impl StressMeasure {
    /// The name users type.
    pub fn name(self) -> &'static str {
        match self {
            StressMeasure::Nominal => "nominal",
            StressMeasure::Cauchy => "cauchy",
        }
    }
}

impl std::str::FromStr for StressMeasure {
    type Err = CurveError;
    fn from_str(s: &str) -> Result<Self, CurveError> {
        match s {
            "nominal" => Ok(StressMeasure::Nominal),
            "cauchy" => Ok(StressMeasure::Cauchy),
            _ => Err(CurveError::UnknownMeasure(s.to_string())),
        }
    }
}

/// Bad curve input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CurveError {
    /// `--stretch` is not `start:stop:step` with 0 < start ≤ stop, step > 0.
    #[error("invalid stretch range `{text}`: {why} (expected start:stop:step, e.g. 0.3:3.0:0.05)")]
    MalformedStretch {
        /// What was given.
        text: String,
        /// What is wrong with it.
        why: String,
    },
    /// Unknown mode name.
    #[error("unknown mode `{0}` (expected uniaxial, equibiaxial, planar or principal)")]
    UnknownMode(String),
    /// Unknown stress measure.
    #[error("unknown stress measure `{0}` (expected nominal or cauchy)")]
    UnknownMeasure(String),
}

/// Why one point of a curve has no value.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum PointFailure {
    /// The lateral stress equations had no solution the solver could find.
    #[error("no lateral stretch found that makes the lateral stresses vanish")]
    NoLateralSolution,
    /// The stress at the point is not finite (outside the law's domain, e.g. J ≤ 0).
    #[error("the stress is not finite (outside the model's domain)")]
    NonFinite,
}

/// An inclusive stretch range `start:stop:step` (dimensionless stretches).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StretchRange {
    /// First stretch (> 0).
    pub start: f64,
    /// Last stretch (≥ start), always included.
    pub stop: f64,
    /// Increment (> 0).
    pub step: f64,
}

/// Most points a range may have.
pub const MAX_POINTS: usize = 1_000_000;

impl std::str::FromStr for StretchRange {
    type Err = CurveError;
    fn from_str(text: &str) -> Result<Self, CurveError> {
        let bad = |why: &str| CurveError::MalformedStretch {
            text: text.to_string(),
            why: why.to_string(),
        };
        let parts: Vec<&str> = text.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("it needs exactly three numbers separated by `:`"));
        }
        let mut v = [0.0; 3];
        for (slot, (part, name)) in v
            .iter_mut()
            .zip(parts.iter().zip(["start", "stop", "step"]))
        {
            *slot = part
                .trim()
                .parse::<f64>()
                .map_err(|_| bad(&format!("{name} `{part}` is not a number")))?;
            if !slot.is_finite() {
                return Err(bad(&format!("{name} `{part}` is not finite")));
            }
        }
        let [start, stop, step] = v;
        if start <= 0.0 {
            return Err(bad("start must be > 0 (a stretch)"));
        }
        if stop < start {
            return Err(bad("stop must be >= start"));
        }
        if step <= 0.0 {
            return Err(bad("step must be > 0"));
        }
        if (stop - start) / step > MAX_POINTS as f64 {
            return Err(bad(&format!("more than {MAX_POINTS} points")));
        }
        Ok(StretchRange { start, stop, step })
    }
}

impl StretchRange {
    /// The stretches start, start + step, …, stop (stop included even when the range is
    /// not a whole number of steps), each rounded to 12 significant digits so that what
    /// is printed is exactly what was evaluated.
    pub fn values(&self) -> Vec<f64> {
        let round = |x: f64| {
            let mag = 10f64.powi(11 - x.abs().log10().floor() as i32);
            (x * mag).round() / mag
        };
        let n = ((self.stop - self.start) / self.step + 1e-9).floor() as usize;
        let mut out: Vec<f64> = (0..=n)
            .map(|k| round(self.start + k as f64 * self.step))
            .collect();
        let last = *out.last().unwrap_or(&self.start);
        if self.stop - last > 1e-9 * self.step {
            out.push(self.stop);
        }
        out
    }
}

/// The homogeneous deformation gradient of `mode` at stretch `s` with lateral
/// stretches solved; `lateral` is the starting guess and receives the solution.
pub fn deformation<T: Real, M: Material<T> + ?Sized>(
    m: &M,
    mode: Mode,
    s: T,
    lateral: &mut [T; 2],
) -> Result<Mat3<T>, PointFailure> {
    let free = mode.free();
    if free.is_empty() {
        return Ok(Mat3::from_diagonal(&mode.diagonal(s, lateral)));
    }
    let start = *lateral;
    if let Some(sol) = newton(m, mode, s, start) {
        *lateral = sol;
        return Ok(Mat3::from_diagonal(&mode.diagonal(s, &sol)));
    }
    if let Some(sol) = bisect(m, mode, s) {
        *lateral = sol;
        return Ok(Mat3::from_diagonal(&mode.diagonal(s, &sol)));
    }
    Err(PointFailure::NoLateralSolution)
}

/// Stress scale of a residual: the stresses around, with the P-wave modulus as floor.
fn residual<T: Real, M: Material<T> + ?Sized>(
    m: &M,
    mode: Mode,
    s: T,
    lat: &[T; 2],
) -> ([T; 2], T, Mat3<T>) {
    let f = Mat3::from_diagonal(&mode.diagonal(s, lat));
    let p = m.first_piola(&f);
    let free = mode.free();
    let mut r = [T::zero(); 2];
    let mut n = T::zero();
    for (k, &i) in free.iter().enumerate() {
        r[k] = p[(i, i)];
        n = n.max(r[k].abs());
    }
    if !n.is_finite() {
        n = T::lit(f64::INFINITY);
    }
    (r, n, p)
}

/// Largest residual accepted as a solution (a sanity bound far above round-off; the
/// iteration itself runs until its steps stop improving the residual).
fn accept<T: Real, M: Material<T> + ?Sized>(m: &M, p: &Mat3<T>) -> T {
    let scale = m.p_wave_modulus().abs().max(p.abs().max());
    scale * T::eps().sqrt() * T::lit(1e-2)
}

/// Newton in u = ln(lateral) with the material tangent and backtracking.
fn newton<T: Real, M: Material<T> + ?Sized>(
    m: &M,
    mode: Mode,
    s: T,
    start: [T; 2],
) -> Option<[T; 2]> {
    let free = mode.free();
    let n = free.len();
    let mut lat = start;
    for l in lat.iter_mut() {
        if !(*l > T::zero() && l.is_finite()) {
            *l = T::one();
        }
    }
    let (mut r, mut rn, mut p) = residual(m, mode, s, &lat);
    let mut stalls = 0;
    for _ in 0..200 {
        if rn <= accept(m, &p) * T::eps().sqrt() {
            break; // at round-off
        }
        let f = Mat3::from_diagonal(&mode.diagonal(s, &lat));
        // Jacobian ∂r_k/∂u_l = dP[e_j e_jᵀ]_(i,i) · lateral_l with i = free[k], j = free[l].
        let mut jac = [[T::zero(); 2]; 2];
        for (l, &j) in free.iter().enumerate() {
            let mut df = Mat3::zeros();
            df[(j, j)] = lat[l];
            let dp = m.first_piola_differential(&f, &df);
            for (k, &i) in free.iter().enumerate() {
                jac[k][l] = dp[(i, i)];
            }
        }
        let du = if n == 1 {
            [-r[0] / jac[0][0], T::zero()]
        } else {
            let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
            [
                -(jac[1][1] * r[0] - jac[0][1] * r[1]) / det,
                -(-jac[1][0] * r[0] + jac[0][0] * r[1]) / det,
            ]
        };
        if !(du[0].is_finite() && du[1].is_finite()) {
            break;
        }
        // Cap the step at a factor e per iteration, then backtrack.
        let cap = du[0].abs().max(du[1].abs());
        let scale = if cap > T::one() {
            T::one() / cap
        } else {
            T::one()
        };
        let mut t = scale;
        let mut improved = false;
        for _ in 0..40 {
            let trial = [lat[0] * (du[0] * t).exp(), lat[1] * (du[1] * t).exp()];
            let (r2, rn2, p2) = residual(m, mode, s, &trial);
            if rn2 < rn {
                lat = trial;
                (r, rn, p) = (r2, rn2, p2);
                improved = true;
                break;
            }
            t *= T::lit(0.5);
        }
        if !improved {
            stalls += 1;
            if stalls > 1 {
                break;
            }
        } else {
            stalls = 0;
        }
    }
    let _ = (r, rn);
    (lat.iter().take(n).all(|x| *x > T::zero() && x.is_finite()) && solved(m, mode, s, &lat, &p))
        .then_some(lat)
}

/// Whether `lat` solves the lateral equations: the lateral *Cauchy* stresses
/// σᵢᵢ = Pᵢᵢ Fᵢᵢ / J vanish to [`accept`]. Testing σ rather than P rejects the spurious
/// collapsed roots Fᵢᵢ → 0 where Pᵢᵢ = Fᵢᵢ Sᵢᵢ → 0 without Sᵢᵢ = 0 (StVK in tension).
fn solved<T: Real, M: Material<T> + ?Sized>(
    m: &M,
    mode: Mode,
    s: T,
    lat: &[T; 2],
    p: &Mat3<T>,
) -> bool {
    let d = mode.diagonal(s, lat);
    let j = d.product();
    if !(j > T::zero() && j.is_finite()) {
        return false;
    }
    let tol = accept(m, p);
    mode.free()
        .iter()
        .all(|&i| (p[(i, i)] * d[i] / j).abs() <= tol)
}

/// Bisection on the symmetric branch (all free stretches equal) in ln stretch over
/// [10⁻⁴, 10⁴]: the first sign change of the lateral stress walking out from 1.
fn bisect<T: Real, M: Material<T> + ?Sized>(m: &M, mode: Mode, s: T) -> Option<[T; 2]> {
    let g = |u: T| -> T {
        let x = u.exp();
        let (r, _, _) = residual(m, mode, s, &[x, x]);
        r[0]
    };
    let g0 = g(T::zero());
    if !g0.is_finite() {
        return None;
    }
    // Walk out from ln 1 = 0 in both directions for a bracket.
    let step = T::lit(0.05);
    let (mut lo, mut hi) = (None, None);
    for k in 1..=185 {
        for dir in [T::one(), -T::one()] {
            let u = dir * step * T::lit(k as f64);
            let gu = g(u);
            if gu.is_finite() && (gu > T::zero()) != (g0 > T::zero()) {
                let prev = dir * step * T::lit((k - 1) as f64);
                lo = Some(prev);
                hi = Some(u);
                break;
            }
        }
        if lo.is_some() {
            break;
        }
    }
    let (mut a, mut b) = (lo?, hi?);
    let mut ga = g(a);
    for _ in 0..200 {
        let mid = T::lit(0.5) * (a + b);
        if mid == a || mid == b {
            break;
        }
        let gm = g(mid);
        if !gm.is_finite() {
            return None;
        }
        if (gm > T::zero()) == (ga > T::zero()) {
            a = mid;
            ga = gm;
        } else {
            b = mid;
        }
    }
    let x = (T::lit(0.5) * (a + b)).exp();
    let (_, _, p) = residual(m, mode, s, &[x, x]);
    solved(m, mode, s, &[x, x], &p).then_some([x, x])
}

/// The reported stress (Pa) at stretch `s`, with lateral stretches solved from the
/// guess `lateral` (updated).
pub fn stress_at<T: Real, M: Material<T> + ?Sized>(
    m: &M,
    mode: Mode,
    measure: StressMeasure,
    s: T,
    lateral: &mut [T; 2],
) -> Result<T, PointFailure> {
    let f = deformation(m, mode, s, lateral)?;
    let p = m.first_piola(&f);
    let j = f.determinant();
    let value = match measure {
        StressMeasure::Nominal => p[(0, 0)],
        StressMeasure::Cauchy => p[(0, 0)] * f[(0, 0)] / j,
    };
    if value.is_finite() && j > T::zero() {
        Ok(value)
    } else {
        Err(PointFailure::NonFinite)
    }
}

/// A whole curve: one result per stretch of `stretches` (Pa), computed in precision
/// `T` and widened to `f64`. The sweep starts at the stretch nearest 1 and continues
/// outwards, so each lateral solve starts from its neighbour's solution.
pub fn curve<T: Real, M: Material<T> + ?Sized>(
    m: &M,
    mode: Mode,
    measure: StressMeasure,
    stretches: &[f64],
) -> Vec<Result<f64, PointFailure>> {
    let mut out = vec![Err(PointFailure::NoLateralSolution); stretches.len()];
    if stretches.is_empty() {
        return out;
    }
    let centre = (0..stretches.len())
        .min_by(|&a, &b| {
            (stretches[a].ln().abs())
                .partial_cmp(&stretches[b].ln().abs())
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .unwrap_or(0);
    let start = initial_guess::<T>(mode, stretches[centre]);
    let mut run = |indices: &mut dyn Iterator<Item = usize>| {
        let mut lateral = start;
        for i in indices {
            let r = stress_at(m, mode, measure, T::lit(stretches[i]), &mut lateral);
            if r.is_err() {
                lateral = initial_guess::<T>(mode, stretches[i]);
            }
            out[i] = r.map(Real::to_f64);
        }
    };
    run(&mut (centre..stretches.len()));
    run(&mut (0..centre).rev());
    out
}

/// The incompressible guess for the lateral stretches at stretch `s`.
fn initial_guess<T: Real>(mode: Mode, s: f64) -> [T; 2] {
    let g = match mode {
        Mode::Uniaxial => s.powf(-0.5),
        Mode::Equibiaxial => s.powi(-2),
        Mode::Planar => 1.0 / s,
        Mode::Principal => 1.0,
    };
    [T::lit(g), T::lit(g)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stretch_ranges_include_both_ends() {
        let r: StretchRange = "0.3:3.0:0.05".parse().unwrap();
        let v = r.values();
        assert_eq!(v.len(), 55);
        assert_eq!(v[0], 0.3);
        assert_eq!(v[1], 0.35);
        assert_eq!(*v.last().unwrap(), 3.0);
        let r: StretchRange = "1:2:0.3".parse().unwrap();
        assert_eq!(r.values(), vec![1.0, 1.3, 1.6, 1.9, 2.0]);
        let r: StretchRange = "1.5:1.5:0.1".parse().unwrap();
        assert_eq!(r.values(), vec![1.5]);
        for bad in [
            "0.3:3.0",
            "a:2:0.1",
            "0:2:0.1",
            "2:1:0.1",
            "1:2:0",
            "1:2:-1",
            "1:2:0.1:4",
            "1:inf:1",
        ] {
            assert!(bad.parse::<StretchRange>().is_err(), "{bad}");
        }
        let msg = "1:2".parse::<StretchRange>().unwrap_err().to_string();
        assert!(msg.contains("`1:2`"), "{msg}");
    }

    #[test]
    fn modes_parse() {
        for m in Mode::ALL {
            assert_eq!(m.name().parse::<Mode>().unwrap(), m);
        }
        assert!("shear".parse::<Mode>().is_err());
        assert_eq!(
            "cauchy".parse::<StressMeasure>().unwrap(),
            StressMeasure::Cauchy
        );
    }
}
