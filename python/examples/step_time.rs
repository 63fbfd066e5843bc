//! The Rust side of `python/bench/step_overhead.py`: the pinch loop on `deform-sim`
//! with no Python — build the scene, 5 warm-up steps, then `STEPS` steps, each step
//! followed by a wrench read (the warm-up too), timed; prints the wall time per step in
//! ms. The Python script runs the same loop through `deform.Simulation` and compares.
//!
//! ```text
//! cargo run --release -p deform-python --example step_time -- SCENE STEPS THREADS
//! ```

use std::time::Instant;

use deform_sim::Simulation;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, steps, threads] = args.as_slice() else {
        return Err("usage: step_time SCENE STEPS THREADS".into());
    };
    let steps: usize = steps.parse()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.parse()?)
        .build()?;
    let ms = pool.install(
        || -> Result<f64, Box<dyn std::error::Error + Send + Sync>> {
            let mut sim = Simulation::load(scene.as_ref())?;
            let left = sim.tool_index("left_finger").ok_or("no left_finger")?;
            let mut sum = 0.0;
            for _ in 0..5 {
                sim.step()?;
                sum += sim.tool_wrench(left).force[0];
            }
            let t0 = Instant::now();
            for _ in 0..steps {
                sim.step()?;
                sum += sim.tool_wrench(left).force[0];
            }
            let ms = t0.elapsed().as_secs_f64() * 1e3 / steps as f64;
            // Use the readings so the loop cannot be optimised away.
            assert!(sum.is_finite());
            Ok(ms)
        },
    );
    println!("{:.6}", ms.map_err(|e| e as Box<dyn std::error::Error>)?);
    Ok(())
}
