//! The homogeneous stretch through a solver (issue 6): a block pulled (and, in a second
//! run, pushed) by two kinematic plates, the nominal stress the solver reports against
//! `deform curves` for the same material. This ties the solver's whole contact and
//! stress chain (P2G of V⁰ P Fᵀ, grid forces, the plates' velocity condition, the
//! wrench readout) to the material's closed-form uniaxial curve.
//!
//! Set-up: a 0.14 × 0.06 × 0.06 m block (ρ = 1000 kg/m³, E = 1e5 Pa, ν = 0.3), no
//! gravity. Its last 2 cm at each end sit inside a plate with the bilateral frictionless
//! `slip` condition, like a specimen in frictionless grips: every grid node inside a
//! plate moves with it along x and freely across, so the ends follow the plates and
//! contract laterally without restraint (a plate that only touches a face cannot pull
//! in MPM: the face particles' kernels reach only a few nodes inside it). The particle
//! push-out is off (it would expel the gripped ends). The free 0.1 m between the plates
//! is then in uniaxial stress, F = diag(λ, a, a) with zero lateral stress: exactly the
//! `uniaxial` mode of `deform curves`. Each plate moves by a smooth (smootherstep)
//! ramp, 0.05 (λ_end − 1) m, over 1 s: 50 periods of the block's fundamental mode, so
//! inertia is about 1e-3 of the stress.
//!
//! Measure, as in a tensile test with a load cell and an extensometer: the plates'
//! force on the material over the reference cross-section A₀ (mean of the two plates,
//! tension positive) is the solver's nominal stress; λ is the gauge stretch, the
//! distance between two probes (the particle layers nearest X = ±2.5 cm from the
//! centre) over its initial value. Both are averaged over windows of 0.05 s
//! (cell-crossing noise), and the largest relative difference between the window mean
//! of the stress and the window mean of the curve at the gauge stretch, over
//! |λ − 1| ≥ 0.05, is the error.
//!
//! SPH (total Lagrangian, no grid to grip with) gets the force-controlled version of
//! the same test: a free–free bar starting in the curve's homogeneous state at λ =
//! 1.1, 1.25, 1.5 with the matching end loads ±A₀ P11(λ) on its end faces, damped to
//! rest; the error is the relative difference between the applied P11 and the curve at
//! the gauge stretch the bar settles at. A solver whose forces or volumes were off (the
//! small-strain SPH deform started from had forces 4× too large) settles elsewhere.

use std::sync::Arc;
use std::time::Instant;

use deform_core::collider::{Boundary, Collider, Keyframe, Motion, Shape};
use deform_core::solver::ProbeReading;
use deform_core::solver::{Solver, Wrench};
use deform_core::Material;
use deform_materials::curves::{stress_at, Mode, StressMeasure};
use deform_materials::elastic::fixed_corotated::FixedCorotated;
use deform_materials::elastic::neo_hookean::NeoHookean;
use deform_materials::elastic::stvk::StVenantKirchhoff;
use deform_mpm::{Body, MaterialGroup, MpmParams, MpmSolver, Probe, Volume, Wall};
use deform_sph::{BodySpec, Boundary as SphBoundary, Centering, Load, ParticleSet, Region};
use deform_sph::{Probe as SphProbe, SphParams, SphSolver, Support};

use super::{CaseResult, Plot, Report};

const CASE: &str = "homogeneous-stretch";
/// Free length between the plates, m.
const LENGTH: f64 = 0.1;
/// Length of each end held inside a plate, m.
const GRIP: f64 = 0.02;
/// Half the gauge length, m.
const GAUGE: f64 = 0.025;
/// Block side across, m.
const SIDE: f64 = 0.06;
/// Block centre, m (the domain is the cube [0, 0.3]³).
const CENTRE: f64 = 0.15;
/// Ramp time, s.
const RAMP: f64 = 1.0;
/// Averaging window, s.
const WINDOW: f64 = 0.05;
/// Plate half-thickness along x, m.
const PLATE: f64 = 0.02;

/// Smootherstep 6τ⁵ − 15τ⁴ + 10τ³: zero velocity and acceleration at both ends.
fn ramp(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (t * (6.0 * t - 15.0) + 10.0)
}

/// Keyframes of the plate on side `sign` (−1 left, +1 right) for a final plate
/// stretch `end` (separation of the inner faces over [`LENGTH`]), 40 segments.
fn keyframes(sign: f64, end: f64) -> Vec<Keyframe> {
    (0..=40)
        .map(|k| {
            let time = RAMP * k as f64 / 40.0;
            let face = CENTRE + sign * 0.5 * LENGTH * (1.0 + (end - 1.0) * ramp(time / RAMP));
            Keyframe {
                time,
                position: [face + sign * PLATE, CENTRE, CENTRE],
                orientation: [1.0, 0.0, 0.0, 0.0],
            }
        })
        .collect()
}

/// The plate stretch at time `t`: the keyframes' linear interpolation of the ramp.
fn stretch(t: f64, end: f64) -> f64 {
    let u = (t / RAMP).clamp(0.0, 1.0) * 40.0;
    let k = (u.floor() as usize).min(39);
    let (a, b) = (ramp(k as f64 / 40.0), ramp((k + 1) as f64 / 40.0));
    1.0 + (end - 1.0) * (a + (b - a) * (u - k as f64))
}

fn plate(name: &str, sign: f64, end: f64) -> Collider {
    Collider {
        name: name.into(),
        shape: Shape::Box {
            half_extents: [PLATE, 0.05, 0.05],
        },
        motion: Motion::Keyframed {
            keyframes: keyframes(sign, end),
        },
        boundary: Boundary::Slip,
        friction: 0.0,
        reference_point: [0.0; 3],
    }
}

/// One stretch run's outcome.
struct Run {
    /// Window means (λ, solver P11, curve P11), Pa.
    windows: Vec<(f64, f64, f64)>,
    /// Per-step (λ, solver P11) for the plot.
    trace: Vec<(f64, f64)>,
    /// Largest relative difference of the window means with |λ − 1| ≥ 0.05.
    error: f64,
    /// Plate separation over the free length at the end.
    plate_stretch: f64,
    /// Gauge stretch at the end.
    gauge_stretch: f64,
    particles: usize,
    wall_s: f64,
}

fn run_one(law: Arc<dyn Material<f64>>, end: f64, dx: f64) -> Result<Run, String> {
    let mut params = MpmParams::new([0.0; 3], [0.3; 3], dx);
    params.gravity = [0.0; 3];
    params.wall = Wall::None;
    params.particle_pushout = false;
    let h = dx / 2.0;
    let total = LENGTH + 2.0 * GRIP;
    let (nx, ny) = ((total / h).round() as usize, (SIDE / h).round() as usize);
    let lo = [
        CENTRE - 0.5 * total,
        CENTRE - 0.5 * SIDE,
        CENTRE - 0.5 * SIDE,
    ];
    let mut positions = Vec::with_capacity(nx * ny * ny);
    for i in 0..nx {
        for j in 0..ny {
            for k in 0..ny {
                positions.push([
                    lo[0] + (i as f64 + 0.5) * h,
                    lo[1] + (j as f64 + 0.5) * h,
                    lo[2] + (k as f64 + 0.5) * h,
                ]);
            }
        }
    }
    let area = (ny as f64 * h).powi(2);
    // Gauge probes: the particle layer nearest X = centre ± GAUGE (a slab of width h).
    let layer = |x: f64| lo[0] + (((x - lo[0]) / h - 0.5).round() + 0.5) * h;
    let (xl, xr) = (layer(CENTRE - GAUGE), layer(CENTRE + GAUGE));
    let probe = |name: &str, x: f64| Probe {
        name: name.into(),
        min: [x - 0.5 * h, 0.0, 0.0],
        max: [x + 0.5 * h, 0.3, 0.3],
    };
    let probes = vec![probe("gauge_left", xl), probe("gauge_right", xr)];
    let body = Body::new(0, positions, Volume::Uniform(h * h * h));
    let materials = vec![MaterialGroup {
        name: "block".into(),
        law: law.clone(),
        density: 1000.0,
    }];
    let colliders = vec![plate("left", -1.0, end), plate("right", 1.0, end)];
    let mut s = MpmSolver::<f64>::new(params, materials, vec![body], colliders, probes)
        .map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let mut wrenches: Vec<Wrench> = Vec::new();
    let mut readings: Vec<ProbeReading> = Vec::new();
    s.probe_readings(&mut readings);
    let gauge0 = readings[1].position[0] - readings[0].position[0];
    let mut trace = Vec::new();
    let mut windows = Vec::new();
    let mut lateral = [1.0f64; 2];
    let (mut n, mut sum_l, mut sum_p, mut sum_c) = (0usize, 0.0, 0.0, 0.0);
    let mut window_end = WINDOW;
    while s.time() < RAMP - 1e-12 {
        let dt = s.stable_dt().min(window_end - s.time()).max(1e-9);
        s.step(dt)
            .map_err(|e| format!("t = {:.4} s: {e}", s.time()))?;
        s.collider_wrenches(&mut wrenches);
        s.probe_readings(&mut readings);
        // The force on the material: the right plate pulls it towards +x in tension.
        let p11 = 0.5 * (wrenches[1].force[0] - wrenches[0].force[0]) / area;
        let l = (readings[1].position[0] - readings[0].position[0]) / gauge0;
        let c = uniaxial_nominal(law.as_ref(), l, &mut lateral)?;
        trace.push((l, p11));
        n += 1;
        sum_l += l;
        sum_p += p11;
        sum_c += c;
        if s.time() >= window_end - 1e-12 {
            let k = n as f64;
            windows.push((sum_l / k, sum_p / k, sum_c / k));
            (n, sum_l, sum_p, sum_c) = (0, 0.0, 0.0, 0.0);
            window_end += WINDOW;
        }
    }
    let error = windows
        .iter()
        .filter(|w| (w.0 - 1.0).abs() >= 0.05)
        .map(|w| ((w.1 - w.2) / w.2).abs())
        .fold(0.0, f64::max);
    Ok(Run {
        gauge_stretch: trace.last().map_or(1.0, |t| t.0),
        windows,
        trace,
        error,
        plate_stretch: stretch(RAMP, end),
        particles: s.particle_count(),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The SPH bar of the stretch case: 1 m × 0.2 m × 0.2 m, node-centred spacing 4 cm
/// (26 × 6 × 6 = 936 particles; node-centred volumes sum to the box, so A₀ = 0.04 m²).
const SPH_L: f64 = 1.0;
const SPH_W: f64 = 0.2;
const SPH_SPACING: f64 = 0.04;

/// One SPH load level: the bar starts in the homogeneous state of `deform curves` at
/// stretch `target` and carries the matching end loads ±A₀ P11(target), free–free,
/// with mass-proportional damping; returns (gauge stretch, applied P11, curve P11 at
/// the gauge stretch) at rest.
fn sph_one(law: &Arc<dyn Material<f64>>, target: f64) -> Result<(f64, f64, f64), String> {
    let set = ParticleSet::lattice(
        [0.0; 3],
        [SPH_L, SPH_W, SPH_W],
        SPH_SPACING,
        Centering::Node,
    )
    .map_err(|e| e.to_string())?;
    let mut lateral = [1.0f64; 2];
    let f0 =
        deform_materials::curves::deformation(law.as_ref(), Mode::Uniaxial, target, &mut lateral)
            .map_err(|e| format!("curve at λ = {target}: {e:?}"))?;
    let p_applied = law.first_piola(&f0)[(0, 0)];
    let force = p_applied * SPH_W * SPH_W;
    let slab = |x: f64| Region::Box {
        min: [x - 0.25 * SPH_SPACING, -1e9, -1e9],
        max: [x + 0.25 * SPH_SPACING, 1e9, 1e9],
    };
    let (gl, gr) = (7.0 * SPH_SPACING, SPH_L - 7.0 * SPH_SPACING);
    let boundary = SphBoundary {
        loads: vec![
            Load {
                region: slab(0.0),
                force: [-force, 0.0, 0.0],
                release_time: f64::INFINITY,
            },
            Load {
                region: slab(SPH_L),
                force: [force, 0.0, 0.0],
                release_time: f64::INFINITY,
            },
        ],
        probes: vec![
            SphProbe {
                name: "gauge_left".into(),
                region: slab(gl),
            },
            SphProbe {
                name: "gauge_right".into(),
                region: slab(gr),
            },
        ],
        ..Default::default()
    };
    let f0_rows: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| f0[(i, j)]));
    let body = BodySpec {
        particles: set,
        material: law.clone(),
        material_name: "block".into(),
        material_id: 0,
        density: 1000.0,
        velocity: [0.0; 3],
        angular_velocity: None,
        initial_deformation: Some((f0_rows, [0.5 * SPH_L, 0.5 * SPH_W, 0.5 * SPH_W])),
    };
    let params = SphParams {
        support: Support::Spacings(2.5),
        damping: SPH_DAMPING,
        ..Default::default()
    };
    let mut s = SphSolver::new(vec![body], params, boundary).map_err(|e| e.to_string())?;
    let dt = 0.5 * s.stable_dt();
    let mut readings = Vec::new();
    let (mut sum, mut n) = (0.0, 0usize);
    while s.time() < SPH_T_END {
        s.step(dt)
            .map_err(|e| format!("t = {:.3} s: {e}", s.time()))?;
        if s.time() > SPH_T_END - 0.1 {
            s.probe_readings(&mut readings);
            sum += (readings[1].position[0] - readings[0].position[0]) / (gr - gl);
            n += 1;
        }
    }
    let l = sum / n.max(1) as f64;
    let c = uniaxial_nominal(law.as_ref(), l, &mut lateral)?;
    Ok((l, p_applied, c))
}

/// `deform curves`' uniaxial nominal stress P11 (Pa) at stretch `l`, the lateral
/// stretches solved from the guess `lateral` (updated).
fn uniaxial_nominal(
    law: &dyn Material<f64>,
    l: f64,
    lateral: &mut [f64; 2],
) -> Result<f64, String> {
    stress_at(law, Mode::Uniaxial, StressMeasure::Nominal, l, lateral)
        .map_err(|e| format!("curve at λ = {l}: {e:?}"))
}

/// The stretches of the SPH load levels (tension only: the free–free bar, 5 widths
/// long, would buckle under end loads at ≈ 3 % compression).
const SPH_TARGETS: [f64; 3] = [1.1, 1.25, 1.5];

/// Mass-proportional damping of the SPH bar, 1/s (about 0.6 of critical for its
/// fundamental mode, 2π / 0.2 s).
const SPH_DAMPING: f64 = 40.0;
/// Time the SPH bar is run, s (the last 0.1 s are averaged).
const SPH_T_END: f64 = 1.0;

/// The laws compared (every built-in hyperelastic family with a uniaxial curve).
fn laws() -> Vec<(&'static str, Arc<dyn Material<f64>>)> {
    let (mu, lambda) = deform_core::material::lame(1e5, 0.3);
    vec![
        ("neo-hookean", Arc::new(NeoHookean::<f64>::new(mu, lambda))),
        ("stvk", Arc::new(StVenantKirchhoff::<f64>::new(mu, lambda))),
        (
            "fixed-corotated",
            Arc::new(FixedCorotated::<f64>::new(mu, lambda)),
        ),
    ]
}

/// Tolerance on the relative stress difference.
pub const TOLERANCE: f64 = 0.02;

/// Runs the case: dx = 1 cm (1280 particles) with `quick`, 5 mm (10,240) without;
/// tension to λ = 1.5 and compression to λ = 0.7 for each law.
pub fn run(quick: bool, r: &mut Report) {
    let dx = if quick { 0.01 } else { 0.005 };
    let mut curves = Vec::new();
    for (name, law) in laws() {
        for end in [1.5, 0.7] {
            let variant = format!("quadratic APIC f64, {name}, slip plates to λ = {end}");
            match run_one(law.clone(), end, dx) {
                Ok(run) => {
                    r.results.push(CaseResult::below(
                        CASE,
                        "mpm",
                        &variant,
                        format!("dx = {dx} m, {} particles", run.particles),
                        "max abs(P11 plates / P11 curve − 1), 0.05 s means",
                        run.error,
                        TOLERANCE,
                        run.wall_s,
                    ));
                    r.results.push(CaseResult::info(
                        CASE,
                        "mpm",
                        &variant,
                        format!("dx = {dx} m, {} particles", run.particles),
                        &format!(
                            "gauge stretch at the end (plates: {:.3})",
                            run.plate_stretch
                        ),
                        run.gauge_stretch,
                        run.wall_s,
                    ));
                    if !quick && name == "neo-hookean" {
                        curves.push((
                            format!("MPM plates, λ → {end}"),
                            run.trace.iter().step_by(8).copied().collect(),
                            false,
                        ));
                        curves.push((
                            format!("deform curves uniaxial, λ → {end}"),
                            run.windows.iter().map(|w| (w.0, w.2)).collect(),
                            true,
                        ));
                    }
                }
                Err(e) => {
                    r.notes.push(format!("{CASE} ({variant}): {e}"));
                    r.results.push(CaseResult::below(
                        CASE,
                        "mpm",
                        &variant,
                        format!("dx = {dx} m"),
                        "max abs(P11 plates / P11 curve − 1), 0.05 s means",
                        f64::INFINITY,
                        TOLERANCE,
                        0.0,
                    ));
                }
            }
        }
    }
    for (name, law) in laws() {
        let variant = format!("cubic spline explicit, {name}, end loads, damped to rest");
        let t0 = Instant::now();
        let mut error = 0.0f64;
        let mut failure = None;
        for target in SPH_TARGETS {
            match sph_one(&law, target) {
                Ok((_, p, c)) => error = error.max(((p - c) / c).abs()),
                Err(e) => failure = Some(format!("λ = {target}: {e}")),
            }
        }
        if let Some(e) = failure {
            r.notes.push(format!("{CASE} (sph, {variant}): {e}"));
            error = f64::INFINITY;
        }
        r.results.push(CaseResult::below(
            CASE,
            "sph",
            &variant,
            format!("26 × 6 × 6 = 936 particles, λ = {SPH_TARGETS:?}"),
            "max abs(P11 loads / P11 curve at the gauge stretch − 1)",
            error,
            TOLERANCE,
            t0.elapsed().as_secs_f64(),
        ));
    }
    if !curves.is_empty() {
        r.plots.push(Plot {
            file: "homogeneous_stretch.svg".into(),
            title: "block between slip plates, neo-Hookean: nominal stress vs stretch".into(),
            x_label: "λ".into(),
            y_label: "P11 (Pa)".into(),
            log: false,
            curves,
        });
    }
}

#[cfg(test)]
mod tests {
    /// The quick variant, as CI runs it.
    #[test]
    fn plates_report_the_uniaxial_curve() {
        let mut r = super::Report::default();
        super::run(true, &mut r);
        for row in &r.results {
            println!("{} {} = {:.4e}", row.variant, row.measure, row.error);
        }
        assert!(r.notes.is_empty(), "{:?}", r.notes);
        assert_eq!(r.results.len(), 15);
        assert!(r.results.iter().all(|x| x.pass), "{:?}", r.results);
    }

    #[test]
    fn the_keyframes_give_the_stretch_exactly() {
        for end in [1.5, 0.7] {
            let left = super::keyframes(-1.0, end);
            let right = super::keyframes(1.0, end);
            for (a, b) in left.iter().zip(&right) {
                let sep = (b.position[0] - super::PLATE) - (a.position[0] + super::PLATE);
                let l = super::stretch(a.time, end);
                assert!((sep / super::LENGTH - l).abs() < 1e-12);
            }
            assert!((super::stretch(1.0, end) - end).abs() < 1e-12);
            assert!((super::stretch(0.0, end) - 1.0).abs() < 1e-15);
        }
    }
}
