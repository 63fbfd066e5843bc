//! Fixed–free bar released from a uniform pre-strain ε₀ = 0.2 % with ν = 0
//! (`docs/reference-cases.md`): the free end oscillates as a triangle wave of period
//! 4L/c, c = sqrt(E/ρ). The fixed end is a sticky half-space collider at the bar's
//! root; the period is read from the free end's mid-level crossings. At 32 cells along
//! L the period comes out +2.3 % long (the clamp acts about 0.7 dx behind the root
//! plane); at 64 cells (used here) +1.4 %.

use std::sync::Arc;

use deform_core::solver::Solver;
use deform_materials::elastic::fixed_corotated::FixedCorotated;
use deform_mpm::{Body, Collider, MaterialGroup, MpmParams, MpmSolver, Shape, Volume, Wall};

fn measured_period(cells: usize) -> (f64, f64) {
    let l = 1.0;
    let dx = l / cells as f64;
    let h = dx / 2.0;
    let (e, rho, eps0) = (1e4, 1.0, 0.002);
    let x0 = 0.25;
    let mut params = MpmParams::new([0.0; 3], [1.5, 0.25, 0.25], dx);
    params.gravity = [0.0; 3];
    params.wall = Wall::None;
    let law = Arc::new(FixedCorotated::<f64>::new(e / 2.0, 0.0)); // ν = 0: μ = E/2, λ = 0
    let materials = vec![MaterialGroup {
        name: "bar".into(),
        law,
        density: rho,
    }];
    // 2 × 2 cells of cross-section, 2 particles per cell per axis.
    let mut positions = Vec::new();
    let nx = (l / h).round() as usize;
    for i in 0..nx {
        for j in 0..4 {
            for k in 0..4 {
                let xr = (i as f64 + 0.5) * h;
                positions.push([
                    x0 + xr * (1.0 + eps0),
                    0.1 + (j as f64 + 0.5) * h,
                    0.1 + (k as f64 + 0.5) * h,
                ]);
            }
        }
    }
    let mut body = Body::new(0, positions, Volume::Uniform(h * h * h));
    body.deformation_gradient = [[1.0 + eps0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let wall = Collider::new_static(
        "root",
        Shape::HalfSpace {
            normal: [1.0, 0.0, 0.0],
        },
        [x0, 0.0, 0.0],
    );
    let mut s = MpmSolver::new(params, materials, vec![body], vec![wall], vec![]).unwrap();
    let c = (e / rho).sqrt();
    let period = 4.0 * l / c;
    let dt = 0.2 * dx / c;
    // Free-end particles: the last layer.
    let tip_ids: Vec<usize> = (0..s.particle_count())
        .filter(|&i| i / 16 == nx - 1)
        .collect();
    let tip = |s: &MpmSolver<f64>| {
        let p = s.particles();
        let mut sum = 0.0;
        for (k, &id) in p.ids().iter().enumerate() {
            if tip_ids.contains(&(id as usize)) {
                sum += p.positions()[k].x;
            }
        }
        sum / tip_ids.len() as f64
    };
    let mut series = vec![(0.0, tip(&s))];
    while s.time() < 1.05 * period {
        s.step(dt).unwrap();
        series.push((s.time(), tip(&s)));
    }
    let max = series.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    let min = series.iter().map(|p| p.1).fold(f64::MAX, f64::min);
    let mid = 0.5 * (max + min);
    let crossings: Vec<f64> = series
        .windows(2)
        .filter(|w| (w[0].1 - mid) * (w[1].1 - mid) < 0.0)
        .map(|w| w[0].0 + (mid - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
        .collect();
    assert!(crossings.len() >= 2, "crossings {crossings:?}");
    let measured = 2.0 * (crossings[1] - crossings[0]);
    // amplitude check: ε₀ L
    let amp = 0.5 * (max - min);
    assert!(
        (amp - eps0 * l).abs() < 0.1 * eps0 * l,
        "amplitude {amp} vs {}",
        eps0 * l
    );
    (measured, period)
}

#[test]
fn fixed_free_bar_oscillates_at_c_over_4l() {
    let (measured, exact) = measured_period(64);
    let err = measured / exact - 1.0;
    eprintln!(
        "bar, 64 cells along L: period {measured:.6} s vs 4L/c = {exact} s ({:+.2} %)",
        100.0 * err
    );
    assert!(
        err.abs() < 0.02,
        "period {measured} s vs 4L/c = {exact} s ({:+.2} %)",
        100.0 * err
    );
}
