//! Solver tests: APIC exactness, conservation, the reference oracle, thread-count
//! independence, sparse allocation, the plastic pass, step errors, colliders, probes.

mod common;
use common::lattice_box;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use deform_core::solver::{Solver, StepError};
use deform_core::{Mat3, Material, PlasticState, Vec3};
use deform_materials::elastic::fixed_corotated::FixedCorotated;
use deform_mpm::reference::ReferenceMpm;
use deform_mpm::{
    Body, Boundary, Collider, Kernel, MaterialGroup, MpmParams, MpmSolver, Probe, Shape, Transfer,
    Volume, Wall,
};

fn jelly(mu: f64, lambda: f64) -> Vec<MaterialGroup<f64>> {
    vec![MaterialGroup {
        name: "jelly".into(),
        law: Arc::new(FixedCorotated::<f64>::new(mu, lambda)),
        density: 1000.0,
    }]
}

fn cube_body(lo: [f64; 3], hi: [f64; 3], dx: f64) -> Body {
    let h = dx / 2.0;
    Body::new(0, lattice_box(lo, hi, h), Volume::Uniform(h * h * h))
}

/// Position, velocity, C, F of one particle.
type State = (Vec3<f64>, Vec3<f64>, Mat3<f64>, Mat3<f64>);

/// Per original particle id: position, velocity, C, F.
fn by_id(s: &MpmSolver<f64>) -> Vec<State> {
    let p = s.particles();
    let mut out = vec![(Vec3::zeros(), Vec3::zeros(), Mat3::zeros(), Mat3::zeros()); p.len()];
    for (k, &id) in p.ids().iter().enumerate() {
        out[id as usize] = (
            p.positions()[k],
            p.velocities()[k],
            p.affine()[k],
            p.deformation_gradients()[k],
        );
    }
    out
}

#[test]
fn apic_reproduces_an_affine_velocity_field_exactly() {
    for kernel in [Kernel::Quadratic, Kernel::Cubic] {
        let dx = 1.0 / 32.0;
        let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
        params.kernel = kernel;
        params.gravity = [0.0; 3];
        params.wall = Wall::None;
        let mut s = MpmSolver::new(
            params,
            jelly(0.0, 0.0),
            vec![cube_body([0.3; 3], [0.6; 3], dx)],
            vec![],
            vec![],
        )
        .unwrap();
        let a = Mat3::new(0.3, -0.2, 0.5, 0.1, 0.4, -0.3, -0.6, 0.2, 0.1);
        let v0 = Vec3::new(0.1, -0.2, 0.3);
        let xs: Vec<Vec3<f64>> = s.particles().positions().to_vec();
        for (k, v) in s.particles_mut().velocities_mut().iter_mut().enumerate() {
            *v = v0 + a * xs[k];
        }
        s.particles_mut()
            .affine_mut()
            .iter_mut()
            .for_each(|c| *c = a);
        let before = by_id(&s);
        let dt = 1e-3;
        s.step(dt).unwrap();
        let after = by_id(&s);
        for (b, n) in before.iter().zip(&after) {
            let want = v0 + a * b.0;
            assert!(
                (n.1 - want).norm() < 1e-13,
                "{kernel:?}: v = {} want {want}",
                n.1
            );
            assert!((n.2 - a).norm() < 1e-12, "{kernel:?}: C = {} want {a}", n.2);
            assert!((n.0 - (b.0 + want * dt)).norm() < 1e-15);
            assert!((n.3 - (Mat3::identity() + a * dt)).norm() < 1e-14);
        }
    }
}

#[test]
fn momentum_and_angular_momentum_are_conserved_without_gravity_and_walls() {
    for (kernel, transfer) in [
        (Kernel::Quadratic, Transfer::Apic),
        (Kernel::Cubic, Transfer::Apic),
    ] {
        let dx = 1.0 / 32.0;
        let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
        params.kernel = kernel;
        params.transfer = transfer;
        params.gravity = [0.0; 3];
        params.wall = Wall::None;
        let mut body = cube_body([0.35, 0.4, 0.38], [0.6, 0.55, 0.62], dx);
        body.velocity = [0.3, -0.1, 0.2];
        body.angular_velocity = [1.0, -2.0, 3.0];
        body.deformation_gradient = [[1.05, 0.02, 0.0], [0.0, 0.97, 0.03], [0.01, 0.0, 1.02]];
        let mut s = MpmSolver::new(params, jelly(2e4, 3e4), vec![body], vec![], vec![]).unwrap();
        let d0 = s.diagnostics();
        for _ in 0..100 {
            s.step(2e-4).unwrap();
        }
        let d1 = s.diagnostics();
        let pn = d0.momentum.iter().map(|x| x * x).sum::<f64>().sqrt();
        let ln = d0
            .angular_momentum
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt();
        for d in 0..3 {
            assert!(
                (d1.momentum[d] - d0.momentum[d]).abs() < 1e-12 * pn,
                "{kernel:?} p[{d}]: {} vs {}",
                d1.momentum[d],
                d0.momentum[d]
            );
            assert!(
                (d1.angular_momentum[d] - d0.angular_momentum[d]).abs() < 1e-11 * ln,
                "{kernel:?} L[{d}]: {} vs {}",
                d1.angular_momentum[d],
                d0.angular_momentum[d]
            );
        }
        // The body did deform (the test is not trivial).
        assert!(
            d1.elastic_energy > 0.0
                && (d1.elastic_energy - d0.elastic_energy).abs() > 1e-6 * d0.elastic_energy
        );
    }
}

fn oracle_case(kernel: Kernel) {
    let dx = 1.0 / 32.0;
    let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
    params.kernel = kernel;
    params.sort_every = 3;
    // Falls onto the floor band within the run (bottom at 0.1, band below 3 dx ≈ 0.094).
    let mut body = cube_body([0.3, 0.1, 0.35], [0.5, 0.3, 0.6], dx);
    body.velocity = [0.5, -2.0, 0.1];
    body.angular_velocity = [0.0, 0.0, 2.0];
    let (mu, la) = (3.8e4, 5.8e4);
    let mut s = MpmSolver::new(params, jelly(mu, la), vec![body], vec![], vec![]).unwrap();
    let init = by_id(&s);
    let mut r = ReferenceMpm {
        origin: Vec3::zeros(),
        dx,
        n: 32,
        cubic: kernel == Kernel::Cubic,
        gravity: Vec3::new(0.0, -9.81, 0.0),
        wall: 3,
        x: init.iter().map(|p| p.0).collect(),
        v: init.iter().map(|p| p.1).collect(),
        c: init.iter().map(|p| p.2).collect(),
        f: init.iter().map(|p| p.3).collect(),
        m: s.particles().masses().to_vec(),
        vol: s.particles().rest_volumes().to_vec(),
        law: Arc::new(FixedCorotated::<f64>::new(mu, la)),
    };
    let dt = 2e-4;
    let mut touched = false;
    for _ in 0..60 {
        s.step(dt).unwrap();
        r.step(dt);
        touched |= s.wall_wrench().force[1] > 0.0;
    }
    assert!(
        touched,
        "the cube must reach the floor during the comparison"
    );
    let got = by_id(&s);
    for (k, g) in got.iter().enumerate() {
        assert!(
            (g.0 - r.x[k]).norm() < 1e-12,
            "{kernel:?} x[{k}]: {} vs {}",
            g.0,
            r.x[k]
        );
        assert!(
            (g.1 - r.v[k]).norm() < 1e-9,
            "{kernel:?} v[{k}]: {} vs {}",
            g.1,
            r.v[k]
        );
        assert!((g.3 - r.f[k]).norm() < 1e-10, "{kernel:?} F[{k}]");
    }
}

#[test]
fn optimised_solver_matches_the_reference_oracle_quadratic() {
    oracle_case(Kernel::Quadratic);
}

#[test]
fn optimised_solver_matches_the_reference_oracle_cubic() {
    oracle_case(Kernel::Cubic);
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    let run = |threads: usize, transfer: Transfer| {
        let dx = 1.0 / 48.0;
        let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
        params.threads = Some(threads);
        params.transfer = transfer;
        params.sort_every = 4;
        let mut body = cube_body([0.2, 0.05, 0.3], [0.55, 0.35, 0.6], dx);
        body.velocity = [0.5, -2.0, 0.0];
        body.angular_velocity = [1.0, 0.0, 2.0];
        let floor = Collider::new_static("ball", Shape::Sphere { radius: 0.1 }, [0.4, 0.0, 0.45])
            .with_boundary(Boundary::Separate, 0.3);
        let mut s =
            MpmSolver::new(params, jelly(3.8e4, 5.8e4), vec![body], vec![floor], vec![]).unwrap();
        for _ in 0..40 {
            s.step(2e-4).unwrap();
        }
        let mut w = Vec::new();
        s.collider_wrenches(&mut w);
        let bits: Vec<u64> = s
            .particles()
            .positions()
            .iter()
            .flat_map(|x| x.iter().copied())
            .chain(
                s.particles()
                    .deformation_gradients()
                    .iter()
                    .flat_map(|f| f.iter().copied()),
            )
            .chain(w.iter().flat_map(|w| w.force.into_iter().chain(w.torque)))
            .map(f64::to_bits)
            .collect();
        (bits, s.diagnostics())
    };
    for transfer in [Transfer::Apic, Transfer::PicFlip] {
        let (a, da) = run(1, transfer);
        let (b, db) = run(2, transfer);
        assert_eq!(a.len(), b.len());
        assert!(a == b, "{transfer:?}: 1 and 2 threads differ");
        assert_eq!(da, db);
    }
}

#[test]
fn sparse_grid_follows_the_object_not_the_domain() {
    let dx = 0.01;
    let blocks = |hi: f64| {
        let mut params = MpmParams::new([0.0; 3], [hi; 3], dx);
        params.gravity = [0.0; 3];
        let mut s = MpmSolver::new(
            params,
            jelly(1e4, 1e4),
            vec![cube_body([0.05; 3], [0.15; 3], dx)],
            vec![],
            vec![],
        )
        .unwrap();
        s.step(1e-4).unwrap();
        s.block_count()
    };
    let small = blocks(0.2);
    let huge = blocks(10.0);
    assert_eq!(small, huge);
    // 10 cm cube at 1 cm spacing: a handful of 4³-node blocks, not (1000/4)³.
    assert!(small < 200, "{small} blocks");
}

/// Fixed corotated with counters on the plastic entry points.
struct Counting {
    inner: FixedCorotated<f64>,
    plastic: bool,
    calls: AtomicUsize,
}

impl Material<f64> for Counting {
    fn energy_density(&self, f: &Mat3<f64>) -> f64 {
        self.inner.energy_density(f)
    }
    fn first_piola(&self, f: &Mat3<f64>) -> Mat3<f64> {
        self.inner.first_piola(f)
    }
    fn first_piola_differential(&self, f: &Mat3<f64>, df: &Mat3<f64>) -> Mat3<f64> {
        self.inner.first_piola_differential(f, df)
    }
    fn p_wave_modulus(&self) -> f64 {
        self.inner.p_wave_modulus()
    }
    fn invertible(&self) -> bool {
        true
    }
    fn has_plasticity(&self) -> bool {
        self.plastic
    }
    fn plastic_return_batch(
        &self,
        fe: &mut [Mat3<f64>],
        _state: &mut [PlasticState<f64>],
    ) -> usize {
        self.calls.fetch_add(fe.len(), Ordering::Relaxed);
        0
    }
}

#[test]
fn plastic_pass_runs_only_for_plastic_materials() {
    let law = |plastic| {
        Arc::new(Counting {
            inner: FixedCorotated::new(1e4, 1e4),
            plastic,
            calls: AtomicUsize::new(0),
        })
    };
    let (elastic, plastic) = (law(false), law(true));
    let dx = 1.0 / 32.0;
    let materials = vec![
        MaterialGroup {
            name: "elastic".into(),
            law: elastic.clone(),
            density: 1000.0,
        },
        MaterialGroup {
            name: "plastic".into(),
            law: plastic.clone(),
            density: 1000.0,
        },
    ];
    let a = cube_body([0.2; 3], [0.3; 3], dx);
    let mut b = cube_body([0.5; 3], [0.6; 3], dx);
    b.material = 1;
    let nb = b.positions.len();
    let mut s = MpmSolver::new(
        MpmParams::new([0.0; 3], [1.0; 3], dx),
        materials.clone(),
        vec![a.clone()],
        vec![],
        vec![],
    )
    .unwrap();
    s.step(1e-4).unwrap();
    assert_eq!(elastic.calls.load(Ordering::Relaxed), 0);
    assert!(
        s.particles().plastic_states().is_empty(),
        "no plastic state stored for elastic scenes"
    );
    let mut s = MpmSolver::new(
        MpmParams::new([0.0; 3], [1.0; 3], dx),
        materials,
        vec![a, b],
        vec![],
        vec![],
    )
    .unwrap();
    s.step(1e-4).unwrap();
    s.step(1e-4).unwrap();
    assert_eq!(elastic.calls.load(Ordering::Relaxed), 0);
    assert_eq!(plastic.calls.load(Ordering::Relaxed), 2 * nb);
}

/// A law that cannot handle inversion.
struct NotInvertible(FixedCorotated<f64>);

impl Material<f64> for NotInvertible {
    fn energy_density(&self, f: &Mat3<f64>) -> f64 {
        self.0.energy_density(f)
    }
    fn first_piola(&self, f: &Mat3<f64>) -> Mat3<f64> {
        self.0.first_piola(f)
    }
    fn first_piola_differential(&self, f: &Mat3<f64>, df: &Mat3<f64>) -> Mat3<f64> {
        self.0.first_piola_differential(f, df)
    }
    fn p_wave_modulus(&self) -> f64 {
        self.0.p_wave_modulus()
    }
}

#[test]
fn bad_states_give_the_right_step_error() {
    let dx = 1.0 / 32.0;
    let base = || MpmParams::new([0.0; 3], [1.0; 3], dx);
    // NaN velocity.
    let mut s = MpmSolver::new(
        base(),
        jelly(1e4, 1e4),
        vec![cube_body([0.4; 3], [0.5; 3], dx)],
        vec![],
        vec![],
    )
    .unwrap();
    s.particles_mut().velocities_mut()[7].x = f64::NAN;
    let id = s.particles().ids()[7] as usize;
    match s.step(1e-4) {
        Err(StepError::NonFinite { material, .. }) => assert_eq!(material, "jelly"),
        other => panic!("expected NonFinite, got {other:?} (particle {id})"),
    }
    // Inversion with a non-invertible law.
    let materials = vec![MaterialGroup {
        name: "rubber".into(),
        law: Arc::new(NotInvertible(FixedCorotated::new(1e4, 1e4))),
        density: 1000.0,
    }];
    let mut body = cube_body([0.4; 3], [0.5; 3], dx);
    body.deformation_gradient = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -0.5]];
    let mut s = MpmSolver::new(base(), materials, vec![body], vec![], vec![]).unwrap();
    match s.step(1e-4) {
        Err(StepError::Inverted {
            material, jacobian, ..
        }) => {
            assert_eq!(material, "rubber");
            assert!(jacobian < 0.0);
        }
        other => panic!("expected Inverted, got {other:?}"),
    }
    // Leaving the domain without walls.
    let mut p = base();
    p.wall = Wall::None;
    p.gravity = [0.0; 3];
    let body = cube_body([0.9, 0.5, 0.5], [0.98, 0.6, 0.6], dx).with_velocity([20.0, 0.0, 0.0]);
    let mut s = MpmSolver::new(p, jelly(1e2, 1e2), vec![body], vec![], vec![]).unwrap();
    let mut err = None;
    for _ in 0..200 {
        if let Err(e) = s.step(2e-4) {
            err = Some(e);
            break;
        }
    }
    match err {
        Some(StepError::LeftDomain { position, .. }) => assert!(position[0] > 1.0),
        other => panic!("expected LeftDomain, got {other:?}"),
    }
    // A time step above the CFL limit.
    let mut s = MpmSolver::new(
        base(),
        jelly(1e4, 1e4),
        vec![cube_body([0.4; 3], [0.5; 3], dx)],
        vec![],
        vec![],
    )
    .unwrap();
    assert!(matches!(s.step(1.0), Err(StepError::Unstable { .. })));
}

#[test]
fn a_body_resting_on_a_sticky_collider_weighs_m_g() {
    let dx = 1.0 / 32.0;
    let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
    params.wall = Wall::None;
    let ground = Collider::new_static(
        "ground",
        Shape::HalfSpace {
            normal: [0.0, 1.0, 0.0],
        },
        [0.0, 0.2, 0.0],
    );
    let body = cube_body([0.4, 0.2, 0.4], [0.6, 0.3, 0.6], dx);
    let probe = Probe {
        name: "all".into(),
        min: [0.0; 3],
        max: [1.0; 3],
    };
    let mut s = MpmSolver::new(
        params,
        jelly(4e4, 4e4),
        vec![body],
        vec![ground],
        vec![probe],
    )
    .unwrap();
    let mass: f64 = s.particles().masses().iter().sum();
    let (mut sum, mut n) = (0.0, 0);
    let mut w = Vec::new();
    let steps = 1500;
    for k in 0..steps {
        s.step(2e-4).unwrap();
        if k >= steps / 2 {
            s.collider_wrenches(&mut w);
            sum += w[0].force[1];
            n += 1;
        }
    }
    let mean = sum / n as f64;
    let weight = mass * 9.81;
    assert!(
        (mean - weight).abs() < 0.05 * weight,
        "ground force {mean} N vs weight {weight} N"
    );
    let mut r = Vec::new();
    s.probe_readings(&mut r);
    let d = s.diagnostics();
    assert_eq!(s.probe_sizes(), vec![s.particle_count()]);
    assert!((r[0].position[1] - d.center_of_mass[1]).abs() < 1e-12);
    // Total force on all particles = gravity + ground reaction, to round-off.
    s.collider_wrenches(&mut w);
    assert!(
        (r[0].force[1] - (w[0].force[1] - weight)).abs() < 1e-6 * weight,
        "{} vs {}",
        r[0].force[1],
        w[0].force[1] - weight
    );
}

#[test]
fn volumes_from_grid_density_recover_the_lattice_volume() {
    let dx = 1.0 / 32.0;
    let h = dx / 2.0;
    let mut body = cube_body([0.3; 3], [0.6; 3], dx);
    body.volume = Volume::FromGridDensity;
    let s = MpmSolver::new(
        MpmParams::new([0.0; 3], [1.0; 3], dx),
        jelly(1e4, 1e4),
        vec![body],
        vec![],
        vec![],
    )
    .unwrap();
    let p = s.particles();
    let mut interior = 0;
    for (x, v) in p.positions().iter().zip(p.rest_volumes()) {
        if x.iter().all(|&c| c > 0.3 + 3.0 * dx && c < 0.6 - 3.0 * dx) {
            interior += 1;
            assert!(
                (v / (h * h * h) - 1.0).abs() < 1e-12,
                "V = {v}, h³ = {}",
                h * h * h
            );
        } else {
            // Near the surface the number density is lower: larger volumes.
            assert!(*v >= h * h * h * (1.0 - 1e-12));
        }
    }
    assert!(interior >= 343, "{interior} interior particles");
    assert!((p.masses()[0] - 1000.0 * p.rest_volumes()[0]).abs() < 1e-15);
}
