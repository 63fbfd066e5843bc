//! A robot control loop on `scenes/gripper_pinch_dough.toml`: the two fingers are
//! driven step by step (close at 0.5 m/s, hold, lift), the wrist sensor of each finger
//! (force and torque the dough exerts on it) is printed, and the real-time factor is
//! reported. With `--realtime` every step uses the largest stable dt (it already does
//! for this scene's `dt = "auto"`), with `--checkpoint FILE` the state is saved at
//! the end of the hold and restored to show the round trip.
//!
//! ```text
//! cargo run --release -p deform-sim --example pinch -- [--threads N] [--checkpoint FILE]
//! ```

use std::path::{Path, PathBuf};

use deform_sim::Simulation;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut threads = 2;
    let mut checkpoint: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--threads" => threads = args.next().ok_or("--threads N")?.parse()?,
            "--checkpoint" => checkpoint = Some(args.next().ok_or("--checkpoint FILE")?.into()),
            "--realtime" => {}
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/gripper_pinch_dough.toml");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let mut sim = Simulation::load(&scene)?;
        sim.set_realtime(true);
        let left = sim.tool_index("left_finger").ok_or("no left_finger")?;
        let right = sim.tool_index("right_finger").ok_or("no right_finger")?;
        println!(
            "{} particles, {} threads, first dt = {:.3e} s",
            sim.particles().len(),
            threads,
            sim.next_dt()
        );
        println!("     t (s)   left Fx (N)  left Fy (N) right Fx (N)  left Tz (N m)");
        // (end time, finger x speed, lift speed)
        let phases = [(0.03, 0.5, 0.0), (0.04, 0.0, 0.0), (0.09, 0.0, 0.2)];
        let mut next_print = 0.0;
        for (i, (end, vx, vy)) in phases.into_iter().enumerate() {
            sim.set_tool_velocity(left, [vx, vy, 0.0], [0.0; 3])?;
            sim.set_tool_velocity(right, [-vx, vy, 0.0], [0.0; 3])?;
            while sim.time() < end {
                sim.step()?;
                if sim.time() >= next_print {
                    let (l, r) = (sim.tool_wrench(left), sim.tool_wrench(right));
                    println!(
                        "{:10.4} {:13.4} {:12.4} {:12.4} {:14.3e}",
                        sim.time(),
                        l.force[0],
                        l.force[1],
                        r.force[0],
                        l.torque[2]
                    );
                    next_print += 0.005;
                }
            }
            if i == 1 {
                if let Some(p) = &checkpoint {
                    sim.save_checkpoint(p)?;
                    sim.restore(p)?;
                    println!("checkpoint written to and restored from {}", p.display());
                }
            }
        }
        let d = sim.diagnostics();
        println!(
            "t = {:.3} s after {} steps; dough centre of mass y = {:.4} m (started at 0.041)",
            sim.time(),
            sim.steps(),
            d.center_of_mass[1]
        );
        let rtf = sim.realtime_factor().unwrap_or(0.0);
        println!("real-time factor {rtf:.4} (simulated s per wall s, stepping only)");
        // Where the step time goes, and the bound the stable dt puts on the factor.
        let ph = sim.solver().phase_times();
        let n = sim.particles().len() as f64;
        let steps = ph.steps.max(1) as f64;
        let wall = sim.time() / rtf.max(f64::MIN_POSITIVE);
        let ns = |s: f64| s * 1e9 / (steps * n);
        let phases = ph.bin + ph.p2g + ph.grid_update + ph.g2p + ph.plastic + ph.cfl;
        println!(
            "ns per particle-step: total {:.0} = bin {:.0} + p2g {:.0} + grid/colliders {:.0} + g2p/push-out {:.0} + plastic {:.0} + CFL estimate {:.0} + other (probes, tool states) {:.0}",
            ns(wall),
            ns(ph.bin),
            ns(ph.p2g),
            ns(ph.grid_update),
            ns(ph.g2p),
            ns(ph.plastic),
            ns(ph.cfl),
            ns(wall - phases)
        );
        let mean_dt = sim.time() / steps;
        println!(
            "mean dt {mean_dt:.3e} s; bound on the factor at this dt: dt / (N t_step) = {:.4} at the measured t_step, {:.4} at 250 ns",
            mean_dt / (n * ns(wall) * 1e-9),
            mean_dt / (n * 250e-9)
        );
        Ok(())
    })
    .map_err(|e| e as Box<dyn std::error::Error>)
}
