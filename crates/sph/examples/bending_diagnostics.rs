//! Diagnostic: impose the exact pure-bending field of a ν = 0 beam (u_x = −κ x y',
//! u_y = κ x²/2) on a free lattice beam and compare the discrete energies with
//! ½ E I κ² L, and F_xx of the top layer with the exact −κ y'.
use deform_core::material::Params;
use deform_sph::corrected_gradient::GradientOrder;
use deform_sph::*;

fn main() {
    let (l, h, e) = (1.0, 0.1, 1e8);
    let kappa = 1e-4;
    let mat = deform_materials::registry()
        .create::<f64>(
            "neo-hookean",
            Params::new()
                .with("youngs_modulus", e)
                .with("poisson_ratio", 0.0),
        )
        .unwrap();
    let configs = [
        (Centering::Cell, GradientOrder::Linear, 2.0, false),
        (Centering::Node, GradientOrder::Linear, 2.0, false),
        (Centering::Cell, GradientOrder::Quadratic, 2.0, false),
        (Centering::Cell, GradientOrder::Quadratic, 2.5, false),
        (Centering::Cell, GradientOrder::Quadratic, 2.5, true),
        (Centering::Node, GradientOrder::Quadratic, 2.5, true),
        (Centering::Cell, GradientOrder::Linear, 2.0, true),
    ];
    for (centering, order, support, corrected) in configs {
        println!("--- {centering:?} {order:?} support {support} corrected quadrature {corrected}");
        for n in [2usize, 3, 4, 5, 6, 8] {
            for alpha in [0.0, 0.1] {
                let dx = h / n as f64;
                let set = if corrected {
                    ParticleSet::lattice_corrected([0.0; 3], [l, h, h], [dx; 3], centering)
                } else {
                    ParticleSet::lattice([0.0; 3], [l, h, h], dx, centering)
                }
                .unwrap();
                let s = SphSolver::new(
                    vec![BodySpec {
                        particles: set,
                        material: mat.clone(),
                        material_name: "m".into(),
                        material_id: 0,
                        density: 1000.0,
                        velocity: [0.0; 3],
                        angular_velocity: None,
                        initial_deformation: None,
                    }],
                    SphParams {
                        hourglass: alpha,
                        gradient: order,
                        support: Support::Spacings(support),
                        ..Default::default()
                    },
                    Boundary::default(),
                );
                let mut s = match s {
                    Ok(s) => s,
                    Err(err) => {
                        println!("{centering:?} n {n}: {err}");
                        continue;
                    }
                };
                let x0 = s.rest_positions().to_vec();
                let yc = 0.5 * h;
                let x: Vec<_> = x0
                    .iter()
                    .map(|p| {
                        let yp = p.y - yc;
                        nalgebra::Vector3::new(
                            p.x - kappa * p.x * yp,
                            p.y + 0.5 * kappa * p.x * p.x,
                            p.z,
                        )
                    })
                    .collect();
                s.set_positions(&x).unwrap();
                let (el, hg) = s.energies();
                let exact = 0.5 * e * h.powi(4) / 12.0 * kappa * kappa * l;
                // F_xx error on the top layer, mid-span.
                let f = s.deformation_gradients();
                let ymax = x0.iter().map(|p| p.y).fold(f64::MIN, f64::max);
                let mut worst: f64 = 0.0;
                for (i, p) in x0.iter().enumerate() {
                    if (p.y - ymax).abs() < 1e-9 && p.x > 0.3 && p.x < 0.7 {
                        let ex = -kappa * (p.y - yc);
                        worst = worst.max(((f[i][(0, 0)] - 1.0) / ex - 1.0).abs());
                    }
                }
                // Quadrature of ∫ y'² dV by the volumes alone.
                let q: f64 = x0
                    .iter()
                    .zip(s.quadrature_weights())
                    .map(|(p, v)| v * (p.y - yc).powi(2))
                    .sum::<f64>()
                    / (h.powi(4) / 12.0 * l);
                println!(
                    "{centering:?} n {n} α {alpha}: E_el/exact {:.4}, E_hg/exact {:.4}, top-layer F_xx rel err {:.3}, Σ w y'²/I L {:.4}",
                    el / exact,
                    hg / exact,
                    worst,
                    q
                );
            }
        }
    }
}
