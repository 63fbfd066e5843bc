//! The end-of-step pass of τ and Ψ (`energy.rs`): reading the diagnostics after every
//! step changes no bit of the state or of the diagnostics, with a fused law (plastic
//! fixed-corotated) beside a law without the fused evaluation, re-ordering every few
//! steps, and a state changed from outside between steps.

use std::sync::Arc;

use deform_core::solver::{Diagnostics, Solver};
use deform_materials::elastic::fixed_corotated::FixedCorotated;
use deform_materials::elastic::neo_hookean::NeoHookean;
use deform_materials::plastic::von_mises::VonMises;
use deform_materials::plastic::Elastoplastic;
use deform_mpm::{Body, Boundary, Collider, MaterialGroup, MpmParams, MpmSolver, Shape, Volume};

fn block(lo: [f64; 3], n: usize, h: f64, material: usize) -> Body {
    let mut x = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                x.push([
                    lo[0] + h * (i as f64 + 0.5),
                    lo[1] + h * (j as f64 + 0.5),
                    lo[2] + h * (k as f64 + 0.5),
                ]);
            }
        }
    }
    Body::new(material, x, Volume::Uniform(h * h * h))
}

fn solver(threads: usize, plastic: bool) -> MpmSolver<f64> {
    let dx = 1.0 / 32.0;
    let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
    params.threads = Some(threads);
    params.sort_every = 3;
    params.gravity = [0.0, -9.81, 0.0];
    let (mu, lambda) = (1.0e4, 4.0e4);
    let dough = Elastoplastic {
        elastic: FixedCorotated::<f64>::new(mu, lambda),
        plastic: VonMises {
            mu,
            yield_stress: 300.0,
            hardening: 1.0e3,
        },
        density: 1000.0,
    };
    let first: Arc<dyn deform_core::Material<f64>> = if plastic {
        Arc::new(dough)
    } else {
        Arc::new(FixedCorotated::<f64>::new(mu, lambda))
    };
    let materials = vec![
        MaterialGroup {
            name: "dough".into(),
            law: first,
            density: 1000.0,
        },
        MaterialGroup {
            name: "rubber".into(),
            law: Arc::new(NeoHookean::<f64>::new(mu, lambda)),
            density: 1000.0,
        },
    ];
    let h = dx / 2.0;
    let mut a = block([0.3, 0.12, 0.3], 12, h, 0);
    a.velocity = [0.0, -1.5, 0.0];
    let b = block([0.55, 0.2, 0.3], 8, h, 1);
    let floor = Collider::new_static(
        "floor",
        Shape::Box {
            half_extents: [0.5, 0.05, 0.5],
        },
        [0.5, 0.05, 0.5],
    )
    .with_boundary(Boundary::Separate, 0.5);
    MpmSolver::new(params, materials, vec![a, b], vec![floor], vec![]).unwrap()
}

fn bits(s: &MpmSolver<f64>) -> Vec<u64> {
    let p = s.particles();
    let mut w = Vec::new();
    s.collider_wrenches(&mut w);
    p.positions()
        .iter()
        .flat_map(|x| x.iter().copied())
        .chain(
            p.deformation_gradients()
                .iter()
                .flat_map(|f| f.iter().copied()),
        )
        .chain(p.velocities().iter().flat_map(|v| v.iter().copied()))
        .chain(w.iter().flat_map(|w| w.force.into_iter().chain(w.torque)))
        .map(f64::to_bits)
        .collect()
}

fn diag_bits(d: &Diagnostics) -> Vec<u64> {
    [
        d.kinetic_energy,
        d.elastic_energy,
        d.potential_energy,
        d.min_jacobian,
    ]
    .into_iter()
    .chain(d.momentum)
    .chain(d.center_of_mass)
    .map(f64::to_bits)
    .collect()
}

/// Steps 40 times (`plastic`: the first block is von Mises dough, else elastic); with `read`, reads the diagnostics after every step; with `poke`,
/// scales F of every 7th particle by 1.001 (through `particles_mut`) after step 10.
/// Returns the state's bits and the diagnostics' bits at the end.
fn run(threads: usize, read: bool, poke: bool, plastic: bool) -> (Vec<u64>, Vec<u64>, f64) {
    let mut s = solver(threads, plastic);
    let mut energy = 0.0;
    for k in 0..40 {
        s.step(2e-4).unwrap();
        if read {
            energy = s.diagnostics().elastic_energy;
        }
        if poke && k == 10 {
            for (i, f) in s
                .particles_mut()
                .deformation_gradients_mut()
                .iter_mut()
                .enumerate()
            {
                if i % 7 == 0 {
                    *f *= 1.001;
                }
            }
        }
    }
    let d = s.diagnostics();
    (bits(&s), diag_bits(&d), energy)
}

#[test]
fn reading_the_diagnostics_every_step_changes_no_bit() {
    // With a plastic law (the pass runs in the plastic pass's chunks) and without one
    // (the pass runs on its own).
    for plastic in [true, false] {
        same_bits(plastic);
    }
}

fn same_bits(plastic: bool) {
    let (plain, plain_d, _) = run(2, false, false, plastic);
    let (read, read_d, e) = run(2, true, false, plastic);
    assert!(e > 0.0, "the blocks should be strained ({e})");
    assert!(
        plain == read,
        "the state differs when the diagnostics are read"
    );
    assert_eq!(plain_d, read_d, "the diagnostics differ");
    let (one, one_d, _) = run(1, true, false, plastic);
    assert!(one == read, "1 and 2 threads differ");
    assert_eq!(one_d, read_d);
}

#[test]
fn a_state_changed_from_outside_is_not_read_from_the_pass() {
    let plastic = true;
    let (plain, plain_d, _) = run(2, false, true, plastic);
    let (read, read_d, _) = run(2, true, true, plastic);
    assert!(
        plain == read,
        "the state differs when the diagnostics are read"
    );
    assert_eq!(plain_d, read_d);
    // And the poke did change the run.
    let (unpoked, _, _) = run(2, true, false, plastic);
    assert!(unpoked != read);
}
