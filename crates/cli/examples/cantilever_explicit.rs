//! The explicit reference cantilever for profiling: `cantilever_explicit [steps]
//! [second-order]` (5 warm-up steps, then `steps` timed ones; prints ns per
//! particle-step; `second-order`: the second-order discretisation with the clamp on the
//! face, `sph_studies::cantilever_solver`;
//! a third argument: the hourglass weight α, default 0.1).
use deform_cli::sph_studies::cantilever_speed_with;
use deform_sph::Integrator;

fn main() {
    let steps = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let second = std::env::args().nth(2).is_some_and(|a| a == "second-order");
    let alpha = std::env::args()
        .nth(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.1);
    let r = cantilever_speed_with(
        Integrator::SymplecticEuler,
        1e-4,
        steps,
        false,
        second,
        alpha,
    )
    .unwrap();
    println!(
        "{:.1} ns per particle-step, tip {:.6e} m at {:.4} s",
        r.ns_per_particle_step, r.tip, r.time
    );
}
