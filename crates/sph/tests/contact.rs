//! Penalty contact (`contact = "penalty"`): a block resting on the ground carries its
//! weight through the collider, explicitly and implicitly (Newton and quasi-Newton),
//! and the collider reports that force.

mod common;

use common::*;
use deform_core::collider::{Collider, Shape};
use deform_core::solver::{Solver, Wrench};
use deform_sph::{
    Boundary, Centering, Contact, Integrator, NewtonParams, NonlinearMethod, ParticleSet,
    SphParams, SphSolver, Support,
};

/// A 0.2 × 0.1 × 0.2 m block (cell-centred at 0.05 m: 32 particles) of neo-Hookean
/// E = 1e5, ν = 0.3, ρ = 1000, 5 mm above the ground plane y = 0, under gravity, with
/// mass-proportional damping so it comes to rest.
fn block(integrator: Integrator, newton: NewtonParams) -> SphSolver {
    let set =
        ParticleSet::lattice([0.0, 0.005, 0.0], [0.2, 0.105, 0.2], 0.05, Centering::Cell).unwrap();
    SphSolver::new(
        vec![body(set, neo_hookean(1e5, 0.3), 1000.0)],
        SphParams {
            integrator,
            newton,
            contact: Contact::Penalty,
            support: Support::Spacings(2.0),
            gravity: [0.0, -9.81, 0.0],
            damping: 20.0,
            ..Default::default()
        },
        Boundary {
            colliders: vec![Collider::new_static(
                "ground",
                Shape::HalfSpace {
                    normal: [0.0, 1.0, 0.0],
                },
                [0.0; 3],
            )],
            ..Default::default()
        },
    )
    .unwrap()
}

/// At rest, the ground's force on the block is its weight (32 × 0.125 kg × 9.81 =
/// 39.24 N) within 0.5 %, no particle is below the ground by more than a millimetre,
/// and the block rests within 1 mm of where the explicit run puts it. Implicit steps
/// converge every step (the load floor of the tolerance: at rest the first residual
/// vanishes). Before session 5 the implicit steps reported no collider force at all.
#[test]
fn penalty_contact_carries_the_weight() {
    let weight = 32.0 * 1000.0 * 0.05f64.powi(3) * 9.81;
    let mut explicit = block(Integrator::SymplecticEuler, NewtonParams::default());
    let newton = NewtonParams::default();
    let quasi = NewtonParams {
        tolerance: 1e-4,
        max_iterations: 200,
        method: NonlinearMethod::QuasiNewton,
        ..Default::default()
    };
    let mut implicit = [
        ("newton", block(Integrator::BackwardEuler, newton)),
        ("quasi-newton", block(Integrator::BackwardEuler, quasi)),
    ];
    let dt = 0.5 * explicit.stable_dt();
    while explicit.time() < 1.5 {
        explicit.step(dt).unwrap();
    }
    let mut w = Vec::<Wrench>::new();
    let lowest = |s: &SphSolver| {
        s.positions()
            .iter()
            .map(|p| p.y)
            .fold(f64::INFINITY, f64::min)
    };
    let mut check = |name: &str, s: &SphSolver| {
        s.collider_wrenches(&mut w);
        let fy = w[0].force[1];
        eprintln!(
            "{name}: ground force {:?} N (weight {weight:.3} N), lowest particle at y = {:.3e} m",
            w[0].force,
            lowest(s)
        );
        assert!(
            (fy / weight - 1.0).abs() < 5e-3,
            "{name}: {fy} N against {weight} N"
        );
        assert!(lowest(s) > -1e-3, "{name}: sunk to {}", lowest(s));
    };
    check("explicit", &explicit);
    for (name, s) in implicit.iter_mut() {
        let (mut most, mut unconverged) = (0, 0);
        for _ in 0..150 {
            s.step(1e-2).unwrap();
            let st = s.stats().newton;
            most = most.max(st.iterations);
            if !st.converged {
                unconverged += 1;
                eprintln!("{name}: t = {:.2} s not converged: {st:?}", s.time());
            }
        }
        eprintln!("{name}: most iterations in a step {most}, {unconverged} steps not converged");
        assert_eq!(unconverged, 0, "{name}");
        check(name, s);
        let gap = s
            .positions()
            .iter()
            .zip(explicit.positions())
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        assert!(gap < 1e-3, "{name}: {gap} m from the explicit rest state");
    }
}
