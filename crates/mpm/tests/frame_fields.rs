//! The per-particle fields of an output frame: the Cauchy stress and F of a
//! homogeneous state against the closed form, and the particle id through the
//! solver's block re-ordering.

mod common;
use common::lattice_box;
use std::sync::Arc;

use deform_core::solver::{FrameData, Solver};
use deform_materials::elastic::neo_hookean::NeoHookean;
use deform_mpm::{Body, MaterialGroup, MpmParams, MpmSolver, Volume, Wall};

const MU: f64 = 3.0e4;
const LAMBDA: f64 = 5.0e4;

fn solver(f: [[f64; 3]; 3], velocity: [f64; 3], sort_every: usize) -> MpmSolver<f64> {
    let dx = 1.0 / 32.0;
    let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
    params.gravity = [0.0; 3];
    params.wall = Wall::None;
    params.sort_every = sort_every;
    let h = dx / 2.0;
    let positions = lattice_box([0.3, 0.35, 0.4], [0.55, 0.5, 0.6], h);
    let mut body = Body::new(0, positions, Volume::Uniform(h * h * h)).with_velocity(velocity);
    body.deformation_gradient = f;
    let law = MaterialGroup {
        name: "rubber".into(),
        law: Arc::new(NeoHookean::<f64>::new(MU, LAMBDA)),
        density: 1000.0,
    };
    MpmSolver::new(params, vec![law], vec![body], vec![], vec![]).unwrap()
}

/// σ = (μ (F Fᵀ − I) + λ ln J I) / J of the ln-J neo-Hookean law, for diagonal F.
fn neo_hookean_cauchy(stretch: [f64; 3]) -> [f64; 9] {
    let j: f64 = stretch.iter().product();
    let mut s = [0.0; 9];
    for d in 0..3 {
        s[4 * d] = (MU * (stretch[d] * stretch[d] - 1.0) + LAMBDA * j.ln()) / j;
    }
    s
}

fn diag(a: [f64; 3]) -> [[f64; 3]; 3] {
    [[a[0], 0.0, 0.0], [0.0, a[1], 0.0], [0.0, 0.0, a[2]]]
}

#[test]
fn frames_carry_the_cauchy_stress_and_f_of_a_homogeneous_state() {
    // At rest, F = I: no stress at all.
    let s = solver(diag([1.0; 3]), [0.0; 3], 8);
    let mut frame = FrameData::default();
    s.frame(&mut frame);
    let n = s.particle_count();
    assert_eq!(
        (frame.stress.len(), frame.deformation_gradient.len()),
        (n, n)
    );
    for k in 0..n {
        assert_eq!(frame.stress[k], [0.0; 9]);
        assert_eq!(
            frame.deformation_gradient[k],
            [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        );
    }
    // A homogeneous stretch diag(1.2, 0.9, 1.05): the closed form, everywhere.
    let stretch = [1.2, 0.9, 1.05];
    let s = solver(diag(stretch), [0.0; 3], 8);
    s.frame(&mut frame);
    let want = neo_hookean_cauchy(stretch);
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for k in 0..n {
        for c in 0..9 {
            assert!(
                (frame.stress[k][c] - want[c]).abs() <= 1e-12 * scale,
                "particle {k} σ[{c}] = {} want {}",
                frame.stress[k][c],
                want[c]
            );
        }
        assert_eq!(
            frame.deformation_gradient[k],
            [1.2, 0.0, 0.0, 0.0, 0.9, 0.0, 0.0, 0.0, 1.05]
        );
        // The von Mises column is the same stress's equivalent.
        let [a, b, c] = [want[0], want[4], want[8]];
        let vm = (0.5 * ((a - b).powi(2) + (b - c).powi(2) + (c - a).powi(2))).sqrt();
        assert!((frame.von_mises[k] - vm).abs() <= 1e-12 * scale);
    }
}

#[test]
fn the_particle_id_follows_each_particle_through_the_block_sort() {
    // A body in free flight (no gravity, no walls): every particle moves by v t, so a
    // particle is recognised by where it started.
    let v = [0.5, -0.3, 0.2];
    let mut s = solver(diag([1.0; 3]), v, 1);
    let mut frame = FrameData::default();
    s.frame(&mut frame);
    let start = frame.position.clone();
    let n = start.len();
    assert_eq!(frame.id, (0..n as u32).collect::<Vec<_>>());
    let dt = 1e-3;
    for _ in 0..20 {
        s.step(dt).unwrap();
    }
    // The solver now stores its particles in block order, not in sampling order.
    let ids = s.particles().ids();
    let moved = ids
        .iter()
        .enumerate()
        .filter(|&(k, &id)| id as usize != k)
        .count();
    assert!(
        moved > n / 10,
        "only {moved} of {n} particles were re-ordered"
    );
    s.frame(&mut frame);
    let t = s.time();
    for k in 0..n {
        assert_eq!(frame.id[k], k as u32);
        for d in 0..3 {
            let want = start[k][d] + v[d] * t;
            assert!(
                (frame.position[k][d] - want).abs() < 1e-12,
                "particle {k}: x[{d}] = {} want {want}",
                frame.position[k][d]
            );
        }
    }
}
