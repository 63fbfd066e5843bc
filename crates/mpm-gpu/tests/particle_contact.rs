//! The particle tool contact (`tool_contact = "particle"`, `shaders/contact.wgsl` and the
//! node friction of `shaders/p2g_grid.wgsl`) against the CPU f32 solver, on whatever
//! adapter wgpu finds (CI: lavapipe). Without an adapter each test prints why and
//! returns.
//!
//! The scene: an elastic block (8 × 12 × 8 = 768 particles, 2 per cell and axis) on a
//! sticky static table, a box tool on its top moving down and sideways while turning
//! (`separate`, μ = 1: the Coulomb cone of the node friction is exercised), and a sphere
//! poking into one side face fast enough, and from deep enough, for the push-out (which
//! with this contact moves only particles deeper than a quarter cell) to act on top of
//! the contact. Bottom and top particle layers start 0.3 particle spacings into the
//! table and the tool (φ = d − r = −0.3 h), so the contacts hold from the first step
//! and no particle sits near the φ = 0 switch of the contact law, where an f32 rounding
//! difference would change the impulse of a particle by m |v_n| (the test would then
//! measure the switch, not the rounding).
//!
//! # Tolerances
//!
//! Both solvers are f32 with the same formulas; they differ only in the order of the sums
//! (the GPU gathers per node in bin order, the CPU scatters per particle in storage
//! order) and in precision of the contact arithmetic (the CPU forms φ, v_n and the
//! friction in f64 from the f32 state, the GPU in f32). Each node sum has k ≤ 27 × 8
//! terms, so one step perturbs a node's momentum by at most k ε ≈ 1.3e-5 relative
//! (ε = 2⁻²⁴); over the 60 steps of this stable, non-chaotic run such errors at most add:
//! 60 × 1.3e-5 ≈ 8e-4. Hence: particle velocities within 1e-3 of the largest speed,
//! positions within 1e-3 of the largest displacement (both worst-case bounds, not
//! estimates). The wrench is a difference quantity (the momentum change of a step,
//! Σ m Δv / dt, with Δv ≈ 1e-2 of v and the overlap φ ≈ 1e-4 m formed from coordinates
//! ≈ 5e-2 m): its rounding is amplified by |v|/|Δv| ≈ |x|/|φ| ≈ 1e2 to 1e3, so the
//! force trace is held to 1e-2 of its peak per step and to 2e-3 of the peak RMS. The
//! torque about the reference point is T − r × F with T formed about the origin, so it
//! is held to the same fractions of |r| |F|peak.

use deform_core::solver::{FrameData, Solver, Wrench};
use deform_mpm_gpu::probe_adapter;
use deform_scene::Scene;

const STEPS: usize = 60;
const DT: f64 = 1e-4;

/// The scene of the module docs.
const SCENE: &str = r#"
[simulation]
solver = "mpm"
end_time = 0.006
dt = 1e-4
gravity = [0.0, -9.81, 0.0]

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [0.1, 0.1, 0.1]
dx = 0.005
wall = "separate"
tool_contact = "particle"

[[material]]
name = "block"
model = "fixed-corotated"
youngs_modulus = 3.0e4
poisson_ratio = 0.4
density = 1200

[[body]]
material = "block"
shape = "box"
min = [0.04, 0.02, 0.04]
max = [0.06, 0.05, 0.06]
particles_per_cell = 2

# Particle spacing h = 0.0025 m, radius r = h/2: bottom centres at y = 0.02125.
[[collider]]
name = "table"
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.1, 0.02075, 0.1]
boundary = "sticky"

# Top centres at y = 0.04875: the face at 0.04925 is 0.3 h into the top layer.
[[collider]]
name = "tool"
shape = "box"
min = [0.035, 0.04925, 0.035]
max = [0.065, 0.06, 0.065]
boundary = "separate"
friction = 1.0
motion = "kinematic"
velocity = [0.1, -0.2, 0.0]
angular_velocity = [0.0, 0.0, 0.5]

# Into the +x face (x = 0.06) at mid-height: 20 particles touch it, the 4 deepest have
# their centres 0.68 h inside (the push-out moves those deeper than 0.5 h).
[[collider]]
name = "poker"
shape = "sphere"
center = [0.06125, 0.035, 0.05]
radius = 0.00475
boundary = "slip"
friction = 0.3
motion = "kinematic"
velocity = [-0.3, 0.0, 0.0]
"#;

fn adapter() -> Option<String> {
    match probe_adapter() {
        Ok(a) => Some(a.name),
        Err(e) => {
            eprintln!("skipping the GPU test: {e}");
            None
        }
    }
}

fn scene() -> Scene {
    Scene::parse(SCENE, "contact.toml").expect("scene")
}

fn gpu() -> Box<dyn Solver> {
    let registry = deform_materials::registry();
    Box::new(deform_mpm_gpu::scene::build(&scene(), &registry).expect("gpu solver"))
}

fn cpu_f32() -> Box<dyn Solver> {
    let registry = deform_materials::registry();
    Box::new(deform_mpm::scene::build_typed::<f32>(&scene(), &registry).expect("cpu solver"))
}

/// Steps `STEPS` times at `DT`, reading every collider's wrench after each step.
fn run(s: &mut dyn Solver) -> Vec<Vec<Wrench>> {
    let mut w = Vec::new();
    (0..STEPS)
        .map(|k| {
            s.step(DT).unwrap_or_else(|e| panic!("step {k}: {e}"));
            s.collider_wrenches(&mut w);
            w.clone()
        })
        .collect()
}

/// Positions and velocities by particle id.
fn state(s: &dyn Solver) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let mut f = FrameData::default();
    s.frame(&mut f);
    let n = f.position.len();
    if f.id.len() != n {
        // The GPU frame is in id order.
        return (f.position, f.velocity);
    }
    let (mut x, mut v) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
    for k in 0..n {
        x[f.id[k] as usize] = f.position[k];
        v[f.id[k] as usize] = f.velocity[k];
    }
    (x, v)
}

fn norm(a: &[f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn diff(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    norm(&[a[0] - b[0], a[1] - b[1], a[2] - b[2]])
}

#[test]
fn particle_contact_matches_the_cpu_f32_solver_wrench_included() {
    let Some(name) = adapter() else { return };
    let x0 = state(cpu_f32().as_ref()).0;
    let mut g = gpu();
    let mut c = cpu_f32();
    let wg = run(g.as_mut());
    let wc = run(c.as_mut());
    let (xg, vg) = state(g.as_ref());
    let (xc, vc) = state(c.as_ref());
    // Particle state.
    let vmax = vc.iter().map(norm).fold(0.0, f64::max);
    let umax = xc
        .iter()
        .zip(&x0)
        .map(|(a, b)| diff(a, b))
        .fold(0.0, f64::max);
    let dv = vg
        .iter()
        .zip(&vc)
        .map(|(a, b)| diff(a, b))
        .fold(0.0, f64::max);
    let dx = xg
        .iter()
        .zip(&xc)
        .map(|(a, b)| diff(a, b))
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: max |v| {vmax:.4e} m/s, max |Δv| gpu−cpu {dv:.3e} ({:.3e} of max |v|); \
         max displacement {umax:.4e} m, max |Δx| {dx:.3e} ({:.3e} of it)",
        dv / vmax,
        dx / umax
    );
    // Wrenches: per collider, the force trace and the torque trace.
    let names = ["table", "tool", "poker"];
    for (ci, what) in names.iter().enumerate() {
        let fc: Vec<[f64; 3]> = wc.iter().map(|w| w[ci].force).collect();
        let fg: Vec<[f64; 3]> = wg.iter().map(|w| w[ci].force).collect();
        let tc: Vec<[f64; 3]> = wc.iter().map(|w| w[ci].torque).collect();
        let tg: Vec<[f64; 3]> = wg.iter().map(|w| w[ci].torque).collect();
        let peak = fc.iter().map(norm).fold(0.0, f64::max);
        let worst = fg
            .iter()
            .zip(&fc)
            .map(|(a, b)| diff(a, b))
            .fold(0.0, f64::max);
        let rms = (fg
            .iter()
            .zip(&fc)
            .map(|(a, b)| diff(a, b).powi(2))
            .sum::<f64>()
            / STEPS as f64)
            .sqrt();
        // The reference point moves little over the run: its size at the end.
        let lever = match ci {
            0 => norm(&[0.05, 0.010375, 0.05]),
            1 => norm(&[0.05, 0.0546, 0.05]),
            _ => norm(&[0.06125, 0.035, 0.05]),
        };
        let tworst = tg
            .iter()
            .zip(&tc)
            .map(|(a, b)| diff(a, b))
            .fold(0.0, f64::max);
        let tpeak = tc.iter().map(norm).fold(0.0, f64::max);
        eprintln!(
            "{what}: peak |F| {peak:.4e} N; max |ΔF| {worst:.3e} N ({:.3e} of peak), RMS {rms:.3e} N \
             ({:.3e}); peak |T| {tpeak:.4e} N m, max |ΔT| {tworst:.3e} N m ({:.3e} of |r| |F|peak)",
            worst / peak,
            rms / peak,
            tworst / (lever * peak)
        );
        assert!(peak > 1e-3, "{what} pushes on the block: peak {peak} N");
        assert!(
            worst <= 1e-2 * peak,
            "{what}: max |ΔF| {worst} N, peak {peak} N"
        );
        assert!(
            rms <= 2e-3 * peak,
            "{what}: RMS |ΔF| {rms} N, peak {peak} N"
        );
        assert!(
            tworst <= 1e-2 * lever * peak,
            "{what}: max |ΔT| {tworst} N m, |r| |F|peak {} N m",
            lever * peak
        );
    }
    // The tool (moving +x and down) presses the top down and drags it along +x by
    // friction, within its cone μ = 1; the same on the GPU.
    for w in [&wc, &wg] {
        let f = &w[STEPS - 1][1].force;
        assert!(
            f[1] < 0.0 && f[0] > 0.0 && f[0] <= -f[1],
            "tool force on the block {f:?}"
        );
    }
    assert!(dv <= 1e-3 * vmax, "velocities: {dv} vs max {vmax}");
    assert!(dx <= 1e-3 * umax, "positions: {dx} vs displacement {umax}");
}

fn bytes(s: &dyn Solver, w: &[Vec<Wrench>]) -> Vec<u8> {
    let (x, v) = state(s);
    let mut out = Vec::new();
    for q in x.iter().chain(&v).flatten() {
        out.extend_from_slice(&q.to_le_bytes());
    }
    for step in w {
        for c in step {
            for q in c.force.iter().chain(&c.torque) {
                out.extend_from_slice(&q.to_le_bytes());
            }
        }
    }
    out
}

#[test]
fn particle_contact_repeat_runs_are_byte_identical() {
    let Some(_) = adapter() else { return };
    let mut a = gpu();
    let mut b = gpu();
    let wa = run(a.as_mut());
    let wb = run(b.as_mut());
    assert!(
        wa.iter().any(|w| norm(&w[1].force) > 1e-3),
        "the tool touches the block"
    );
    assert_eq!(bytes(a.as_ref(), &wa), bytes(b.as_ref(), &wb));
}

/// Signed distance to the poker's surface at time t (its centre moves at −0.3 m/s in x).
fn poker_distance(x: &[f64; 3], t: f64) -> f64 {
    diff(x, &[0.06125 - 0.3 * t, 0.035, 0.05]) - 0.00475
}

/// The push-out under the particle contact acts only below a quarter cell (0.5 h): after
/// one step the 4 particles that started 0.68 h deep in the poker sit on its surface
/// (outside by the push-out's margin ε ≤ 1e-6 dx plus f32 rounding of the coordinates),
/// and the 8 whose centres started 0.03 h inside were not moved: x = x⁰ + dt v (to f32
/// rounding of the coordinates, 4e-9 m), where a moved particle is off it by ≈ 0.68 h.
/// The same on the GPU and on the CPU.
#[test]
fn the_push_out_acts_only_below_a_quarter_cell_under_the_particle_contact() {
    let Some(_) = adapter() else { return };
    let h = 0.0025;
    let x0 = state(cpu_f32().as_ref()).0;
    let deep: Vec<usize> = (0..x0.len())
        .filter(|&i| poker_distance(&x0[i], 0.0) < -0.5 * h)
        .collect();
    let shallow: Vec<usize> = (0..x0.len())
        .filter(|&i| (-0.5 * h..0.0).contains(&poker_distance(&x0[i], 0.0)))
        .collect();
    assert_eq!((deep.len(), shallow.len()), (4, 8));
    for (what, mut s) in [("gpu", gpu()), ("cpu", cpu_f32())] {
        s.step(DT).expect("step");
        let (x, v) = state(s.as_ref());
        let off = |i: usize| diff(&x[i], &std::array::from_fn(|d| x0[i][d] + DT * v[i][d]));
        for &i in &deep {
            let d = poker_distance(&x[i], DT);
            assert!(
                (-1e-8..1e-7).contains(&d) && off(i) > 0.5 * h,
                "{what}: deep particle {i} at φ = {d:e} m, {:e} m off x⁰ + dt v",
                off(i)
            );
        }
        for &i in &shallow {
            assert!(
                off(i) < 1e-8,
                "{what}: shallow particle {i} moved {:e} m off x⁰ + dt v",
                off(i)
            );
        }
        let mut w = Vec::new();
        s.collider_wrenches(&mut w);
        assert!(
            w[2].force[0] < 0.0,
            "{what}: the poker pushes in −x: {:?}",
            w[2]
        );
    }
}
