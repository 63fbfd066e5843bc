//! What limits the time step of a scene: steps it with its own dt rule (the CFL limit
//! for `dt = "auto"`) and logs, per step, dt and the terms of the limit
//! dt = cfl · dx / (c_wave + |v|max):
//!
//! * `c0`: the rest P-wave speed sqrt((λ + 2μ)/ρ) of the fastest material;
//! * `c_now`: the wave speed in the current deformation (`crates/mpm/src/cfl.rs`,
//!   ≥ c0), i.e. what the deformation-aware bound adds;
//! * `vmax`: the largest particle speed after the step (what the limit uses next);
//! * `tool`: the largest tool speed at its reference point (not part of the limit:
//!   sticky tools give their nodes their velocity, which shows up in `vmax`).
//!
//! It prints a table every `--every` steps (default 25), then a summary: the mean dt,
//! the rest-state limit cfl dx / c0, and how much of the gap each term explains.
//!
//! ```text
//! cargo run --release -p deform-sim --example dt_budget -- [SCENE] [--threads N] [--every K] [--csv FILE]
//! ```

use std::io::Write;
use std::path::PathBuf;

use deform_core::math::svd3;
use deform_sim::Simulation;

/// Over all particles (after the step just taken): the largest Gershgorin bound G of
/// σ_max² (what `cfl.rs` uses), the largest exact σ_max, and the largest acoustic
/// speed of the law probed in every particle's principal frame (`cfl.rs` probes it
/// only at two particles per material), m/s.
fn speeds(sim: &Simulation) -> (f64, f64, f64) {
    let parts = sim.particles();
    let groups = sim.solver().materials();
    let (mut g, mut s, mut c2) = (0.0f64, 0.0f64, 0.0f64);
    for (f, &m) in parts.deformation_gradients().iter().zip(parts.materials()) {
        let c = f.transpose() * f;
        let rows = (0..3).map(|i| (0..3).map(|j| c[(i, j)].abs()).sum::<f64>());
        g = g.max(rows.fold(0.0, f64::max));
        let d = svd3(f);
        s = s.max(d.sigma[0]);
        let group = &groups[m as usize];
        for i in 0..3 {
            let u = d.u.column(i).into_owned();
            for j in 0..3 {
                let v = d.v.column(j).into_owned();
                let dp = group.law.first_piola_differential(f, &(u * v.transpose()));
                let a = (u.transpose() * dp * v)[(0, 0)];
                c2 = c2.max(d.sigma[j] * d.sigma[j] * a / group.density);
            }
        }
    }
    (g, s, c2.sqrt())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut threads = 2;
    let mut every = 25u64;
    let mut csv: Option<PathBuf> = None;
    let mut scene =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes/gripper_pinch_dough.toml");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--threads" => threads = args.next().ok_or("--threads N")?.parse()?,
            "--every" => every = args.next().ok_or("--every K")?.parse::<u64>()?.max(1),
            "--csv" => csv = Some(args.next().ok_or("--csv FILE")?.into()),
            s if !s.starts_with('-') => scene = s.into(),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let mut sim = Simulation::load(&scene)?;
        let end = deform_scene::Scene::load(&scene)?.simulation.end_time;
        let p = sim.solver().params().clone();
        let (cfl, dx) = (p.cfl, p.dx);
        let c0 = sim.solver().wave_speed();
        let mut out = match &csv {
            Some(path) => Some(std::io::BufWriter::new(std::fs::File::create(path)?)),
            None => None,
        };
        if let Some(o) = out.as_mut() {
            writeln!(o, "step,time,dt,c0,c_now,vmax,tool_speed,dt_rest")?;
        }
        println!(
            "{} particles, dx = {dx} m, cfl = {cfl}, c0 = {c0:.4} m/s, rest limit cfl dx / c0 = {:.4e} s",
            sim.particles().len(),
            cfl * dx / c0
        );
        println!("  step     t (s)     dt (s)   c_now/c0  vmax (m/s) tool (m/s)  dt/dt_rest  sqrt(G)  max σ_max  max c_probe/c0");
        let vmax_of = |sim: &Simulation| {
            sim.particles()
                .velocities()
                .iter()
                .map(|v| v.norm())
                .fold(0.0f64, f64::max)
        };
        // Sums of the terms over the steps.
        let (mut n, mut sum_dt, mut sum_c, mut sum_v, mut max_c, mut max_v) =
            (0u64, 0.0, 0.0, 0.0, 0.0f64, 0.0f64);
        let mut min_dt = f64::INFINITY;
        while sim.time() < end * (1.0 - 1e-12) {
            // The terms the next step's dt is computed from.
            let c_now = sim.solver().current_wave_speed();
            let vmax = vmax_of(&sim);
            let dt = sim.next_dt().min(end - sim.time());
            let tool = (0..sim.tool_count())
                .filter_map(|i| sim.tool_state_now(i).ok())
                .map(|s| s.linear_velocity.norm())
                .fold(0.0f64, f64::max);
            sim.step_dt(dt)?;
            n += 1;
            let full = cfl * dx / (c_now + vmax);
            // The last step is cut to land on end_time; keep it out of the means.
            if dt >= full * (1.0 - 1e-9) {
                sum_dt += dt;
                sum_c += c_now;
                sum_v += vmax;
                min_dt = min_dt.min(dt);
            }
            max_c = max_c.max(c_now);
            max_v = max_v.max(vmax);
            if let Some(o) = out.as_mut() {
                writeln!(
                    o,
                    "{n},{},{dt:e},{c0},{c_now},{vmax},{tool},{:e}",
                    sim.time(),
                    cfl * dx / c0
                )?;
            }
            if n % every == 1 {
                let (g, s, probe) = speeds(&sim);
                println!(
                    "{n:6} {:9.5} {dt:10.4e} {:10.4} {vmax:11.4} {tool:10.3} {:11.3} {:10.4} {:10.4} {:10.4}",
                    sim.time(),
                    c_now / c0,
                    dt / (cfl * dx / c0),
                    g.sqrt(),
                    s,
                    probe / c0
                );
            }
        }
        let full = (n - 1).max(1) as f64;
        let (mean_dt, mean_c, mean_v) = (sum_dt / full, sum_c / full, sum_v / full);
        println!(
            "{n} steps to t = {end} s: mean dt {mean_dt:.4e} s (min {min_dt:.4e}) = {:.3} × the rest limit {:.4e} s",
            mean_dt / (cfl * dx / c0),
            cfl * dx / c0
        );
        println!(
            "mean c_now = {mean_c:.4} m/s ({:+.2} % over c0, max {:+.2} %), mean vmax = {mean_v:.4} m/s (max {max_v:.4}) = {:.2} % of c0",
            100.0 * (mean_c / c0 - 1.0),
            100.0 * (max_c / c0 - 1.0),
            100.0 * mean_v / c0
        );
        println!(
            "mean (c_now + vmax) / c0 = {:.4}: deformation {:.1} %, particle speed {:.1} % of the gap to the rest limit",
            (mean_c + mean_v) / c0,
            100.0 * (mean_c - c0) / (mean_c - c0 + mean_v).max(f64::MIN_POSITIVE),
            100.0 * mean_v / (mean_c - c0 + mean_v).max(f64::MIN_POSITIVE)
        );
        Ok(())
    })
    .map_err(|e| -> Box<dyn std::error::Error> { e })?;
    Ok(())
}
