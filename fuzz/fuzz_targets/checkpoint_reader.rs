//! cargo-fuzz target: restoring an MPM checkpoint must never panic, whatever the bytes
//! (`docs/stability.md`), and a state it accepts must step without panicking. The
//! input is taken as the state's body and given a valid trailing digest, so the fuzzer
//! reaches the reader's checks instead of stopping at the digest. Run:
//! `cargo +nightly fuzz run checkpoint_reader` in `fuzz/`. The same property runs in
//! the normal suite over every bit flip of a real state
//! (`crates/mpm/tests/checkpoint_restore.rs`).
#![no_main]

use std::cell::RefCell;

use deform_core::solver::Solver;
use deform_mpm::checkpoint::fnv1a;
use deform_mpm::{Body, Collider, MaterialGroup, MpmParams, MpmSolver, Shape, Volume};
use libfuzzer_sys::fuzz_target;

fn solver() -> MpmSolver<f64> {
    let law = deform_materials::registry()
        .create::<f64>(
            "fixed-corotated",
            deform_core::material::Params::new()
                .with("youngs_modulus", 2.0e4)
                .with("poisson_ratio", 0.3),
        )
        .expect("a built-in law");
    let h = 1.0 / 32.0;
    let positions = (0..27)
        .map(|i| {
            [
                0.45 + h * (i % 3) as f64,
                0.3 + h * (i / 3 % 3) as f64,
                0.45 + h * (i / 9) as f64,
            ]
        })
        .collect();
    let body = Body::new(0, positions, Volume::Uniform(h * h * h));
    let ground = Collider::new_static(
        "ground",
        Shape::HalfSpace {
            normal: [0.0, 1.0, 0.0],
        },
        [0.0, 0.2, 0.0],
    );
    let materials = vec![MaterialGroup {
        name: "jelly".into(),
        law,
        density: 1000.0,
    }];
    MpmSolver::new(
        MpmParams::new([0.0; 3], [1.0; 3], 1.0 / 16.0),
        materials,
        vec![body],
        vec![ground],
        vec![],
    )
    .expect("a valid setup")
}

thread_local! {
    static SOLVER: RefCell<MpmSolver<f64>> = RefCell::new(solver());
}

fuzz_target!(|data: &[u8]| {
    let mut bytes = data.to_vec();
    bytes.extend_from_slice(&fnv1a(data).to_le_bytes());
    SOLVER.with_borrow_mut(|s| {
        if s.restore_state(&bytes).is_ok() {
            let dt = s.stable_dt().min(1e-3);
            let _ = s.step(dt);
        }
    });
});
