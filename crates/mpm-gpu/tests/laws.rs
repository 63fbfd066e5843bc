//! The built-in laws with a GPU kernel other than fixed corotated (Neo-Hookean,
//! `neo_hookean.wgsl`; St. Venant–Kirchhoff, `stvk.wgsl`; Neo-Hookean with the von Mises
//! return; fixed corotated with the snow return, `snow.wgsl`) against the CPU f32 solver running the CPU law, on whatever adapter wgpu
//! finds (CI: lavapipe). Without an adapter each test prints why and returns.
//!
//! The scene: a soft block (E = 30 kPa, 8³ = 512 particles) thrown at 1.2 m/s against
//! the sticky floor wall band, obliquely, so that from the first step it is compressed
//! and sheared (strains of about 0.1 near the floor after 40 steps of 1e-4 s).
//!
//! # Tolerances
//!
//! Both solvers are f32 and differ only in the order of the P2G sums (and in how τ is
//! formed: μ (F Fᵀ − I) + λ ln J I on the GPU, P(F) Fᵀ on the CPU). A node sum has
//! k ≤ 27 × 8 terms, so a step perturbs the state by at most k ε ≈ 1.3e-5 relative
//! (ε = 2⁻²⁴); over 40 steps of this stable run the errors at most add, 40 × 1.3e-5 =
//! 5e-4: velocities within 1e-3 of the largest speed and positions within 1e-3 of the
//! largest displacement (worst-case bounds). The elastic energy ∝ |F − I|² amplifies the
//! error of F (≤ 5e-4 of |F| ≈ 1) by 2 / |F − I| ≈ 20: within 1e-2 relative.
//!
//! Each test also checks that it tells the laws apart: the CPU fixed corotated run is
//! farther from the CPU run of the law than 10 × the tolerance.

use deform_core::solver::{FrameData, Solver};
use deform_mpm_gpu::probe_adapter;
use deform_scene::Scene;

const STEPS: usize = 40;
const DT: f64 = 1e-4;

/// The scene of the module docs with material lines `law`.
fn scene(law: &str) -> String {
    format!(
        r#"
[simulation]
solver = "mpm"
end_time = 0.004
dt = 1e-4
gravity = [0.0, -9.81, 0.0]

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [0.2, 0.2, 0.2]
dx = 0.01
wall = "sticky"

[[material]]
name = "block"
{law}
youngs_modulus = 3.0e4
poisson_ratio = 0.3
density = 1000

[[body]]
material = "block"
shape = "box"
min = [0.08, 0.025, 0.08]
max = [0.12, 0.065, 0.12]
particles_per_cell = 2
velocity = [0.6, -1.0, 0.3]
"#
    )
}

fn adapter() -> Option<String> {
    match probe_adapter() {
        Ok(a) => Some(a.name),
        Err(e) => {
            eprintln!("skipping the GPU test: {e}");
            None
        }
    }
}

fn parse(text: &str) -> Scene {
    Scene::parse(text, "law.toml").expect("scene")
}

/// Positions and velocities by particle id, and the elastic energy, after the run.
struct End {
    x: Vec<[f64; 3]>,
    v: Vec<[f64; 3]>,
    elastic: f64,
    /// The largest accumulated plastic strain α.
    alpha: f64,
    /// `Solver::stable_dt` of the end state, s.
    stable_dt: f64,
    /// The smallest det F = det Fe det Fp.
    jmin: f64,
}

fn run(mut s: Box<dyn Solver>) -> End {
    for k in 0..STEPS {
        s.step(DT).unwrap_or_else(|e| panic!("step {k}: {e}"));
    }
    let mut f = FrameData::default();
    s.frame(&mut f);
    let n = f.position.len();
    let (mut x, mut v) = (f.position.clone(), f.velocity.clone());
    if f.id.len() == n {
        for k in 0..n {
            x[f.id[k] as usize] = f.position[k];
            v[f.id[k] as usize] = f.velocity[k];
        }
    }
    End {
        x,
        v,
        elastic: s.diagnostics().elastic_energy,
        jmin: s.diagnostics().min_jacobian,
        alpha: f.plastic_strain.iter().cloned().fold(0.0, f64::max),
        stable_dt: s.stable_dt(),
    }
}

fn gpu(text: &str) -> End {
    let registry = deform_materials::registry();
    run(Box::new(
        deform_mpm_gpu::scene::build(&parse(text), &registry).expect("gpu solver"),
    ))
}

fn cpu_f32(text: &str) -> End {
    let registry = deform_materials::registry();
    run(Box::new(
        deform_mpm::scene::build_typed::<f32>(&parse(text), &registry).expect("cpu solver"),
    ))
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn max_dist(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| dist(p, q)).fold(0.0, f64::max)
}

/// GPU against CPU f32 for the material lines `law` (module docs), and the CPU law
/// against the CPU fixed corotated.
fn compare(law: &str) {
    let Some(name) = adapter() else { return };
    let text = scene(law);
    let x0 = {
        let registry = deform_materials::registry();
        let s = deform_mpm::scene::build_typed::<f32>(&parse(&text), &registry).expect("cpu");
        let mut f = FrameData::default();
        s.frame(&mut f);
        let mut x = f.position.clone();
        for k in 0..x.len() {
            x[f.id[k] as usize] = f.position[k];
        }
        x
    };
    let g = gpu(&text);
    let c = cpu_f32(&text);
    let fc = cpu_f32(&scene("model = \"fixed-corotated\""));
    let vmax = c.v.iter().map(|v| dist(v, &[0.0; 3])).fold(0.0, f64::max);
    let umax = max_dist(&c.x, &x0);
    let dv = max_dist(&g.v, &c.v) / vmax;
    let dx = max_dist(&g.x, &c.x) / umax;
    let de = (g.elastic - c.elastic).abs() / c.elastic;
    let law_dv = max_dist(&fc.v, &c.v) / vmax;
    let law_de = (fc.elastic - c.elastic).abs() / c.elastic;
    eprintln!(
        "{name}, {law}: gpu vs cpu f32: max |Δv| {dv:.3e} of max |v| ({vmax:.4} m/s), max |Δx| \
         {dx:.3e} of max displacement ({umax:.4e} m), elastic energy {:.6e} vs {:.6e} J \
         (rel {de:.3e}); cpu fixed corotated vs cpu law: |Δv| {law_dv:.3e}, energy {law_de:.3e}",
        g.elastic, c.elastic
    );
    assert!(c.elastic > 1e-5, "the block is deformed: {} J", c.elastic);
    assert!(dv <= 1e-3, "velocities {dv:e}");
    assert!(dx <= 1e-3, "positions {dx:e}");
    assert!(de <= 1e-2, "elastic energy {de:e}");
    // The GPU's wave-speed bound (every particle, the law's bound of the principal-frame
    // probe) is at least the CPU's estimate, so its stable dt is at most the CPU's (up to
    // the f32 rounding of c and |v|max, 1e-6); and it is a bound, not a guess: within a
    // factor 2.
    eprintln!(
        "stable dt gpu {:.6e} s, cpu {:.6e} s",
        g.stable_dt, c.stable_dt
    );
    assert!(
        g.stable_dt <= c.stable_dt * (1.0 + 1e-6) && g.stable_dt >= 0.5 * c.stable_dt,
        "stable dt gpu {} s, cpu {} s",
        g.stable_dt,
        c.stable_dt
    );
    // det F is trilinear in F: its error is at most 3 × 5e-4 |F|² (|F| ≈ 1).
    let dj = (g.jmin - c.jmin).abs();
    eprintln!("min det F {:.6} vs {:.6} (|Δ| {dj:.3e})", g.jmin, c.jmin);
    assert!(dj <= 2e-3, "min det F {} vs {}", g.jmin, c.jmin);
    if law.contains("plasticity") {
        let da = (g.alpha - c.alpha).abs() / c.alpha;
        eprintln!(
            "max plastic strain {:.6e} vs {:.6e} (rel {da:.3e})",
            g.alpha, c.alpha
        );
        // α is a sum of return increments of F's deviator: the energy's bound applies.
        assert!(c.alpha > 1e-3, "the block yields: α {}", c.alpha);
        assert!(da <= 1e-2, "plastic strain {da:e}");
    }
    assert!(
        law_dv > 1e-2 || law_de > 1e-1,
        "the scene does not tell {law} from fixed corotated: |Δv| {law_dv:e}, energy {law_de:e}"
    );
}

#[test]
fn neo_hookean_matches_the_cpu_law() {
    compare("model = \"neo-hookean\"");
}

#[test]
fn stvk_matches_the_cpu_law() {
    compare("model = \"stvk\"");
}

#[test]
fn neo_hookean_with_the_von_mises_return_matches_the_cpu_law() {
    compare(
        "model = \"neo-hookean\"\nplasticity = \"von-mises\"\nyield_stress = 1.0e3\nhardening = 1.0e3",
    );
}

#[test]
fn fixed_corotated_with_the_snow_return_matches_the_cpu_law() {
    compare("model = \"fixed-corotated\"\nplasticity = \"snow\"");
}

#[test]
fn neo_hookean_with_the_snow_return_matches_the_cpu_law() {
    compare(
        "model = \"neo-hookean\"\nplasticity = \"snow\"\ncritical_compression = 0.05\ncritical_stretch = 0.02",
    );
}
