//! The explicit BENCH.md cantilever for profiling: `cantilever_explicit [steps]`
//! (5 warm-up steps, then `steps` timed ones; prints ns per particle-step).
use deform_sph::validation::cantilever_speed;
use deform_sph::Integrator;

fn main() {
    let steps = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let r = cantilever_speed(Integrator::SymplecticEuler, 1e-4, steps, false).unwrap();
    println!(
        "{:.1} ns per particle-step, tip {:.6e} m at {:.4} s",
        r.ns_per_particle_step, r.tip, r.time
    );
}
