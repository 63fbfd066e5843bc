//! An Abaqus UMAT with state variables in the MPM solver (`docs/plugins.md`,
//! `deform_core::material::history`): the Fortran von Mises UMAT of `plugins/native`
//! gives the same particles, energies and equivalent plastic strains as the built-in
//! `fixed-corotated` + `plasticity = "von-mises"` to round-off, its state variables
//! move with the particles through the re-sorts, and a checkpoint taken mid-run
//! continues bit-identically.

use std::path::Path;
use std::sync::Arc;

use deform_core::material::{MaterialRegistry, Params};
use deform_core::solver::Solver;
use deform_core::Material;
use deform_mpm::{Body, MaterialGroup, MpmParams, MpmSolver, Volume};

/// μ, λ, σ_y, H (Pa).
const VM: [f64; 4] = [1.0e4, 3.0e4, 1.0e3, 2.0e3];

fn umat_path() -> Option<&'static Path> {
    let lib = deform_native_plugins::umat_von_mises();
    if lib.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "the von Mises UMAT was not built: gfortran is missing on a CI machine (.ci/run installs it)"
        );
        eprintln!("skipped: no gfortran at build time");
    }
    lib
}

fn umat_law(path: &Path) -> Arc<dyn Material<f64>> {
    let mut r = MaterialRegistry::new();
    let name = deform_scene::plugin::umat::load_umat(&mut r, path).unwrap();
    let mut p = Params::new()
        .with("nstatv", 10.0)
        .with("plastic_strain_statev", 10.0);
    for (k, v) in VM.iter().enumerate() {
        p.insert(&deform_scene::plugin::umat::prop_key(k + 1), *v);
    }
    r.create::<f64>(&name, p).unwrap()
}

fn builtin_law(plastic: bool) -> Arc<dyn Material<f64>> {
    let mut p = Params::new().with("mu", VM[0]).with("lambda", VM[1]);
    if plastic {
        p = p
            .with("plasticity", "von-mises")
            .with("yield_stress", VM[2])
            .with("hardening", VM[3]);
    }
    deform_materials::registry()
        .create::<f64>("fixed-corotated", p)
        .unwrap()
}

const DT: f64 = 5e-4;

/// A spinning cube of the law under test thrown at the floor at 2 m/s beside an elastic
/// cube (a second material without a history), 1/32 m grid, 2 particles per cell.
fn solver(law: Arc<dyn Material<f64>>) -> MpmSolver<f64> {
    let dx = 1.0 / 32.0;
    let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
    params.threads = Some(2);
    let h = dx / 2.0;
    let cube = |x0: [f64; 3], n: usize| -> Vec<[f64; 3]> {
        (0..n * n * n)
            .map(|i| {
                [
                    x0[0] + h * (i % n) as f64,
                    x0[1] + h * (i / n % n) as f64,
                    x0[2] + h * (i / (n * n)) as f64,
                ]
            })
            .collect()
    };
    let mut plastic = Body::new(0, cube([0.3, 0.13, 0.4], 10), Volume::Uniform(h * h * h));
    plastic.velocity = [0.3, -2.0, 0.0];
    plastic.angular_velocity = [0.0, 0.0, 3.0];
    let elastic = Body::new(1, cube([0.65, 0.2, 0.4], 6), Volume::Uniform(h * h * h));
    let materials = vec![
        MaterialGroup {
            name: "clay".into(),
            law,
            density: 1000.0,
        },
        MaterialGroup {
            name: "jelly".into(),
            law: builtin_law(false),
            density: 1000.0,
        },
    ];
    MpmSolver::new(params, materials, vec![plastic, elastic], vec![], vec![]).unwrap()
}

/// α of every particle, by id: the built-in's plastic state, or STATEV(10) of the UMAT.
fn alphas(s: &MpmSolver<f64>) -> Vec<f64> {
    let pa = s.particles();
    let mut out = vec![0.0; pa.len()];
    for (slot, &id) in pa.ids().iter().enumerate() {
        if pa.materials()[slot] != 0 {
            continue;
        }
        out[id as usize] = match pa.plastic_states().get(slot) {
            Some(p) => p.plastic_strain,
            None => {
                let law = s.materials()[0].law.history().unwrap();
                law.state_variables(pa.history_row(slot))[9]
            }
        };
    }
    out
}

fn positions(s: &MpmSolver<f64>) -> Vec<[f64; 3]> {
    let pa = s.particles();
    let mut out = vec![[0.0; 3]; pa.len()];
    for (slot, &id) in pa.ids().iter().enumerate() {
        let x = pa.positions()[slot];
        out[id as usize] = [x.x, x.y, x.z];
    }
    out
}

#[test]
fn von_mises_umat_body_matches_the_built_in_body() {
    let Some(path) = umat_path() else { return };
    let mut a = solver(builtin_law(true));
    let mut b = solver(umat_law(path));
    assert_eq!(b.particles().history_width(), 26);
    let steps = 300;
    let (mut worst_e, mut worst_p, mut flowed) = (0.0f64, 0.0f64, 0usize);
    for k in 0..steps {
        a.step(DT).unwrap();
        b.step(DT).unwrap_or_else(|e| panic!("step {k}: {e}"));
        flowed = flowed.max(a.plastic_flow_count());
        let (da, db) = (a.diagnostics(), b.diagnostics());
        let e_scale = da.kinetic_energy.max(da.elastic_energy).max(1e-3);
        worst_e = worst_e.max((da.kinetic_energy - db.kinetic_energy).abs() / e_scale);
        worst_e = worst_e.max((da.elastic_energy - db.elastic_energy).abs() / e_scale);
        let p_scale = da.momentum.iter().map(|q| q.abs()).fold(1e-6, f64::max);
        for d in 0..3 {
            worst_p = worst_p.max((da.momentum[d] - db.momentum[d]).abs() / p_scale);
        }
    }
    let (xa, xb) = (positions(&a), positions(&b));
    let worst_x = xa
        .iter()
        .zip(&xb)
        .flat_map(|(p, q)| (0..3).map(move |d| (p[d] - q[d]).abs()))
        .fold(0.0f64, f64::max);
    let (aa, ab) = (alphas(&a), alphas(&b));
    let alpha_max = aa.iter().cloned().fold(0.0, f64::max);
    let worst_a = aa
        .iter()
        .zip(&ab)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0f64, f64::max);
    println!(
        "{steps} steps: most particles flowing in a step {flowed}; largest α {alpha_max:.4}; \
         differences: energies {worst_e:e} (relative), momentum {worst_p:e} (relative), \
         positions {worst_x:e} m, α {worst_a:e}"
    );
    assert!(flowed > 100 && alpha_max > 0.02, "the cube must yield");
    assert!(worst_e < 1e-9, "energies differ by {worst_e:e}");
    assert!(worst_p < 1e-9, "momentum differs by {worst_p:e}");
    assert!(worst_x < 1e-12, "positions differ by {worst_x:e} m");
    assert!(worst_a < 1e-9 * alpha_max, "α differs by {worst_a:e}");
    // Frames: the same Cauchy stress, J and (through plastic_strain_statev = 10) the
    // same plastic strain.
    let (mut fa, mut fb) = (Default::default(), Default::default());
    a.frame(&mut fa);
    b.frame(&mut fb);
    let (fa, fb): (
        deform_core::solver::FrameData,
        deform_core::solver::FrameData,
    ) = (fa, fb);
    let s_scale = fa
        .stress
        .iter()
        .flatten()
        .map(|q| q.abs())
        .fold(0.0, f64::max);
    let mut worst_frame = 0.0f64;
    for i in 0..fa.id.len() {
        for k in 0..9 {
            worst_frame = worst_frame.max((fa.stress[i][k] - fb.stress[i][k]).abs() / s_scale);
        }
        worst_frame = worst_frame.max((fa.jacobian[i] - fb.jacobian[i]).abs());
        worst_frame = worst_frame.max((fa.plastic_strain[i] - fb.plastic_strain[i]).abs());
    }
    let ep_max = fb.plastic_strain.iter().cloned().fold(0.0, f64::max);
    println!("frames: largest difference {worst_frame:e}, largest plastic_strain {ep_max}");
    assert!(ep_max > 0.02);
    assert!(worst_frame < 1e-9, "frames differ by {worst_frame:e}");
}

#[test]
fn umat_state_checkpoint_resumes_bit_identically() {
    let Some(path) = umat_path() else { return };
    let law = umat_law(path);
    let mut full = solver(law.clone());
    for _ in 0..120 {
        full.step(DT).unwrap();
    }
    let mut ck = Vec::new();
    full.save_state(&mut ck);
    assert_eq!(
        &ck[8..12],
        &2u32.to_le_bytes(),
        "a history makes it version 2"
    );
    for _ in 0..120 {
        full.step(DT).unwrap();
    }
    let mut resumed = solver(law.clone());
    resumed.restore_state(&ck).unwrap();
    for _ in 0..120 {
        resumed.step(DT).unwrap();
    }
    let (pf, pr) = (full.particles(), resumed.particles());
    assert_eq!(pf.ids(), pr.ids());
    assert!(pf.history().iter().any(|&q| q != 0.0));
    let same = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
    assert!(same(pf.history(), pr.history()), "history rows differ");
    let flat = |s: &MpmSolver<f64>| -> Vec<f64> {
        let pa = s.particles();
        pa.positions()
            .iter()
            .chain(pa.velocities())
            .flat_map(|v| [v.x, v.y, v.z])
            .chain(
                pa.deformation_gradients()
                    .iter()
                    .flat_map(|f| f.iter().copied().collect::<Vec<_>>()),
            )
            .collect()
    };
    assert!(same(&flat(&full), &flat(&resumed)), "particles differ");
    assert_eq!(full.diagnostics(), resumed.diagnostics());
    // Into a solver without the history the checkpoint is a mismatch naming it; a
    // solver without a history writes version 1, as before version 2 existed.
    let mut plain = solver(builtin_law(false));
    let e = plain.restore_state(&ck).unwrap_err().to_string();
    assert!(
        e.contains("history row width") && e.contains("checkpoint 26"),
        "{e}"
    );
    let mut v1 = Vec::new();
    plain.save_state(&mut v1);
    assert_eq!(&v1[8..12], &1u32.to_le_bytes());
    let e = resumed.restore_state(&v1).unwrap_err().to_string();
    assert!(
        e.contains("history row width") && e.contains("solver 26"),
        "{e}"
    );
    plain.restore_state(&v1).unwrap();
}

/// The faulty UMAT (`plugins/native/fortran/faulty_umat.f90`) with two state variables
/// in mode `mode`, as a one-material solver of a small sheared cube that starts with
/// F₀ = [[f11, 0, 0], [0.3, 1, 0], [0, 0, 1]] and spins about −z, which raises F₁₁.
fn faulty_solver(mode: f64, f11: f64) -> Result<MpmSolver<f64>, deform_mpm::MpmError> {
    let path = deform_native_plugins::umat_faulty().expect("built with the von Mises UMAT");
    let mut r = MaterialRegistry::new();
    let name = deform_scene::plugin::umat::load_umat(&mut r, path).unwrap();
    let law = r
        .create::<f64>(
            &name,
            Params::new()
                .with("nstatv", 2.0)
                .with("props[1]", mode)
                .with("props[2]", 500.0),
        )
        .unwrap();
    let dx = 1.0 / 16.0;
    let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
    params.gravity = [0.0; 3];
    let h = dx / 2.0;
    let positions = (0..4 * 4 * 4)
        .map(|i| {
            [
                0.45 + h * (i % 4) as f64,
                0.45 + h * (i / 4 % 4) as f64,
                0.45 + h * (i / 16) as f64,
            ]
        })
        .collect();
    let mut body = Body::new(0, positions, Volume::Uniform(h * h * h));
    body.deformation_gradient = [[f11, 0.0, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 1.0]];
    body.angular_velocity = [0.0, 0.0, -10.0];
    let materials = vec![MaterialGroup {
        name: "faulty".into(),
        law,
        density: 1000.0,
    }];
    MpmSolver::new(params, materials, vec![body], vec![], vec![])
}

/// A routine that fails in the initialising call is a construction error naming the
/// material; one that asks for PNEWDT < 1 in a step stops that step with the particle
/// and the largest dt it would accept (deform reports, it cannot cut an MPM step).
#[test]
fn umat_failures_in_the_solver_are_reported() {
    if umat_path().is_none() {
        return;
    }
    let e = faulty_solver(2.0, 1.2).unwrap_err().to_string();
    assert!(
        e.contains("material `faulty`")
            && e.contains("initialising the particles' history")
            && e.contains("PNEWDT = 0.5 < 1")
            && e.contains("increment 0"),
        "{e}"
    );
    let mut s = faulty_solver(2.0, 1.1).expect("F₁₁ = 1.1 is still accepted");
    let e = s.step(1e-3).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, deform_core::solver::StepError::MaterialFailed { .. })
            && msg.contains("material `faulty` failed at particle")
            && msg.contains("PNEWDT = 0.5 < 1")
            && msg.contains("increment 1 (t = 0 s, dt = 1e-3 s)")
            && msg.contains("PNEWDT × dt = 5e-4 s"),
        "{msg}"
    );
}
