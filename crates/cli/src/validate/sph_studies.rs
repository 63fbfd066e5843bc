//! The SPH validation studies returning numbers (for `deform validate`, the ignored long
//! tests in `crates/cli/tests/sph_validation.rs` and the SPH examples of this crate).
//! Each compares with a closed form or a reference. They live here, with the other
//! studies, so that the solver needs the built-in laws only in its tests.

use super::signal::{period_from_crossings, period_upward};
use std::sync::Arc;

use deform_core::material::Params;
use deform_core::solver::{run_until, Solver};
use deform_core::Material;

use deform_sph::corrected_gradient::GradientOrder;
use deform_sph::{
    BodySpec, Boundary, Centering, Integrator, NewtonParams, NonlinearMethod, ParticleSet, Probe,
    Region, SphError, SphParams, SphSolver, Support,
};

fn law(name: &str, e: f64, nu: f64) -> Result<Arc<dyn Material<f64>>, SphError> {
    Ok(deform_materials::registry().create::<f64>(
        name,
        Params::new()
            .with("youngs_modulus", e)
            .with("poisson_ratio", nu),
    )?)
}

fn body(p: ParticleSet, m: Arc<dyn Material<f64>>, rho: f64, f0: Option<f64>) -> BodySpec {
    BodySpec {
        particles: p,
        material: m,
        material_name: "m".into(),
        material_id: 0,
        density: rho,
        velocity: [0.0; 3],
        angular_velocity: None,
        initial_deformation: f0
            .map(|a| ([[a, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.0; 3])),
    }
}

fn fixed_free(x_fix: f64, x_probe: f64) -> Boundary {
    Boundary {
        fixed: vec![Region::Box {
            min: [-1e9; 3],
            max: [x_fix, 1e9, 1e9],
        }],
        probes: vec![Probe {
            name: "free_end".into(),
            region: Region::Box {
                min: [x_probe, -1e9, -1e9],
                max: [1e9; 3],
            },
        }],
        ..Default::default()
    }
}

fn run(s: &mut SphSolver, dt: f64, t_end: f64) -> Result<(Vec<f64>, Vec<[f64; 3]>), SphError> {
    let mut t = vec![0.0];
    let mut r = Vec::new();
    s.probe_readings(&mut r);
    let mut x = vec![r[0].position];
    run_until(
        s,
        t_end,
        1e-9,
        |_| dt,
        |s| {
            s.probe_readings(&mut r);
            t.push(s.time());
            x.push(r[0].position);
        },
    )
    .map_err(|e| SphError::Scene(e.to_string()))?;
    Ok((t, x))
}

/// A free-end trajectory of the 4000-particle bar.
#[derive(Clone, Debug)]
pub struct BarTrajectory {
    /// Times after release, s.
    pub t: Vec<f64>,
    /// Free-face mean displacement u = x − X along the bar, m.
    pub u: Vec<f64>,
    /// The initial axial stretch a (μ (a − 1/a) = E ε0 for Neo-Hookean, ν = 0).
    pub stretch: f64,
    /// Wall time of the stepping, s.
    pub wall_s: f64,
    /// Steps taken.
    pub steps: usize,
}

/// Axial stretch a of a Neo-Hookean bar (ν = 0, μ = E/2) under the nominal stress E ε0:
/// μ (a − 1/a) = E ε0.
pub fn neo_hookean_stretch(e: f64, eps0: f64) -> f64 {
    let (mu, target) = (0.5 * e, e * eps0);
    (target / mu + ((target / mu).powi(2) + 4.0).sqrt()) / 2.0
}

/// The 5 m bar (`scenes/seed_bar_4000*.toml`: 40 × 10 × 10 node-centred
/// particles, 5 × 1 × 1 m, Neo-Hookean E = 100 Pa, ν = 0, ρ = 100 kg/m³, face x = 0
/// fixed) released at t = 0 from the static stretch of the end load E ε0 (N on 1 m²),
/// for `t_end` seconds; explicit (dt = ½ CFL step) or implicit at `dt`.
pub fn bar4000_trajectory(
    eps0: f64,
    integrator: Integrator,
    dt: Option<f64>,
    t_end: f64,
    reuse_factor: bool,
) -> Result<BarTrajectory, SphError> {
    let l = 5.0;
    let set = ParticleSet::lattice_per_axis(
        [0.0; 3],
        [l, 1.0, 1.0],
        [l / 39.0, 1.0 / 9.0, 1.0 / 9.0],
        Centering::Node,
    )?;
    let mut params = SphParams {
        integrator,
        support: Support::Spacings(2.5),
        ..Default::default()
    };
    params.newton.reuse_factor = reuse_factor;
    let a = neo_hookean_stretch(100.0, eps0);
    let mut s = SphSolver::new(
        vec![body(set, law("neo-hookean", 100.0, 0.0)?, 100.0, Some(a))],
        params,
        fixed_free(0.0, l - 1e-6),
    )?;
    let dt = dt.unwrap_or(0.5 * s.stable_dt());
    let start = std::time::Instant::now();
    let (t, x) = run(&mut s, dt, t_end)?;
    let wall_s = start.elapsed().as_secs_f64();
    let steps = t.len() - 1;
    Ok(BarTrajectory {
        t,
        u: x.iter().map(|p| p[0] - l).collect(),
        stretch: a,
        wall_s,
        steps,
    })
}

/// The 4000-particle bar (5 m, E = 100, ρ = 100, ν = 0) released from ε0: returns
/// (period error, amplitude error, max deviation from the series / (ε0 L), wall s, steps)
/// over `t_end` seconds (40: two periods), explicit (dt from CFL) or implicit at `dt`.
/// The period is taken from the crossings of the mean in both directions;
/// `reuse_factor`: modified Newton (implicit).
pub fn bar4000(
    eps0: f64,
    integrator: Integrator,
    dt: Option<f64>,
    t_end: f64,
    reuse_factor: bool,
) -> Result<(f64, f64, f64, f64, usize), SphError> {
    let (l, c) = (5.0, 1.0);
    let BarTrajectory {
        t,
        u,
        stretch: a,
        wall_s: wall,
        steps,
    } = bar4000_trajectory(eps0, integrator, dt, t_end, reuse_factor)?;
    let amp_ref = (a - 1.0) * l;
    let series = |t: f64| -> f64 {
        (1..400)
            .map(|n| {
                let k = (2 * n - 1) as f64;
                let w = k * std::f64::consts::PI * c / (2.0 * l);
                8.0 * amp_ref * (w * t).cos() / (k * k * std::f64::consts::PI.powi(2))
            })
            .sum()
    };
    let dev = t
        .iter()
        .zip(&u)
        .map(|(&t, &u)| (u - series(t)).abs())
        .fold(0.0, f64::max)
        / amp_ref;
    let p = period_from_crossings(&t, &u);
    let amp = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let min = u.iter().fold(0.0f64, |m, &v| m.min(v));
    let amp_meas = 0.5 * (amp.max(u[0]) - min);
    Ok((
        p / (4.0 * l / c) - 1.0,
        amp_meas / amp_ref - 1.0,
        dev,
        wall,
        steps,
    ))
}

/// How a beam is discretised in [`clamped_bar`] and [`cantilever_static`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamSetup {
    /// Consistency of the corrected gradient.
    pub gradient: GradientOrder,
    /// Support radius in spacings.
    pub support: f64,
    /// Face-corrected energy quadrature ([`ParticleSet::lattice_corrected`]).
    pub corrected_quadrature: bool,
    /// Whether the fixed (clamp) particles carry energy ([`SphParams::fixed_energy`]).
    pub fixed_energy: bool,
    /// Clamp by one node-centred layer on the clamped face x = 0 (the lattice is
    /// node-centred along the beam, cell-centred across) instead of 3 cell-centred
    /// layers behind it.
    pub face_clamp: bool,
    /// Hourglass weight α.
    pub hourglass: f64,
}

impl BeamSetup {
    /// The first-order discretisation of sessions 1–2 (Bonet–Lok gradient, support 2,
    /// plain lattice volumes, the clamp layers in the energy).
    pub fn first_order(hourglass: f64) -> Self {
        Self {
            gradient: GradientOrder::Linear,
            support: 2.0,
            corrected_quadrature: false,
            fixed_energy: true,
            face_clamp: false,
            hourglass,
        }
    }

    /// Second order: quadratic MLS gradient over [`SECOND_ORDER_SUPPORT`] spacings,
    /// face-corrected quadrature, the clamp by one node layer on the face x = 0.
    pub fn second_order(hourglass: f64) -> Self {
        Self {
            gradient: GradientOrder::Quadratic,
            support: SECOND_ORDER_SUPPORT,
            corrected_quadrature: true,
            fixed_energy: true,
            face_clamp: true,
            hourglass,
        }
    }

    /// The beam [0, l] × [0, h]²: 3 fixed cell layers behind x = 0, or node-centred
    /// along x with the layer x = 0 fixed ([`BeamSetup::face_clamp`]).
    fn lattice(&self, l: f64, h: [f64; 2], dx: f64) -> Result<ParticleSet, SphError> {
        let (lo, c0) = if self.face_clamp {
            (0.0, Centering::Node)
        } else {
            (-3.0 * dx, Centering::Cell)
        };
        ParticleSet::lattice_general(
            [lo, 0.0, 0.0],
            [l, h[0], h[1]],
            [dx; 3],
            [c0, Centering::Cell, Centering::Cell],
            self.corrected_quadrature,
        )
    }

    /// Probe from here on: the free end's layer.
    fn probe_from(&self, l: f64, dx: f64) -> f64 {
        if self.face_clamp {
            l - 0.25 * dx
        } else {
            l - 0.5 * dx - 1e-9
        }
    }

    fn params(&self) -> SphParams {
        SphParams {
            hourglass: self.hourglass,
            gradient: self.gradient,
            support: Support::Spacings(self.support),
            fixed_energy: self.fixed_energy,
            ..Default::default()
        }
    }
}

/// The clamped bar of `docs/reference-cases.md` (50 × 5 × 5 at 0.01 m + 3 fixed layers): the
/// longitudinal frequency after a 1 % pre-stretch (`bending` false) or the bending
/// frequency after v_y = 0.05 (x/L)² (`bending` true), Hz, explicit at `dt`, first-order
/// discretisation.
pub fn clamped_bar(bending: bool, dt: f64, hourglass: f64) -> Result<f64, SphError> {
    clamped_bar_with(bending, dt, &BeamSetup::first_order(hourglass))
}

/// [`clamped_bar`] with a given discretisation.
pub fn clamped_bar_with(bending: bool, dt: f64, setup: &BeamSetup) -> Result<f64, SphError> {
    let set = setup.lattice(0.5, [0.05, 0.05], 0.01)?;
    let params = setup.params();
    let mut boundary = fixed_free(1e-9, setup.probe_from(0.5, 0.01));
    if bending {
        boundary.velocity_profile = Some((1, 0, 0.05, 0.5, 2.0));
    }
    let f0 = (!bending).then_some(1.01);
    let mut s = SphSolver::new(
        vec![body(set, law("neo-hookean", 1e6, 0.3)?, 1000.0, f0)],
        params,
        boundary,
    )?;
    let t_end = if bending { 2.2 } else { 0.2 };
    let (t, x) = run(&mut s, dt, t_end)?;
    let comp = if bending { 1 } else { 0 };
    let sig: Vec<f64> = x.iter().map(|p| p[comp]).collect();
    Ok(1.0 / period_upward(&t, &sig))
}

/// Cantilever of length `l`, square section `h`, spacing h / `n_across` (cell-centred),
/// E = 1e8, ν = 0, ρ = 1000, g = 9.81, clamped behind x = 0 by 3 fixed layers; static
/// tip deflection by damped backward Euler, first-order discretisation. Returns
/// (deflection, Euler–Bernoulli 3 ρ g L⁴ / (2 E h²)), m.
pub fn cantilever_static(l: f64, h: f64, n_across: usize) -> Result<(f64, f64), SphError> {
    cantilever_static_with(l, h, n_across, &BeamSetup::first_order(0.1))
}

/// [`cantilever_static`] with a given discretisation.
pub fn cantilever_static_with(
    l: f64,
    h: f64,
    n_across: usize,
    setup: &BeamSetup,
) -> Result<(f64, f64), SphError> {
    let dx = h / n_across as f64;
    let set = setup.lattice(l, [h, h], dx)?;
    let (e, rho, g) = (1e8, 1000.0, 9.81);
    let params = SphParams {
        integrator: Integrator::BackwardEuler,
        gravity: [0.0, -g, 0.0],
        ..setup.params()
    };
    let mut s = SphSolver::new(
        vec![body(set, law("neo-hookean", e, 0.0)?, rho, None)],
        params,
        fixed_free(1e-9 * l, setup.probe_from(l, dx)),
    )?;
    // First bending period ≈ 1.79 L² sqrt(12 ρ / E) / h; steps of half a period, BE damps them.
    let t1 = 2.0 * std::f64::consts::PI / (3.516 * (e * h * h / 12.0 / rho).sqrt() / (l * l));
    let dt = 0.5 * t1;
    let mut r = Vec::new();
    let mut last = f64::NAN;
    for _ in 0..40 {
        s.step(dt).map_err(|e| SphError::Scene(e.to_string()))?;
        s.probe_readings(&mut r);
        let y = r[0].position[1] - 0.5 * h;
        if (y - last).abs() < 1e-6 * y.abs() {
            break;
        }
        last = y;
    }
    s.probe_readings(&mut r);
    Ok((
        r[0].position[1] - 0.5 * h,
        -3.0 * rho * g * l.powi(4) / (2.0 * e * h * h),
    ))
}

/// Result of [`cantilever_speed`].
#[derive(Clone, Debug)]
pub struct CantileverSpeed {
    /// ns per particle-step.
    pub ns_per_particle_step: f64,
    /// Wall seconds per simulated second.
    pub wall_per_simulated_s: f64,
    /// Mean Newton iterations per step (0 explicit).
    pub newton_per_step: f64,
    /// Mean numeric factorisations (assemblies) per step.
    pub factorisations_per_step: f64,
    /// Mean CG iterations per step.
    pub cg_per_step: f64,
    /// Tip deflection (free-end mean y minus its rest value) at the end, m.
    pub tip: f64,
    /// Simulated time at the end, s.
    pub time: f64,
    /// Linear solver in use: `cholesky (factor nnz …)`, `cg`, or `—` (explicit).
    pub linear: String,
    /// Tip deflection after each timed step, m.
    pub tip_history: Vec<f64>,
}

impl CantileverSpeed {
    /// Largest |tip deflection| over the timed steps, m.
    pub fn largest_deflection(&self) -> f64 {
        self.tip_history.iter().fold(0.0f64, |a, v| a.max(v.abs()))
    }
}

/// Speed on the cantilever of `docs/reference-cases.md` (3.9 × 0.5 × 0.5 m at 0.05 m,
/// 7800 particles, 10 fixed layers, E = 5e6, ν = 0.33, ρ = 1000, gravity): `steps` steps
/// of `dt` after 5 warm-up steps, with `reuse_factor` (implicit: modified Newton).
pub fn cantilever_speed(
    integrator: Integrator,
    dt: f64,
    steps: usize,
    reuse_factor: bool,
) -> Result<CantileverSpeed, SphError> {
    cantilever_speed_with(integrator, dt, steps, reuse_factor, false, 0.1)
}

/// [`cantilever_speed`], optionally with the second-order discretisation's gradient,
/// support (2.5 spacings) and quadrature on the same particles (the price of accuracy),
/// and hourglass weight `hourglass`.
pub fn cantilever_speed_with(
    integrator: Integrator,
    dt: f64,
    steps: usize,
    reuse_factor: bool,
    second_order: bool,
    hourglass: f64,
) -> Result<CantileverSpeed, SphError> {
    let newton = NewtonParams {
        reuse_factor,
        ..Default::default()
    };
    cantilever_run(integrator, dt, 5, steps, newton, second_order, hourglass)
}

/// The reference cantilever of docs/reference-cases.md (3.4 m free span, 0.5 × 0.5 m
/// section at 0.05 m spacing, neo-Hookean E = 5e6 Pa, ν = 0.33, ρ = 1000, gravity):
///
/// * first order (`second_order` false): 78 × 10 × 10 cell-centred particles, the 10
///   layers behind x = 0 fixed, Bonet–Lok gradient over 2 spacings, lattice volumes
///   (7800 particles; the clamp acts between the layers at x = −dx/2 and +dx/2, and the
///   probe's last layer lies at x = 3.375 m, half a spacing inside the free face);
/// * second order: node-centred along the beam, the layer on the clamped face x = 0
///   fixed and nothing behind it, the last layer on the free face x = 3.4 m, quadratic
///   gradient over 2.05 spacings, face-corrected quadrature (69 × 10 × 10 = 6900
///   particles).
///
/// `damping` is the mass-proportional damping, 1/s.
pub fn cantilever_solver(
    integrator: Integrator,
    newton: NewtonParams,
    second_order: bool,
    hourglass: f64,
    damping: f64,
) -> Result<SphSolver, SphError> {
    let (lo, along) = if second_order {
        (0.0, Centering::Node)
    } else {
        (-0.5, Centering::Cell)
    };
    let set = ParticleSet::lattice_general(
        [lo, 0.0, 0.0],
        [3.4, 0.5, 0.5],
        [0.05; 3],
        [along, Centering::Cell, Centering::Cell],
        second_order,
    )?;
    let mut params = SphParams {
        integrator,
        gravity: [0.0, -9.81, 0.0],
        damping,
        ..Default::default()
    };
    if second_order {
        params.gradient = GradientOrder::Quadratic;
        params.support = Support::Spacings(SECOND_ORDER_SUPPORT);
    }
    params.hourglass = hourglass;
    params.newton = newton;
    let (fix, probe) = if second_order {
        (1e-9, 3.4 - 0.0125)
    } else {
        (0.0, 3.35)
    };
    SphSolver::new(
        vec![body(set, law("neo-hookean", 5e6, 0.33)?, 1000.0, None)],
        params,
        fixed_free(fix, probe),
    )
}

/// The static tip deflection of the reference cantilever by converged 3D finite
/// elements (20-node hexahedra, neo-Hookean, area mean over the free face), m
/// (docs/reference-cases.md).
pub const FEM_STATIC_TIP: f64 = -1.3860;

/// The support of the second-order discretisation, spacings: the 3 × 3 × 3 stencil plus
/// the six neighbours two spacings away along the axes (32 neighbours inside the body),
/// the smallest set that gives a surface particle three levels along its normal, so
/// that its fit resolves the square of that coordinate.
pub const SECOND_ORDER_SUPPORT: f64 = 2.05;

/// The static tip deflection of the [`cantilever_solver`] beam: the mean y displacement
/// of the free end's layer at rest, m, and the wall time, s. Backward Euler steps of
/// 0.05 s (the quasi-Newton solver to 1e−3) with mass-proportional damping 6/s, about
/// critical for the first bending mode (0.49 Hz), until the tip has stayed within
/// 1e−5 m over the last 2 s (a period and more, so a turning point of the decaying swing
/// does not pass for rest), or 30 s of simulated time.
pub fn cantilever_static_tip(second_order: bool) -> Result<(f64, f64), SphError> {
    let newton = NewtonParams {
        method: NonlinearMethod::QuasiNewton,
        tolerance: 1e-3,
        max_iterations: 200,
        ..Default::default()
    };
    let start = std::time::Instant::now();
    let pool = rayon::ThreadPoolBuilder::new()
        .build()
        .map_err(|e| SphError::Scene(format!("cannot start the worker threads: {e}")))?;
    pool.install(move || {
        let mut s = cantilever_solver(Integrator::BackwardEuler, newton, second_order, 0.1, 6.0)?;
        let mut r = Vec::new();
        s.probe_readings(&mut r);
        let y0 = r[0].position[1];
        let window = 40;
        let mut tips = Vec::new();
        while s.time() < 30.0 {
            s.step(0.05).map_err(|e| SphError::Scene(e.to_string()))?;
            s.probe_readings(&mut r);
            tips.push(r[0].position[1] - y0);
            if tips.len() > window {
                let last = &tips[tips.len() - window..];
                let (lo, hi) = last
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
                        (a.min(t), b.max(t))
                    });
                if hi - lo < 1e-5 {
                    break;
                }
            }
        }
        Ok((*tips.last().unwrap_or(&0.0), start.elapsed().as_secs_f64()))
    })
}

/// The reference cantilever ([`cantilever_solver`]) with Newton settings `newton`: `warmup` untimed steps, then
/// `steps` timed ones (the first-order discretisation unless `second_order`). It runs
/// inside a pool of the default size (the machine's cores) as `deform run` does, so the
/// calling thread is one of the workers and shares each parallel loop instead of
/// waiting for the pool to wake.
pub fn cantilever_run(
    integrator: Integrator,
    dt: f64,
    warmup: usize,
    steps: usize,
    newton: NewtonParams,
    second_order: bool,
    hourglass: f64,
) -> Result<CantileverSpeed, SphError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .build()
        .map_err(|e| SphError::Scene(format!("cannot start the worker threads: {e}")))?;
    pool.install(move || {
        let mut s = cantilever_solver(integrator, newton, second_order, hourglass, 0.0)?;
        let mut r = Vec::new();
        s.probe_readings(&mut r);
        let y0 = r[0].position[1];
        let (mut fact, mut cg) = (0usize, 0usize);
        let mut step = |s: &mut SphSolver, count: bool| -> Result<(), SphError> {
            s.step(dt).map_err(|e| SphError::Scene(e.to_string()))?;
            if count {
                fact += s.stats().newton.factorisations;
                cg += s.stats().newton.cg_iterations;
            }
            Ok(())
        };
        for _ in 0..warmup {
            step(&mut s, false)?;
        }
        let it0 = s.stats().total_newton_iterations;
        let mut tip_history = Vec::with_capacity(steps);
        let mut wall = 0.0;
        for _ in 0..steps {
            let start = std::time::Instant::now();
            step(&mut s, true)?;
            wall += start.elapsed().as_secs_f64();
            s.probe_readings(&mut r);
            tip_history.push(r[0].position[1] - y0);
        }
        s.probe_readings(&mut r);
        let n = s.particle_count() as f64;
        let k = steps as f64;
        let linear = match s.implicit_state() {
            None => "—".to_string(),
            Some(st) => match st.factor_nonzeros() {
                Some(nnz) => format!(
                    "cholesky (factor {nnz} non-zeros, matrix {})",
                    st.nonzeros()
                ),
                None => format!("cg (matrix {} non-zeros)", st.nonzeros()),
            },
        };
        Ok(CantileverSpeed {
            ns_per_particle_step: wall * 1e9 / (k * n),
            wall_per_simulated_s: wall / (k * dt),
            newton_per_step: (s.stats().total_newton_iterations - it0) as f64 / k,
            factorisations_per_step: fact as f64 / k,
            cg_per_step: cg as f64 / k,
            tip: r[0].position[1] - y0,
            time: s.time(),
            linear,
            tip_history,
        })
    })
}

/// How far the implicit cantilever's tip trajectory (`integrator` at dt = 2e−3, the
/// [`cantilever_run`] set-up) with Newton settings `newton` lies from the converged one
/// of the same integrator:
/// (the run, the reference run, the largest tip deviation over the `steps` timed steps,
/// m). The reference is the quasi-Newton solver at tolerance 1e−7 (1e−9 is below the
/// round-off floor of this 7800-particle Φ), which agrees with Newton to round-off
/// (test `quasi_newton_reaches_the_newton_solution`) and is cheaper.
pub fn cantilever_solver_error(
    integrator: Integrator,
    newton: NewtonParams,
    steps: usize,
    second_order: bool,
) -> Result<(CantileverSpeed, CantileverSpeed, f64), SphError> {
    let run = cantilever_run(integrator, 2e-3, 5, steps, newton, second_order, 0.1)?;
    let reference = NewtonParams {
        tolerance: 1e-7,
        max_iterations: 100,
        method: NonlinearMethod::QuasiNewton,
        ..Default::default()
    };
    let reference = cantilever_run(integrator, 2e-3, 5, steps, reference, second_order, 0.1)?;
    let deviation = run
        .tip_history
        .iter()
        .zip(&reference.tip_history)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    Ok((run, reference, deviation))
}

/// Outcome of [`plastic_squeeze`].
#[derive(Clone, Debug)]
pub struct SqueezeResult {
    /// Particles in the point set.
    pub particles: usize,
    /// Largest |Σ V_i det F_i / Σ V_i − 1| over the run.
    pub volume_error_max: f64,
    /// Σ V_i det F_i / Σ V_i − 1 at the end (plate lifted, block at rest on the floor).
    pub volume_error_end: f64,
    /// Smallest det Fe over particles and steps.
    pub min_jacobian: f64,
    /// Largest |det Fp − 1| at the end (plastic volume ratio; the flow is isochoric).
    pub plastic_volume_error: f64,
    /// Mean and largest equivalent plastic strain at the end.
    pub plastic_strain: (f64, f64),
    /// Fraction of particles with a plastic strain above 1e−3 at the end.
    pub yielded_fraction: f64,
    /// Height of the block (largest y over its particles) at the deepest squeeze and at
    /// the end, relative to the initial height.
    pub height_ratio: (f64, f64),
    /// Wall time, s, and steps.
    pub wall_s: f64,
    /// Steps taken.
    pub steps: usize,
}

/// A deterministic point set of `n` points in [0, w] × [0, h] × [0, w]: a lattice of
/// `dims` cells (centres jittered by ±20 % of the spacing) from which points are removed
/// at random down to `n` (xorshift, `seed`), so spacing and volumes are uneven as in the
/// 162/1016/2025-point sets of the plastic squeeze (`docs/reference-cases.md`). Volumes: closest distance cubed, rescaled to w² h.
pub fn jittered_point_set(
    n: usize,
    dims: [usize; 3],
    w: f64,
    seed: u64,
) -> Result<ParticleSet, SphError> {
    let s = w / dims[0] as f64;
    let h = s * dims[1] as f64;
    let mut state = seed.max(1);
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut pts = Vec::new();
    for i in 0..dims[0] {
        for j in 0..dims[1] {
            for k in 0..dims[2] {
                let mut p = [0.0; 3];
                for (d, idx) in [i, j, k].into_iter().enumerate() {
                    p[d] = (idx as f64 + 0.5 + 0.4 * (rnd() - 0.5)) * s;
                }
                pts.push(deform_core::Vec3::new(p[0], p[1], p[2]));
            }
        }
    }
    while pts.len() > n {
        let k = ((rnd() * pts.len() as f64) as usize).min(pts.len() - 1);
        pts.swap_remove(k);
    }
    ParticleSet::from_points(pts, Some(w * h * w))
}

/// The plastic squeeze of point sets (`docs/reference-cases.md`): a point set of about `n` particles (162, 1016 or 2025)
/// filling a 0.1 m wide block (height 0.1 × dims[1]/dims[0]) on a floor, squeezed to
/// half its height by a kinematic plate (half-spaces, slip with friction 0.5) in 0.3 s
/// (half-cosine ramp), held 0.05 s, lifted in 0.15 s, then 0.1 s free; Neo-Hookean
/// E = 2e4 Pa, ν = 0.4 (bulk modulus 33 kPa),
/// ρ = 1000 with `plasticity` (`bargteil` or `von-mises`), yield stress 500 Pa, gravity,
/// explicit, cubic spline over 2.5 spacings, hourglass weight `hourglass`. Fails (Err) on
/// a non-finite state or an inverted particle. Heights are relative to the highest
/// initial particle (the plate stops at half the block height, 0.535 / 0.518 / 0.514
/// of it for the three sets).
pub fn plastic_squeeze(
    n: usize,
    plasticity: &str,
    hourglass: f64,
) -> Result<SqueezeResult, SphError> {
    use deform_core::collider::{Boundary as Contact, Collider, Keyframe, Motion, Shape};
    let dims = match n {
        0..=400 => [6, 5, 6],
        401..=1500 => [11, 9, 11],
        _ => [14, 11, 14],
    };
    let w = 0.1;
    let h = w * dims[1] as f64 / dims[0] as f64;
    let set = jittered_point_set(n, dims, w, 0x5eed + n as u64)?;
    let total: f64 = set.volume.iter().sum();
    let m = deform_materials::registry().create::<f64>(
        "neo-hookean",
        Params::new()
            .with("youngs_modulus", 2e4)
            .with("poisson_ratio", 0.4)
            .with("plasticity", plasticity)
            .with("yield_stress", 500.0),
    )?;
    let top0 = set.position.iter().map(|p| p.y).fold(f64::MIN, f64::max);
    let key = |t: f64, y: f64| Keyframe {
        time: t,
        position: [0.0, y, 0.0],
        orientation: [1.0, 0.0, 0.0, 0.0],
    };
    let (t_press, t_hold, t_lift, t_end) = (0.3, 0.35, 0.5, 0.6);
    // Smooth (half-cosine) press and lift, sampled by keyframes, so the plate starts and
    // stops without a velocity jump (which would send a pressure wave ρ c v through).
    let mut keyframes = Vec::new();
    let segments = 16;
    for k in 0..=segments {
        let s = k as f64 / segments as f64;
        let ease = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
        keyframes.push(key(s * t_press, top0 + (0.5 * h - top0) * ease));
    }
    for k in 0..=segments {
        let s = k as f64 / segments as f64;
        let ease = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
        keyframes.push(key(
            t_hold + s * (t_lift - t_hold) + if k == 0 { 1e-9 } else { 0.0 },
            0.5 * h + (2.0 * h - 0.5 * h) * ease,
        ));
    }
    let plate = Collider {
        name: "plate".into(),
        shape: Shape::HalfSpace {
            normal: [0.0, -1.0, 0.0],
        },
        motion: Motion::Keyframed { keyframes },
        boundary: Contact::Slip,
        friction: 0.5,
        reference_point: [0.0; 3],
    };
    let floor = Collider::new_static(
        "floor",
        Shape::HalfSpace {
            normal: [0.0, 1.0, 0.0],
        },
        [0.0; 3],
    )
    .with_boundary(Contact::Slip, 0.5);
    let params = SphParams {
        gravity: [0.0, -9.81, 0.0],
        hourglass,
        // 2.5 spacings: over 2 (of the jittered set's median closest distance) some particles
        // keep only 4 neighbours and the 162-point set inverts one at α = 0.05…0.2.
        support: Support::Spacings(2.5),
        ..Default::default()
    };
    let boundary = Boundary {
        colliders: vec![floor, plate],
        ..Default::default()
    };
    let mut s = SphSolver::new(
        vec![BodySpec {
            particles: set,
            material: m,
            material_name: plasticity.into(),
            material_id: 0,
            density: 1000.0,
            velocity: [0.0; 3],
            angular_velocity: None,
            initial_deformation: None,
        }],
        params,
        boundary,
    )?;
    let volume = |s: &SphSolver| -> f64 {
        s.deformation_gradients()
            .iter()
            .zip(s.volumes())
            .map(|(f, v)| v * f.determinant())
            .sum::<f64>()
            / total
            - 1.0
    };
    let top = |s: &SphSolver| s.positions().iter().map(|p| p.y).fold(f64::MIN, f64::max);
    let start = std::time::Instant::now();
    let (mut vmax, mut jmin, mut steps, mut squeezed) = (0.0f64, f64::INFINITY, 0, f64::NAN);
    while s.time() < t_end - 1e-12 {
        let dt = s.stable_dt().min(t_end - s.time());
        let before = s.time();
        s.step(dt).map_err(|e| SphError::Scene(e.to_string()))?;
        steps += 1;
        vmax = vmax.max(volume(&s).abs());
        jmin = s
            .elastic_deformation_gradients()
            .iter()
            .map(|f| f.determinant())
            .fold(jmin, f64::min);
        if before < t_hold && s.time() >= t_hold {
            squeezed = top(&s) / top0;
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let states = s.plastic_states().unwrap_or(&[]);
    let np = states.len().max(1) as f64;
    let mean = states.iter().map(|p| p.plastic_strain).sum::<f64>() / np;
    let max = states.iter().map(|p| p.plastic_strain).fold(0.0, f64::max);
    let yielded = states.iter().filter(|p| p.plastic_strain > 1e-3).count() as f64 / np;
    let pvol = states
        .iter()
        .map(|p| (p.volume_ratio - 1.0).abs())
        .fold(0.0, f64::max);
    Ok(SqueezeResult {
        particles: s.particle_count(),
        volume_error_max: vmax,
        volume_error_end: volume(&s),
        min_jacobian: jmin,
        plastic_volume_error: pvol,
        plastic_strain: (mean, max),
        yielded_fraction: yielded,
        height_ratio: (squeezed, top(&s) / top0),
        wall_s,
        steps,
    })
}

/// One SPH run of the bar wave of `deform bench` (`docs/reference-cases.md`, the same bar and
/// error measure as the MPM sweep): L = 5 m, E = 100 Pa, ρ = 100 kg/m³, ν = 0,
/// Neo-Hookean, ε0 = 0.002, `n` node-centred particles along L and 5 × 5 across a
/// section of 4 spacings (with ν = 0 the 1D answer does not depend on it), face x = 0
/// fixed; one period (20 s). Error: RMS over the period of the free face's
/// displacement minus the series at X = L, relative to ε0 L.
#[derive(Clone, Debug)]
pub struct BarWaveRun {
    /// RMS error / (ε0 L).
    pub error: f64,
    /// Wall time of the stepping, s.
    pub wall_s: f64,
    /// Particles.
    pub particles: usize,
    /// Steps.
    pub steps: usize,
    /// Newton iterations (implicit), total.
    pub newton_iterations: u64,
}

/// Runs [`BarWaveRun`]'s case with `kernel`, `integrator` and `dt` (None: ½ of the CFL
/// step), for `periods` periods of 20 s. Implicit runs reuse the Cholesky factor
/// (modified Newton, [`deform_sph::NewtonParams::reuse_factor`]).
pub fn bar_wave(
    n: usize,
    kernel: deform_sph::KernelKind,
    integrator: Integrator,
    dt: Option<f64>,
    periods: f64,
) -> Result<BarWaveRun, SphError> {
    let (l, c, eps0) = (5.0, 1.0, 0.002);
    let dx = l / (n as f64 - 1.0);
    let b = 4.0 * dx;
    let set = ParticleSet::lattice_per_axis([0.0; 3], [l, b, b], [dx, dx, dx], Centering::Node)?;
    let mut params = SphParams {
        integrator,
        kernel,
        support: Support::Spacings(2.5),
        ..Default::default()
    };
    params.newton.reuse_factor = integrator.is_implicit();
    let a = neo_hookean_stretch(100.0, eps0);
    let mut s = SphSolver::new(
        vec![body(set, law("neo-hookean", 100.0, 0.0)?, 100.0, Some(a))],
        params,
        fixed_free(0.0, l - 1e-6),
    )?;
    let dt = dt.unwrap_or(0.5 * s.stable_dt());
    let t_end = periods * 4.0 * l / c;
    let start = std::time::Instant::now();
    let (t, x) = run(&mut s, dt, t_end)?;
    let wall_s = start.elapsed().as_secs_f64();
    let amp = (a - 1.0) * l;
    let series = |t: f64| -> f64 {
        (1..400)
            .map(|k| {
                let m = (2 * k - 1) as f64;
                let w = m * std::f64::consts::PI * c / (2.0 * l);
                8.0 * amp * (w * t).cos() / (m * m * std::f64::consts::PI.powi(2))
            })
            .sum()
    };
    let e: Vec<f64> = t
        .iter()
        .zip(&x)
        .map(|(&t, p)| p[0] - l - series(t))
        .collect();
    let (mut num, mut den) = (0.0, 0.0);
    for k in 1..t.len() {
        let w = t[k] - t[k - 1];
        num += 0.5 * w * (e[k - 1] * e[k - 1] + e[k] * e[k]);
        den += w;
    }
    Ok(BarWaveRun {
        error: (num / den.max(1e-300)).sqrt() / amp,
        wall_s,
        particles: s.particle_count(),
        steps: t.len() - 1,
        newton_iterations: s.stats().total_newton_iterations,
    })
}

/// Samples (t s, free-end y displacement m, [`SphSolver::hourglass_measure`]) of [`hourglass_study`].
pub type HourglassSamples = Vec<(f64, f64, f64)>;

/// Zero-energy-mode control on and off: the clamped bar of `docs/reference-cases.md` in bending
/// (v_y = 0.05 (x/L)² m/s), explicit at `dt` for `t_end` s with hourglass weight
/// `alpha`. Returns the samples of every step and, if a step failed (non-finite or
/// inverted state), its error (the samples then end there).
pub fn hourglass_study(
    alpha: f64,
    dt: f64,
    t_end: f64,
) -> Result<(HourglassSamples, Option<String>), SphError> {
    let set = ParticleSet::lattice([-0.03, 0.0, 0.0], [0.5, 0.05, 0.05], 0.01, Centering::Cell)?;
    let params = SphParams {
        hourglass: alpha,
        ..Default::default()
    };
    let mut boundary = fixed_free(0.0, 0.49);
    boundary.velocity_profile = Some((1, 0, 0.05, 0.5, 2.0));
    let mut s = SphSolver::new(
        vec![body(set, law("neo-hookean", 1e6, 0.3)?, 1000.0, None)],
        params,
        boundary,
    )?;
    let mut r = Vec::new();
    s.probe_readings(&mut r);
    let y0 = r[0].position[1];
    let mut out = vec![(0.0, 0.0, s.hourglass_measure())];
    let run = run_until(
        &mut s,
        t_end,
        1e-12,
        |_| dt,
        |s| {
            s.probe_readings(&mut r);
            out.push((s.time(), r[0].position[1] - y0, s.hourglass_measure()));
        },
    );
    Ok((out, run.err().map(|e| e.to_string())))
}
