//! The `viscoelastic` law (Maxwell branches, a law with a history) in the explicit SPH
//! solver: the rows are initialised, advanced once per step and read for the stress as
//! `deform_core::material::history` asks (`src/history.rs`).
//!
//! * A held finite stretch relaxes through the solver as the closed-form Prony series
//!   (the corrected gradients reproduce an affine field exactly, so every particle is a
//!   homogeneous test).
//! * A bar pulled to the same extension at two speeds: the faster pull needs the larger
//!   force, the slow one approaches the fully relaxed law (Neo-Hookean μ∞, λ∞) from
//!   above, and their excesses over it stand in linear viscoelasticity's ratio; results
//!   are the same bits on one and two threads.
//! * Implicit integrators, which would not advance the rows, are refused.

mod common;

use std::sync::Arc;

use common::body;
use deform_core::material::Params;
use deform_core::solver::FrameData;
use deform_core::solver::{ProbeReading, Solver};
use deform_core::Material;
use deform_sph::*;

const MU0: f64 = 1000.0;
const LAMBDA0: f64 = 1500.0;

fn viscoelastic(mu0: f64, lambda0: f64, branches: &[(f64, f64)]) -> Arc<dyn Material<f64>> {
    let mut p = Params::new().with("mu", mu0).with("lambda", lambda0);
    for (k, (g, tau)) in branches.iter().enumerate() {
        p.insert(&format!("g{}", k + 1), *g);
        p.insert(&format!("tau{}", k + 1), *tau);
    }
    deform_materials::registry()
        .create::<f64>("viscoelastic", p)
        .unwrap()
}

/// Isochoric uniaxial stretch with log strain ε along x.
fn isochoric(eps: f64) -> [[f64; 3]; 3] {
    let (a, b) = (eps.exp(), (-eps / 2.0).exp());
    [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, b]]
}

/// Every particle of a small block stretched by an isochoric F₀ at t = 0 and held there
/// (all of them prescribed at zero velocity). With Cv = I at t = 0 the branches carry
/// their full overstress 2μᵢ dev ε₀, dev ε₀ = ε₀ (1, −½, −½), and a held F relaxes it
/// exactly as e^{−t/τᵢ}: σ₁₁ = μ∞ (e^{2ε₀} − 1) + Σ 2gᵢμ₀ε₀ e^{−t/τᵢ},
/// σ₂₂ = μ∞ (e^{−ε₀} − 1) − ½ Σ 2gᵢμ₀ε₀ e^{−t/τᵢ} (the Neo-Hookean of μ∞ at J = 1).
#[test]
fn a_held_stretch_relaxes_as_the_prony_series_through_the_solver() {
    let branches = [(0.3, 0.05), (0.2, 0.5)];
    let gsum: f64 = branches.iter().map(|b| b.0).sum();
    let mu_inf = MU0 * (1.0 - gsum);
    let eps0 = 0.3;
    let set = ParticleSet::lattice([0.0; 3], [0.04, 0.03, 0.03], 0.01, Centering::Node).unwrap();
    let mut b = body(set, viscoelastic(MU0, LAMBDA0, &branches), 1000.0);
    b.initial_deformation = Some((isochoric(eps0), [0.0; 3]));
    let boundary = Boundary {
        prescribed: vec![Prescribed {
            region: Region::All,
            velocity: [0.0; 3],
            start: 0.0,
            stop: f64::INFINITY,
        }],
        ..Default::default()
    };
    let mut s = SphSolver::new(vec![b], SphParams::default(), boundary).unwrap();
    let n = s.particle_count();
    assert_eq!(n, 80);
    let dt = 1e-3;
    let mut frame = FrameData::default();
    let mut worst: f64 = 0.0;
    let mut steps = 0usize;
    for checks in [0usize, 10, 50, 100, 250, 500, 1000, 2000] {
        while steps < checks {
            s.step(dt).unwrap();
            steps += 1;
        }
        let t = s.time();
        let over: f64 = branches
            .iter()
            .map(|&(g, tau)| 2.0 * g * MU0 * eps0 * (-t / tau).exp())
            .sum();
        let want11 = mu_inf * ((2.0 * eps0).exp() - 1.0) + over;
        let want22 = mu_inf * ((-eps0).exp() - 1.0) - 0.5 * over;
        s.frame(&mut frame);
        let mut err: f64 = 0.0;
        for sig in &frame.stress {
            err = err
                .max((sig[0] - want11).abs() / want11.abs())
                .max((sig[4] - want22).abs() / want22.abs())
                .max((sig[8] - want22).abs() / want22.abs())
                .max(sig[1].abs().max(sig[2].abs()).max(sig[5].abs()) / want11.abs());
        }
        println!(
            "t = {t:.3} s: sigma11 = {:.6} Pa (closed form {want11:.6}), worst rel. err over {n} particles {err:.2e}",
            frame.stress[0][0]
        );
        worst = worst.max(err);
    }
    // F is the affine F₀ to rounding at every particle and the update is exact for a
    // held F, so what remains is round-off (the bar is 1 %).
    assert!(worst < 1e-8, "relaxation off the closed form by {worst:e}");
}

/// A bar (x = 0 face fixed) whose x = L face is pulled at constant speed to the same
/// extension 0.2 L, in 0.05 s (one relaxation time τ) and in 1 s (20 τ): the reaction
/// force on the pulled face at the end of the ramp.
fn pulled_bar(law: Arc<dyn Material<f64>>, ramp: f64) -> (f64, Vec<u64>) {
    let l = 0.04;
    let set = ParticleSet::lattice([0.0; 3], [l, 0.01, 0.01], 0.005, Centering::Node).unwrap();
    let stretch = 0.2 * l;
    let boundary = Boundary {
        fixed: vec![Region::Box {
            min: [-1.0; 3],
            max: [0.0, 1.0, 1.0],
        }],
        prescribed: vec![Prescribed {
            region: Region::Box {
                min: [l, -1.0, -1.0],
                max: [1.0; 3],
            },
            velocity: [stretch / ramp, 0.0, 0.0],
            start: 0.0,
            stop: ramp,
        }],
        probes: vec![Probe {
            name: "pulled".into(),
            region: Region::Box {
                min: [l, -1.0, -1.0],
                max: [1.0; 3],
            },
        }],
        ..Default::default()
    };
    let params = SphParams {
        damping: 20.0,
        ..Default::default()
    };
    let mut s = SphSolver::new(vec![body(set, law, 1000.0)], params, boundary).unwrap();
    let dt = 0.5 * s.stable_dt();
    let steps = (ramp / dt).round() as usize;
    let dt = ramp / steps as f64;
    let mut probe: Vec<ProbeReading> = Vec::new();
    let mut bits = Vec::new();
    for _ in 0..steps {
        s.step(dt).unwrap();
        s.probe_readings(&mut probe);
        bits.push(probe[0].force[0].to_bits());
    }
    // The internal force on the pulled particles is the bar's pull on them (−x); the
    // hand pulls with its opposite.
    (-probe[0].force[0], bits)
}

#[test]
fn a_faster_pull_needs_a_larger_force_and_a_slow_one_nears_the_relaxed_law() {
    let (mu0, lambda0) = (1e5, 1.5e5);
    let branches = [(0.5, 0.05)];
    let law = viscoelastic(mu0, lambda0, &branches);
    let (fast, _) = pulled_bar(law.clone(), 0.05);
    let (slow, _) = pulled_bar(law, 1.0);
    // Fully relaxed: Neo-Hookean with μ∞ = (1 − g) μ₀, λ∞ = λ₀ + ⅔ g μ₀.
    let relaxed = deform_materials::registry()
        .create::<f64>(
            "neo-hookean",
            Params::new()
                .with("mu", 0.5 * mu0)
                .with("lambda", lambda0 + 2.0 / 3.0 * 0.5 * mu0),
        )
        .unwrap();
    let (eq, _) = pulled_bar(relaxed, 1.0);
    println!(
        "pull force at 20 % extension: fast (ramp = τ) {fast:.4} N, slow (ramp = 20 τ) {slow:.4} N, relaxed law {eq:.4} N"
    );
    assert!(eq > 0.0 && fast > slow && slow > eq, "{fast} {slow} {eq}");
    // The excess over the relaxed law is the branch's overstress. In the linear
    // viscoelastic limit, a pull at constant rate ε̇ over T leaves at every point an
    // overstress ∝ ε̇ τ (1 − e^{−T/τ}) (the strain field has the same shape at both speeds,
    // quasi-static), so the two excesses stand in the ratio of those factors whatever
    // the bar's geometry: (4/s · 0.05 s · (1 − e^{−1})) / (0.2/s · 0.05 s · (1 − e^{−20}))
    // = 12.64. Finite strain (20 %), inertia and the damping make it approximate.
    let (tau, ext) = (branches[0].1, 0.2);
    let factor = |ramp: f64| ext / ramp * tau * (-(-ramp / tau).exp_m1());
    let want = factor(0.05) / factor(1.0);
    let got = (fast - eq) / (slow - eq);
    println!(
        "excess over the relaxed law, fast / slow: {got:.3} (linear viscoelasticity {want:.3})"
    );
    assert!(
        (got / want - 1.0).abs() < 0.05,
        "excess ratio {got} against {want}"
    );
}

#[test]
fn the_pull_is_the_same_bits_on_one_and_two_threads() {
    let law = viscoelastic(1e5, 1.5e5, &[(0.5, 0.05)]);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| pulled_bar(law.clone(), 0.05).1)
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn an_implicit_integrator_is_refused_for_a_law_with_a_history() {
    let set = ParticleSet::lattice([0.0; 3], [0.02, 0.01, 0.01], 0.005, Centering::Node).unwrap();
    let params = SphParams {
        integrator: Integrator::BackwardEuler,
        ..Default::default()
    };
    let b = body(set, viscoelastic(MU0, LAMBDA0, &[(0.3, 0.1)]), 1000.0);
    let e = match SphSolver::new(vec![b], params, Boundary::default()) {
        Ok(_) => panic!("an implicit SPH step accepted a law with a history"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("integrator") && e.contains("explicit"), "{e}");
}
