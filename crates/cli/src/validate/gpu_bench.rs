//! `deform bench --device gpu`: ns per particle-step of the bench cube big (140,608
//! particles) and of the 1,061,208-particle 128³ cube, and the real-time factor of
//! `gripper_pinch_dough` with and without series output, on the GPU and on the CPU f32
//! solver in the same run. Writes `gpu_bench.md` and `gpu_bench.json`.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use deform_core::solver::{Solver, Wrench};
use deform_mpm_gpu::bench::{self, Timing};

use crate::CliError;

const PINCH: &str = include_str!("../../../../scenes/gripper_pinch_dough.toml");

/// One row of the table.
#[derive(Clone, Debug, serde::Serialize)]
struct Row {
    case: String,
    device: String,
    particles: usize,
    steps: usize,
    seconds: f64,
    ns_per_particle_step: Option<f64>,
    real_time_factor: Option<f64>,
    note: String,
}

fn cube_row(case: &str, device: &str, r: Result<Timing, String>) -> Row {
    match r {
        Ok(t) => Row {
            case: case.into(),
            device: device.into(),
            particles: t.particles,
            steps: t.steps,
            seconds: t.seconds,
            ns_per_particle_step: Some(t.ns_per_particle_step()),
            real_time_factor: None,
            note: String::new(),
        },
        Err(e) => Row {
            case: case.into(),
            device: device.into(),
            particles: 0,
            steps: 0,
            seconds: 0.0,
            ns_per_particle_step: None,
            real_time_factor: None,
            note: e,
        },
    }
}

/// The pinch to its end time at the CFL dt; `series`: diagnostics and wrenches every
/// step, as `deform run` writes them.
fn pinch(solver: &mut dyn Solver, end_time: f64, series: bool) -> Result<(usize, f64), String> {
    let mut w: Vec<Wrench> = Vec::new();
    let t0 = Instant::now();
    let mut steps = 0;
    while solver.time() < end_time * (1.0 - 1e-12) {
        let dt = solver.stable_dt().min(end_time - solver.time());
        solver.step(dt).map_err(|e| e.to_string())?;
        steps += 1;
        if series {
            let _ = solver.diagnostics();
            solver.collider_wrenches(&mut w);
        }
    }
    let _ = solver.stable_dt();
    Ok((steps, t0.elapsed().as_secs_f64()))
}

fn pinch_row(device: &str, series: bool) -> Row {
    let case = if series {
        "gripper_pinch_dough (as shipped: particle tool contact), series every step"
    } else {
        "gripper_pinch_dough (as shipped: particle tool contact), no series"
    };
    // The shipped scene on both devices (the GPU runs the particle tool contact).
    let text = PINCH;
    let end = 0.09;
    let r = bench::solver(text, "gripper_pinch_dough.toml", device == "gpu").and_then(|mut s| {
        let n = s.particle_count();
        pinch(s.as_mut(), end, series).map(|(steps, secs)| (n, steps, secs))
    });
    match r {
        Ok((n, steps, secs)) => Row {
            case: case.into(),
            device: device.into(),
            particles: n,
            steps,
            seconds: secs,
            ns_per_particle_step: Some(secs * 1e9 / (steps.max(1) * n.max(1)) as f64),
            real_time_factor: Some(end / secs),
            note: "particle_pushout = false".into(),
        },
        Err(e) => Row {
            case: case.into(),
            device: device.into(),
            particles: 0,
            steps: 0,
            seconds: 0.0,
            ns_per_particle_step: None,
            real_time_factor: None,
            note: e,
        },
    }
}

/// Runs the GPU benchmark; `steps` timed steps per cube on the GPU, `cpu_steps` on the CPU.
pub fn run(out: &Path, steps: usize, cpu_steps: usize) -> Result<(), CliError> {
    let adapter = deform_mpm_gpu::probe_adapter().map_err(CliError::input)?;
    eprintln!("gpu bench on `{}` ({})", adapter.name, adapter.device_type);
    let big = bench::BENCH_CUBE_BIG.to_string();
    let huge = bench::bench_cube_128();
    let mut rows = Vec::new();
    for (case, text) in [("bench_cube big", &big), ("128³ cube", &huge)] {
        for (device, n) in [("gpu", steps), ("cpu f32", cpu_steps)] {
            let r = bench::solver(text, "bench.toml", device == "gpu")
                .and_then(|mut s| bench::time_steps(s.as_mut(), 50.min(n), n, 1e-4));
            let row = cube_row(case, device, r);
            eprintln!(
                "{case} {device}: {:?} ns per particle-step {}",
                row.ns_per_particle_step, row.note
            );
            rows.push(row);
        }
    }
    for series in [false, true] {
        for device in ["gpu", "cpu f32"] {
            let row = pinch_row(device, series);
            eprintln!(
                "{} {device}: real-time factor {:?} {}",
                row.case, row.real_time_factor, row.note
            );
            rows.push(row);
        }
    }
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# GPU benchmark\n\nAdapter: `{}` ({}, {}, driver {}).\n",
        adapter.name, adapter.backend, adapter.device_type, adapter.driver
    );
    let _ = writeln!(md, "| case | device | particles | steps | s | ns per particle-step | real-time factor | note |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.2} | {} | {} | {} |",
            r.case,
            r.device,
            r.particles,
            r.steps,
            r.seconds,
            r.ns_per_particle_step
                .map_or("–".into(), |x| format!("{x:.1}")),
            r.real_time_factor.map_or("–".into(), |x| format!("{x:.4}")),
            r.note
        );
    }
    std::fs::create_dir_all(out).map_err(CliError::run)?;
    std::fs::write(out.join("gpu_bench.md"), &md).map_err(CliError::run)?;
    let json = serde_json::json!({ "adapter": adapter.name, "rows": rows });
    std::fs::write(
        out.join("gpu_bench.json"),
        serde_json::to_string_pretty(&json).map_err(CliError::run)?,
    )
    .map_err(CliError::run)?;
    print!("{md}");
    Ok(())
}
