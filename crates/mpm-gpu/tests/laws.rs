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

mod common;

use common::{adapter, dist, max_dist, run, End};
use deform_core::solver::{FrameData, Solver};
use deform_scene::Scene;

const STEPS: usize = 40;
const DT: f64 = 1e-4;

/// The block of `common::block_scene` with material lines `law` (E = 30 kPa, ν = 0.3).
fn scene(law: &str) -> String {
    common::block_scene(&format!(
        "{law}\nyoungs_modulus = 3.0e4\npoisson_ratio = 0.3"
    ))
}

fn parse(text: &str) -> Scene {
    Scene::parse(text, "law.toml").expect("scene")
}

fn gpu(text: &str) -> End {
    let registry = deform_materials::registry();
    run(
        Box::new(deform_mpm_gpu::scene::build(&parse(text), &registry).expect("gpu solver")),
        STEPS,
        DT,
    )
}

fn cpu_f32(text: &str) -> End {
    let registry = deform_materials::registry();
    run(
        Box::new(
            deform_mpm::scene::build_typed::<f32>(&parse(text), &registry).expect("cpu solver"),
        ),
        STEPS,
        DT,
    )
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
