//! Once warm, a step allocates nothing of its own: every scratch vector is cleared and
//! refilled, the block map grows only when fuller. Counted with a global allocator.
//! Allocations below 4 KiB are not counted: rayon's job injector allocates a small
//! queue block (≈ 1.5 KiB) every 63 jobs it receives from outside the pool, which is
//! rayon's business, not the solver's; every buffer of the solver is far larger.
//! A test of `deform-mpm`, here because the bench cube it steps lives in this crate
//! (`src/validate/bench_cube.rs`).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use deform_cli::bench_cube::{bench_cube_solver, BenchVariant, BENCH_DT};
use deform_core::solver::Solver;

struct Counting;

static LARGE: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() >= 4096 {
            LARGE.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size >= 4096 {
            LARGE.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn warm_steps_do_not_allocate() {
    let mut s = bench_cube_solver::<f64>(BenchVariant::Small, Some(2)).unwrap();
    for _ in 0..20 {
        s.step(BENCH_DT).unwrap();
    }
    let before = LARGE.load(Ordering::Relaxed);
    for _ in 0..40 {
        s.step(BENCH_DT).unwrap();
    }
    let after = LARGE.load(Ordering::Relaxed);
    assert_eq!(
        after - before,
        0,
        "{} allocations of ≥ 4 KiB in 40 warm steps",
        after - before
    );
}
