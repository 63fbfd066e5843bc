//! Finite-strain viscoelasticity: Maxwell branches on a Neo-Hookean base, model
//! `viscoelastic` (dough's rate dependence, rubber damping).
//!
//! The law follows Reese & Govindjee (1998), "A theory of finite viscoelasticity and
//! numerical aspects", Int. J. Solids Struct. 35(26–27): 3455–3482: an equilibrium
//! branch in parallel with N ≤ 4 Maxwell branches, each with its own multiplicative
//! split F = Fe_i Fv_i, the elastic part of each branch stored as the viscous right
//! Cauchy–Green inverse Cv_i⁻¹ (so be_i = Fe_i Fe_iᵀ = F Cv_i⁻¹ Fᵀ), and the update an
//! elastic predictor followed by a return on the logarithmic elastic strains.
//!
//! **Energy.** With μ₀, λ₀ the *instantaneous* small-strain Lamé constants (from
//! `youngs_modulus`, `poisson_ratio` or `mu`, `lambda`), gᵢ the relative shear moduli
//! of the branches (Σgᵢ < 1, the Prony-series convention of Abaqus) and τᵢ their
//! relaxation times:
//!
//! Ψ = Ψ_NH(F; μ∞, λ∞) + Σᵢ μᵢ ‖dev εe_i‖²,  εe_i = ½ ln be_i,  μᵢ = gᵢ μ₀,
//! μ∞ = (1 − Σgᵢ) μ₀,  λ∞ = λ₀ + ⅔ Σgᵢ μ₀,
//!
//! Ψ_NH the compressible Neo-Hookean of [`crate::elastic::neo_hookean`]. The bulk
//! modulus κ = λ∞ + ⅔μ∞ = λ₀ + ⅔μ₀ does not relax; the shear modulus relaxes from μ₀
//! to μ∞. The Kirchhoff stress is τ = τ_NH(F) + Σᵢ 2μᵢ dev εe_i: each branch's
//! overstress is deviatoric and coaxial with be_i.
//!
//! **Flow.** Reese & Govindjee's linear evolution law −½ (L_v be_i) be_i⁻¹ =
//! dev τ_i / (2 η_D,i), isochoric (no volumetric viscosity: det Cv_i = 1), with the
//! deviatoric viscosity η_D,i = μᵢ τᵢ: under a held F it gives d(dev εe_i)/dt = −dev εe_i / τᵢ, so the
//! overstress of a held deformation decays *exactly* as e^{−t/τᵢ} at any strain, and
//! for a history with fixed principal axes the law is linear viscoelastic in the
//! logarithmic strain.
//!
//! **Update** (an exponential integrator of that evolution). From the state at t_n
//! (Cv_i⁻¹ and C_n = F_nᵀ F_n) and F = F_{n+1}, with x = Δt/τᵢ:
//!
//! * trial: εtr = dev ½ ln(F Cv_i⁻¹ Fᵀ); strain increment Δε = dev ½ ln(F C_n⁻¹ Fᵀ);
//! * εe_i = e^{−x} εtr + (φ(x) − e^{−x}) Δε + ⅓ ln J I, with φ(x) = (1 − e^{−x})/x;
//! * Cv_i⁻¹ ← F⁻¹ exp(2 εe_i) F⁻ᵀ.
//!
//! That is dev εe_{n+1} = e^{−x} dev εe_n + φ(x) Δε for coaxial histories, the exact
//! solution for a strain that is linear in time over the increment (and e^{−x} times
//! the state when F is held). Each step is unconditionally stable; it is objective
//! (εtr and Δε rotate with F).
//!
//! **Plasticity.** `plasticity = "von-mises" | "bargteil" | "snow"` (with that model's
//! parameters, [`crate::plastic`]) acts on the equilibrium branch only: F = Fe Fp there,
//! the row keeps Fp⁻¹ and the plastic state, and the return is the model's own on the
//! trial Fe = F Fp⁻¹ with the equilibrium moduli μ∞, λ∞ (a parallel rheological model:
//! viscous overstress plus an elasto-plastic equilibrium, as for dough).
//!
//! The law has a [`HistoryLaw`] (`deform_core::material::history`): the solver keeps
//! the total F and a row per particle. The point-wise [`Material`] methods give the
//! *instantaneous* response from the virgin state (Cv_i = I, Fp = I): Neo-Hookean
//! (μ∞, λ∞) plus the Hencky deviatoric energy of Σμᵢ, whose small-strain limit is the
//! linear law of (μ₀, λ₀). The row is
//! `[C_n (6) | Fp⁻¹ (9), α, det Fp (only with plasticity) | Cv_1⁻¹ (6) … Cv_N⁻¹ (6)]`,
//! symmetric tensors in the order xx, yy, zz, xy, xz, yz.

use std::marker::PhantomData;
use std::sync::{Arc, Mutex};

use deform_core::material::isotropic::{self, PrincipalEnergy};
use deform_core::material::{
    lame_from_params, HistoryLaw, Increment, MaterialError, MaterialInfo, ParamSpec, Params,
    PlasticState,
};
use deform_core::math::{cast_mat3, Mat3, Real, Vec3};
use deform_core::Material;

use crate::elastic::neo_hookean::NeoHookean;

/// Name users type.
pub const NAME: &str = "viscoelastic";

/// The most Maxwell branches a material may have.
pub const MAX_BRANCHES: usize = 4;

/// The relative shear moduli gᵢ of the branches.
pub const G_SPECS: [ParamSpec; MAX_BRANCHES] = [
    g_spec(
        "g1",
        "relative shear modulus g₁ of Maxwell branch 1 (μ₁ = g₁ μ₀; Σg < 1)",
    ),
    g_spec("g2", "relative shear modulus g₂ of Maxwell branch 2"),
    g_spec("g3", "relative shear modulus g₃ of Maxwell branch 3"),
    g_spec("g4", "relative shear modulus g₄ of Maxwell branch 4"),
];

/// The relaxation times τᵢ of the branches (required where gᵢ > 0).
pub const TAU_SPECS: [ParamSpec; MAX_BRANCHES] = [
    ParamSpec::positive(
        "tau1",
        "s",
        "relaxation time τ₁ of branch 1 (required when g1 > 0)",
    ),
    ParamSpec::positive(
        "tau2",
        "s",
        "relaxation time τ₂ of branch 2 (required when g2 > 0)",
    ),
    ParamSpec::positive(
        "tau3",
        "s",
        "relaxation time τ₃ of branch 3 (required when g3 > 0)",
    ),
    ParamSpec::positive(
        "tau4",
        "s",
        "relaxation time τ₄ of branch 4 (required when g4 > 0)",
    ),
];

const fn g_spec(name: &'static str, doc: &'static str) -> ParamSpec {
    ParamSpec::non_negative(name, "1", doc)
        .with_default(0.0)
        .with_max(1.0, false)
}

/// One Maxwell branch: shear modulus μᵢ (Pa) and relaxation time τᵢ (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Branch {
    /// Shear modulus μᵢ = gᵢ μ₀, Pa.
    pub mu: f64,
    /// Relaxation time τᵢ, s.
    pub tau: f64,
}

/// The Hencky deviatoric energy ψ = μ ‖dev ln V‖² in principal stretches: a branch's
/// energy at Fe (and, with μ = Σμᵢ, the branches' instantaneous response).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HenckyDeviatoric {
    /// Shear modulus μ, Pa.
    pub mu: f64,
}

impl PrincipalEnergy<f64> for HenckyDeviatoric {
    fn psi(&self, s: &Vec3<f64>) -> f64 {
        let d = dev3(&s.map(f64::ln));
        self.mu * d.norm_squared()
    }
    fn dpsi(&self, s: &Vec3<f64>) -> Vec3<f64> {
        let d = dev3(&s.map(f64::ln));
        Vec3::new(d[0] / s[0], d[1] / s[1], d[2] / s[2]) * (2.0 * self.mu)
    }
    fn d2psi(&self, s: &Vec3<f64>) -> Mat3<f64> {
        let d = dev3(&s.map(f64::ln));
        let mut h = Mat3::zeros();
        for a in 0..3 {
            for b in 0..3 {
                let delta = if a == b { 1.0 } else { 0.0 };
                h[(a, b)] = 2.0 * self.mu * ((delta - 1.0 / 3.0) - delta * d[a]) / (s[a] * s[b]);
            }
        }
        h
    }
}

fn dev3(v: &Vec3<f64>) -> Vec3<f64> {
    v - Vec3::repeat(v.sum() / 3.0)
}

fn dev(m: &Mat3<f64>) -> Mat3<f64> {
    m - Mat3::identity() * (m.trace() / 3.0)
}

/// g(A) = Q diag(g(λ)) Qᵀ for a symmetric A.
fn sym_fn(a: &Mat3<f64>, g: impl Fn(f64) -> f64) -> Mat3<f64> {
    let a = (a + a.transpose()) * 0.5;
    let e = a.symmetric_eigen();
    let d = Mat3::from_diagonal(&e.eigenvalues.map(g));
    e.eigenvectors * d * e.eigenvectors.transpose()
}

/// ½ ln b of a symmetric positive definite b.
fn half_log(b: &Mat3<f64>) -> Mat3<f64> {
    sym_fn(b, |x| 0.5 * x.ln())
}

fn read_sym<T: Real>(h: &[T]) -> Mat3<f64> {
    let v = |k: usize| h[k].to_f64();
    Mat3::new(v(0), v(3), v(4), v(3), v(1), v(5), v(4), v(5), v(2))
}

fn write_sym<T: Real>(m: &Mat3<f64>, h: &mut [T]) {
    let w = [
        m[(0, 0)],
        m[(1, 1)],
        m[(2, 2)],
        0.5 * (m[(0, 1)] + m[(1, 0)]),
        0.5 * (m[(0, 2)] + m[(2, 0)]),
        0.5 * (m[(1, 2)] + m[(2, 1)]),
    ];
    for (o, x) in h.iter_mut().zip(w) {
        *o = T::lit(x);
    }
}

/// φ(x) = (1 − e^{−x})/x, accurate for small x.
fn phi(x: f64) -> f64 {
    if x > 1e-8 {
        -(-x).exp_m1() / x
    } else {
        1.0 - 0.5 * x
    }
}

/// The viscoelastic law (module docs). Arithmetic is in f64 whatever `T` is.
pub struct Viscoelastic<T> {
    /// The equilibrium branch: Neo-Hookean (μ∞, λ∞), with the plastic model if any.
    eq: Arc<dyn Material<f64>>,
    /// The Maxwell branches (those with gᵢ > 0).
    branches: Vec<Branch>,
    /// Σμᵢ as a Hencky energy: the branches' instantaneous response.
    instantaneous: HenckyDeviatoric,
    /// Instantaneous Lamé constants μ₀, λ₀, Pa.
    mu0: f64,
    lambda0: f64,
    plastic: bool,
    density: f64,
    error: Mutex<Option<MaterialError>>,
    _scalar: PhantomData<fn() -> T>,
}

const OFF_C: usize = 0;
const OFF_PLASTIC: usize = 6;
const PLASTIC_LEN: usize = 11;

impl<T: Real> Viscoelastic<T> {
    /// From the instantaneous Lamé constants μ₀, λ₀ (Pa), the branches as (gᵢ, τᵢ) and
    /// the equilibrium branch's plastic parameters and density (what is left of a
    /// parameter table: `density`, `plasticity` and its model's parameters).
    pub fn new(
        mu0: f64,
        lambda0: f64,
        branches: &[(f64, f64)],
        rest: Params,
    ) -> Result<Self, MaterialError> {
        Self::build(mu0, lambda0, branches, rest, &[])
    }

    fn build(
        mu0: f64,
        lambda0: f64,
        branches: &[(f64, f64)],
        rest: Params,
        own: &[&str],
    ) -> Result<Self, MaterialError> {
        let gsum: f64 = branches.iter().map(|b| b.0).sum();
        if !(gsum < 1.0) {
            return Err(MaterialError::Conflict {
                model: NAME.into(),
                why: format!(
                    "g1 + g2 + g3 + g4 = {gsum} must be < 1 (the equilibrium shear modulus \
                     mu0 (1 - sum g) must stay positive)"
                ),
            });
        }
        let mu_inf = mu0 * (1.0 - gsum);
        let lambda_inf = lambda0 + 2.0 / 3.0 * mu0 * gsum;
        let eq = crate::plastic::compose::<f64, _>(
            NAME,
            NeoHookean::<f64>::new(mu_inf, lambda_inf),
            mu_inf,
            lambda_inf,
            rest,
            own,
        )?;
        let branches: Vec<Branch> = branches
            .iter()
            .filter(|b| b.0 > 0.0)
            .map(|&(g, tau)| Branch { mu: g * mu0, tau })
            .collect();
        let instantaneous = HenckyDeviatoric {
            mu: branches.iter().map(|b| b.mu).sum(),
        };
        Ok(Self {
            plastic: eq.has_plasticity(),
            density: eq.density().unwrap_or(1000.0),
            eq,
            branches,
            instantaneous,
            mu0,
            lambda0,
            error: Mutex::new(None),
            _scalar: PhantomData,
        })
    }

    /// The Maxwell branches.
    pub fn branches(&self) -> &[Branch] {
        &self.branches
    }

    /// Equilibrium (fully relaxed) small-strain shear modulus μ∞, Pa.
    pub fn equilibrium_shear_modulus(&self) -> f64 {
        self.mu0 - self.instantaneous.mu
    }

    fn off_branches(&self) -> usize {
        OFF_PLASTIC + if self.plastic { PLASTIC_LEN } else { 0 }
    }

    fn row_len(&self) -> usize {
        self.off_branches() + 6 * self.branches.len()
    }

    fn fp_inv<S: Real>(&self, h: &[S]) -> Mat3<f64> {
        if self.plastic {
            Mat3::from_iterator(h[OFF_PLASTIC..OFF_PLASTIC + 9].iter().map(|x| x.to_f64()))
        } else {
            Mat3::identity()
        }
    }

    /// (τ, Ψ) of F and a row.
    fn evaluate<S: Real>(&self, f: &Mat3<f64>, h: &[S]) -> (Mat3<f64>, f64) {
        let fe = f * self.fp_inv(h);
        let mut tau = self.eq.first_piola(&fe) * fe.transpose();
        let mut psi = self.eq.energy_density(&fe);
        let ob = self.off_branches();
        for (i, b) in self.branches.iter().enumerate() {
            let cv_inv = read_sym(&h[ob + 6 * i..ob + 6 * i + 6]);
            let e = dev(&half_log(&(f * cv_inv * f.transpose())));
            tau += e * (2.0 * b.mu);
            psi += b.mu * e.norm_squared();
        }
        (tau, psi)
    }

    fn advance_one(&self, f: &Mat3<f64>, h: &mut [T], dt: f64) -> bool {
        let j = f.determinant();
        let Some(f_inv) = f.try_inverse().filter(|_| j > 0.0 && j.is_finite()) else {
            return false;
        };
        let ob = self.off_branches();
        if !self.branches.is_empty() {
            let c_n = read_sym(&h[OFF_C..OFF_C + 6]);
            let Some(c_n_inv) = c_n.try_inverse() else {
                return false;
            };
            let d_eps = dev(&half_log(&(f * c_n_inv * f.transpose())));
            let vol = Mat3::identity() * (j.ln() / 3.0);
            for (i, b) in self.branches.iter().enumerate() {
                let slot = &mut h[ob + 6 * i..ob + 6 * i + 6];
                let cv_inv = read_sym(slot);
                let e_tr = dev(&half_log(&(f * cv_inv * f.transpose())));
                let x = dt / b.tau;
                let a = (-x).exp();
                let e = e_tr * a + d_eps * (phi(x) - a) + vol;
                let be = sym_fn(&e, |y| (2.0 * y).exp());
                write_sym(&(f_inv * be * f_inv.transpose()), slot);
            }
        }
        if self.plastic {
            let fe_tr = f * self.fp_inv(h);
            let st = PlasticState {
                plastic_strain: h[OFF_PLASTIC + 9].to_f64(),
                volume_ratio: h[OFF_PLASTIC + 10].to_f64(),
            };
            if let Some((fe, st)) = self.eq.plastic_return(&fe_tr, &st) {
                let fp_inv = f_inv * fe;
                for (o, x) in h[OFF_PLASTIC..OFF_PLASTIC + 9]
                    .iter_mut()
                    .zip(fp_inv.iter())
                {
                    *o = T::lit(*x);
                }
                h[OFF_PLASTIC + 9] = T::lit(st.plastic_strain);
                h[OFF_PLASTIC + 10] = T::lit(st.volume_ratio);
            }
        }
        write_sym(&(f.transpose() * f), &mut h[OFF_C..OFF_C + 6]);
        h.iter().all(|x| x.is_finite())
    }

    fn fail(&self, e: MaterialError) {
        let mut g = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if g.is_none() {
            *g = Some(e);
        }
    }
}

impl<T: Real> Material<T> for Viscoelastic<T> {
    fn energy_density(&self, f: &Mat3<T>) -> T {
        let f = cast_mat3::<T, f64>(f);
        let mut psi = self.eq.energy_density(&f);
        if self.instantaneous.mu > 0.0 && psi.is_finite() {
            psi += isotropic::energy_density(&self.instantaneous, &f);
        }
        T::lit(psi)
    }
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> {
        let f = cast_mat3::<T, f64>(f);
        let mut p = self.eq.first_piola(&f);
        if self.instantaneous.mu > 0.0 {
            p += isotropic::first_piola(&self.instantaneous, &f);
        }
        cast_mat3(&p)
    }
    fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
        let f = cast_mat3::<T, f64>(f);
        let df = cast_mat3::<T, f64>(df);
        let mut dp = self.eq.first_piola_differential(&f, &df);
        if self.instantaneous.mu > 0.0 {
            dp += isotropic::first_piola_differential(&self.instantaneous, &f, &df);
        }
        cast_mat3(&dp)
    }
    /// λ₀ + 2μ₀: the instantaneous (stiffest) P-wave modulus.
    fn p_wave_modulus(&self) -> T {
        T::lit(self.lambda0 + 2.0 * self.mu0)
    }
    fn in_domain(&self, f: &Mat3<T>) -> bool {
        f.determinant() > T::zero()
    }
    fn history(&self) -> Option<&dyn HistoryLaw<T>> {
        Some(self)
    }
    fn density(&self) -> Option<T> {
        Some(T::lit(self.density))
    }
    fn take_error(&self) -> Option<MaterialError> {
        self.error.lock().unwrap_or_else(|p| p.into_inner()).take()
    }
}

impl<T: Real> HistoryLaw<T> for Viscoelastic<T> {
    fn len(&self) -> usize {
        self.row_len()
    }

    /// Only with `plasticity`: Maxwell branches relax stress, they do not break bonds.
    fn may_part(&self) -> bool {
        self.plastic
    }

    /// The virgin state at F₀: Cv_i = I (a deformation F₀ ≠ I is taken as applied
    /// instantaneously at t = 0), Fp = I followed by the plastic return of F₀.
    fn init(&self, f: &Mat3<T>, _id: u32, h: &mut [T]) {
        let f = cast_mat3::<T, f64>(f);
        write_sym(&(f.transpose() * f), &mut h[OFF_C..OFF_C + 6]);
        let ob = self.off_branches();
        for i in 0..self.branches.len() {
            write_sym(&Mat3::identity(), &mut h[ob + 6 * i..ob + 6 * i + 6]);
        }
        if self.plastic {
            let mut fp_inv = Mat3::<f64>::identity();
            let st = PlasticState::<f64>::default();
            let mut st_out = st;
            if let Some((fe, s)) = self.eq.plastic_return(&f, &st) {
                if let Some(fi) = f.try_inverse() {
                    fp_inv = fi * fe;
                    st_out = s;
                }
            }
            for (o, x) in h[OFF_PLASTIC..OFF_PLASTIC + 9]
                .iter_mut()
                .zip(fp_inv.iter())
            {
                *o = T::lit(*x);
            }
            h[OFF_PLASTIC + 9] = T::lit(st_out.plastic_strain);
            h[OFF_PLASTIC + 10] = T::lit(st_out.volume_ratio);
        }
    }

    fn advance_batch(&self, f: &[Mat3<T>], h: &mut [T], ids: &[u32], inc: &Increment) {
        let w = self.row_len();
        debug_assert_eq!(h.len(), f.len() * w);
        debug_assert_eq!(ids.len(), f.len());
        for ((fi, row), &id) in f.iter().zip(h.chunks_exact_mut(w)).zip(ids) {
            let fd = cast_mat3::<T, f64>(fi);
            let j = fd.determinant();
            if !(j > 0.0 && j.is_finite()) {
                // Inverted: the law is not invertible; the solver reports the particle.
                row.fill(T::lit(f64::NAN));
                continue;
            }
            if !self.advance_one(&fd, row, inc.dt) {
                self.fail(MaterialError::Plugin {
                    plugin: NAME.into(),
                    why: format!(
                        "the viscoelastic update of particle {id} at t = {} s (increment {}) \
                         gave a non-finite state",
                        inc.time, inc.number
                    ),
                });
                row.fill(T::lit(f64::NAN));
            }
        }
    }

    fn kirchhoff_batch(&self, f: &[Mat3<T>], h: &[T], out: &mut [Mat3<T>]) {
        let w = self.row_len();
        for ((fi, row), o) in f.iter().zip(h.chunks_exact(w)).zip(out.iter_mut()) {
            *o = cast_mat3(&self.evaluate(&cast_mat3::<T, f64>(fi), row).0);
        }
    }

    fn energy_density_batch(&self, f: &[Mat3<T>], h: &[T], out: &mut [T]) {
        let w = self.row_len();
        for ((fi, row), o) in f.iter().zip(h.chunks_exact(w)).zip(out.iter_mut()) {
            *o = T::lit(self.evaluate(&cast_mat3::<T, f64>(fi), row).1);
        }
    }

    /// The row after C_n: the plastic part (if any) and each branch's Cv⁻¹.
    fn state_variables<'a>(&self, h: &'a [T]) -> &'a [T] {
        &h[OFF_PLASTIC..]
    }

    fn plastic_strain(&self, h: &[T]) -> Option<T> {
        self.plastic.then(|| h[OFF_PLASTIC + 9])
    }
}

/// Description for the registry.
pub fn info() -> MaterialInfo {
    let mut own: Vec<ParamSpec> = Vec::new();
    for k in 0..MAX_BRANCHES {
        own.push(G_SPECS[k].clone());
        own.push(TAU_SPECS[k].clone());
    }
    crate::elastic::info(
        NAME,
        "finite-strain viscoelastic: Neo-Hookean equilibrium + up to 4 Maxwell branches \
         (Hencky, exponential update on log strains); E, nu / mu, lambda are the \
         instantaneous moduli; optional plasticity on the equilibrium branch",
        "Ψ_NH(F; (1−Σg)μ₀, λ₀+⅔Σgμ₀) + Σ gᵢμ₀ ‖dev ln Veᵢ‖², d(dev ln Veᵢ)/dt|_F = −dev ln Veᵢ/τᵢ",
        "Reese & Govindjee 1998, A theory of finite viscoelasticity and numerical aspects, \
         Int. J. Solids Struct. 35:3455",
        &own,
    )
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let (mu0, lambda0) = lame_from_params(NAME, &mut p)?;
    let mut branches = Vec::new();
    for k in 0..MAX_BRANCHES {
        let g = p.take_spec(NAME, &G_SPECS[k])?;
        let tau = p.take_number(TAU_SPECS[k].name)?;
        if let Some(t) = tau {
            TAU_SPECS[k].check(t)?;
        }
        match (g > 0.0, tau) {
            (true, Some(t)) => branches.push((g, t)),
            (true, None) => {
                return Err(MaterialError::MissingParameter {
                    model: NAME.into(),
                    what: format!(
                        "`{}` (the relaxation time of the branch with {} = {g})",
                        TAU_SPECS[k].name, G_SPECS[k].name
                    ),
                })
            }
            _ => {}
        }
    }
    let own: Vec<&str> = G_SPECS
        .iter()
        .chain(TAU_SPECS.iter())
        .map(|s| s.name)
        .collect();
    let law = Viscoelastic::<T>::build(mu0, lambda0, &branches, p, &own)?;
    Ok(Arc::new(law))
}
