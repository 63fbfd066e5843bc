use super::*;

fn lattice(n: usize, h: f64, origin: [f64; 3]) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                out.push([
                    origin[0] + i as f64 * h,
                    origin[1] + j as f64 * h,
                    origin[2] + k as f64 * h,
                ]);
            }
        }
    }
    out
}

fn frame(position: Vec<[f64; 3]>) -> FrameData {
    let n = position.len();
    FrameData {
        velocity: vec![[0.0; 3]; n],
        jacobian: vec![1.0; n],
        von_mises: vec![0.0; n],
        plastic_strain: vec![0.0; n],
        material_id: vec![0; n],
        position,
        ..Default::default()
    }
}

fn diag(ke: f64, psi: f64, pe: f64) -> Diagnostics {
    Diagnostics {
        kinetic_energy: ke,
        elastic_energy: psi,
        potential_energy: pe,
        min_jacobian: 1.0,
        ..Default::default()
    }
}

#[test]
fn components_of_lattices() {
    let h = 0.1;
    let a = lattice(4, h, [0.0; 3]);
    assert_eq!(connected_components(&a, 1.75 * h), 1);
    // Two cubes 3 h apart: two pieces; 1.5 h apart: one.
    let mut two = a.clone();
    two.extend(lattice(4, h, [0.3 + 3.0 * h, 0.0, 0.0]));
    assert_eq!(connected_components(&two, 1.75 * h), 2);
    let mut one = a.clone();
    one.extend(lattice(4, h, [0.3 + 1.5 * h, 0.0, 0.0]));
    assert_eq!(connected_components(&one, 1.75 * h), 1);
    // Radius below the spacing: every particle alone.
    assert_eq!(connected_components(&a, 0.5 * h), a.len());
    assert_eq!(connected_components(&[], h), 0);
    // A NaN particle is its own piece, and does not panic.
    let mut nan = a.clone();
    nan.push([f64::NAN, 0.0, 0.0]);
    assert_eq!(connected_components(&nan, 1.75 * h), 2);
}

#[test]
fn min_pair_distance_of_lattices_and_clumps() {
    let h = 0.1;
    let mut a = lattice(4, h, [-0.2, 0.0, 0.0]);
    let d = min_pair_distance(&a, 1.5 * h).expect("pairs");
    assert!((d - h).abs() < 1e-12, "{d}");
    // Nothing within half the spacing.
    assert_eq!(min_pair_distance(&a, 0.5 * h), None);
    // A clump: one particle 0.1 h from another.
    a.push([a[5][0] + 0.01, a[5][1], a[5][2]]);
    let d = min_pair_distance(&a, 1.5 * h).expect("pairs");
    assert!((d - 0.01).abs() < 1e-12, "{d}");
    // NaN particles and a bad radius are ignored, no panic.
    a.push([f64::NAN; 3]);
    assert!(min_pair_distance(&a, 1.5 * h).is_some());
    assert_eq!(min_pair_distance(&a, f64::NAN), None);
    assert_eq!(min_pair_distance(&[], h), None);
}

#[test]
fn components_negative_coordinates_and_chain() {
    // A chain along x crossing the origin (cells of negative index) is one piece.
    let chain: Vec<[f64; 3]> = (-20..20).map(|i| [i as f64 * 0.01, -0.005, 0.0]).collect();
    assert_eq!(connected_components(&chain, 0.0175), 1);
    // Cut it by moving the right half away.
    let cut: Vec<[f64; 3]> = chain
        .iter()
        .map(|x| {
            if x[0] > 0.0 {
                [x[0] + 0.05, x[1], x[2]]
            } else {
                *x
            }
        })
        .collect();
    assert_eq!(connected_components(&cut, 0.0175), 2);
}

#[test]
fn energy_blow_up_is_caught_and_conservative_runs_are_not() {
    let l = StabilityLimits::default();
    let d0 = diag(1.0, 0.5, 10.0);
    // Energy exchanged between kinetic, elastic and potential: fine.
    assert_eq!(
        check_diagnostics(&d0, &diag(0.2, 1.3, 10.0), 1.0, 0.0, &l),
        None
    );
    assert_eq!(
        check_diagnostics(&d0, &diag(3.0, 0.5, 8.0), 1.0, 0.0, &l),
        None
    );
    // Created 1.6 J > (2 − 1) × 1.5 J.
    let f = check_diagnostics(&d0, &diag(2.6, 0.5, 10.0), 1.0, 0.0, &l).unwrap();
    assert_eq!(f.kind, FailureKind::EnergyBlowUp);
    assert!(f.to_string().starts_with("energy blow-up at t = "), "{f}");
    // The same with 5 J of external work done on the body: fine.
    assert_eq!(
        check_diagnostics(&d0, &diag(6.6, 0.5, 10.0), 1.0, 5.0, &l),
        None
    );
    // Energy loss (damping) is never a blow-up.
    assert_eq!(
        check_diagnostics(&d0, &diag(0.0, 0.0, 10.0), 1.0, 0.0, &l),
        None
    );
}

#[test]
fn non_finite_and_inversion_from_diagnostics() {
    let l = StabilityLimits::default();
    let d0 = diag(1.0, 0.0, 0.0);
    let mut d = d0;
    d.momentum[1] = f64::NAN;
    assert_eq!(
        check_diagnostics(&d0, &d, 0.1, 0.0, &l).unwrap().kind,
        FailureKind::NonFinite
    );
    let mut d = d0;
    d.min_jacobian = -0.2;
    assert_eq!(
        check_diagnostics(&d0, &d, 0.1, 0.0, &l).unwrap().kind,
        FailureKind::Inversion
    );
    let allow = StabilityLimits {
        allow_inversion: true,
        ..Default::default()
    };
    assert_eq!(check_diagnostics(&d0, &d, 0.1, 0.0, &allow), None);
}

#[test]
fn history_reports_the_first_failure() {
    let l = StabilityLimits::default();
    let mut h = vec![(0.0, diag(1.0, 0.0, 0.0), 0.0)];
    for k in 1..10 {
        let ke = 1.0 * 1.5f64.powi(k);
        h.push((k as f64 * 0.1, diag(ke, 0.0, 0.0), 0.0));
    }
    // 1.5² = 2.25 > 2 at step 2.
    let f = classify_history(&h, &l).unwrap();
    assert_eq!(f.kind, FailureKind::EnergyBlowUp);
    assert!((f.time - 0.2).abs() < 1e-12);
    assert_eq!(classify_history(&h[..2], &l), None);
    assert_eq!(classify_history(&[], &l), None);
}

#[test]
fn frames_escape_fracture_inversion() {
    let h = 0.1;
    let x0 = lattice(4, h, [0.0; 3]);
    let f0 = frame(x0.clone());
    let limits = StabilityLimits {
        domain: Some(([-1.0; 3], [1.0; 3])),
        max_displacement: Some(0.5),
        rest_spacing: Some(h),
        ..Default::default()
    };
    let n0 = Some(connected_components(&x0, 1.75 * h));
    assert_eq!(check_frame(&f0, &f0, n0, 0.0, &limits), None);
    // A uniform 20 % stretch keeps the body whole.
    let stretched = frame(x0.iter().map(|x| x.map(|q| 1.2 * q)).collect());
    assert_eq!(check_frame(&f0, &stretched, n0, 1.0, &limits), None);
    // One particle flies off: escape (displacement) before fracture.
    let mut fly = x0.clone();
    fly[0] = [-0.6, 0.0, 0.0];
    let f = check_frame(&f0, &frame(fly), n0, 1.0, &limits).unwrap();
    assert_eq!(f.kind, FailureKind::ParticleEscape);
    let mut out = x0.clone();
    out[5] = [0.0, 1.5, 0.0];
    let f = check_frame(&f0, &frame(out), n0, 1.0, &limits).unwrap();
    assert_eq!(f.kind, FailureKind::ParticleEscape);
    assert!(f.detail.contains("particle 5"), "{f}");
    // The cube splits in two halves 0.3 m apart (moved less than 0.5 m): fracture.
    let split = frame(
        x0.iter()
            .map(|x| {
                if x[0] > 0.15 {
                    [x[0] + 0.3, x[1], x[2]]
                } else {
                    *x
                }
            })
            .collect(),
    );
    let f = check_frame(&f0, &split, n0, 2.0, &limits).unwrap();
    assert_eq!(f.kind, FailureKind::NumericalFracture);
    assert!(f.detail.starts_with("2 connected pieces"), "{f}");
    // Inversion per particle (and NaN det counts as inverted).
    let mut inv = f0.clone();
    inv.jacobian[3] = -1e-3;
    assert_eq!(
        check_frame(&f0, &inv, n0, 1.0, &limits).unwrap().kind,
        FailureKind::Inversion
    );
    inv.jacobian[3] = f64::NAN;
    assert_eq!(
        check_frame(&f0, &inv, n0, 1.0, &limits).unwrap().kind,
        FailureKind::Inversion
    );
    // Non-finite velocity.
    let mut nf = f0.clone();
    nf.velocity[2][0] = f64::INFINITY;
    assert_eq!(
        check_frame(&f0, &nf, n0, 1.0, &limits).unwrap().kind,
        FailureKind::NonFinite
    );
}

#[test]
fn step_errors_map_to_kinds() {
    let e = StepError::Unstable {
        dt: 1e-3,
        limit: 1e-4,
        why: "CFL".into(),
    };
    let f = classify_step_error(&e, 0.5);
    assert_eq!(f.kind, FailureKind::TimeStep);
    assert!(f.to_string().contains("exceeds the stable limit"), "{f}");
    let e = StepError::Inverted {
        particle: 3,
        material: "m".into(),
        jacobian: -0.1,
        position: [0.0; 3],
    };
    assert_eq!(classify_step_error(&e, 0.0).kind, FailureKind::Inversion);
    let e = StepError::LeftDomain {
        particle: 3,
        material: "m".into(),
        position: [0.0; 3],
    };
    assert_eq!(
        classify_step_error(&e, 0.0).kind,
        FailureKind::ParticleEscape
    );
}

#[test]
fn monitor_keeps_the_first_failure() {
    let h = 0.1;
    let x0 = lattice(3, h, [0.0; 3]);
    let mut m = RunMonitor::new(
        StabilityLimits {
            rest_spacing: Some(h),
            ..Default::default()
        },
        diag(1.0, 0.0, 0.0),
        frame(x0.clone()),
    );
    assert_eq!(m.initial_components(), Some(1));
    assert!(m.observe(0.1, &diag(0.9, 0.1, 0.0), 0.0).is_none());
    assert_eq!(
        m.observe(0.2, &diag(5.0, 0.0, 0.0), 0.0).unwrap().kind,
        FailureKind::EnergyBlowUp
    );
    // Later observations do not replace it.
    let mut d = diag(1.0, 0.0, 0.0);
    d.kinetic_energy = f64::NAN;
    assert_eq!(
        m.observe(0.3, &d, 0.0).unwrap().kind,
        FailureKind::EnergyBlowUp
    );
    assert!((m.max_energy - 5.0).abs() < 1e-12);
}
