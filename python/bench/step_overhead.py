"""Python stepping overhead on the pinch: time per step of the same loop (step, then
read the left finger's wrench) through `deform.Simulation` and through `deform-sim` in
Rust (`python/examples/step_time.rs`), alternating runs so both see the same machine
load; prints every run, the medians, and the median and quartiles of the paired
ratios. Both sides build the scene, run 5 warm-up iterations of the loop body (step
and wrench read) and then time `--steps` more, inside their own process.

    cargo build --release -p deform-python --example step_time
    python python/bench/step_overhead.py [--scene scenes/gripper_pinch_dough.toml]
        [--steps 60] [--runs 9] [--threads 2] [--exe PATH]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import time
from pathlib import Path

import deform

REPO = Path(__file__).resolve().parents[2]


def python_run(scene: str, steps: int, threads: int) -> float:
    sim = deform.Simulation(scene, threads=threads)
    total = 0.0
    for _ in range(5):
        sim.step()
        total += sim.tool_wrench("left_finger")[0][0]
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
        total += sim.tool_wrench("left_finger")[0][0]
    ms = (time.perf_counter() - t0) * 1e3 / steps
    assert total == total
    return ms


def rust_run(exe: str, scene: str, steps: int, threads: int) -> float:
    out = subprocess.run([exe, scene, str(steps), str(threads)], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default=str(REPO / "scenes" / "gripper_pinch_dough.toml"))
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--runs", type=int, default=9)
    ap.add_argument("--threads", type=int, default=2)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    ap.add_argument("--exe", default=str(target / "release" / "examples" / "step_time"))
    a = ap.parse_args()
    print(f"load average at start {os.getloadavg()}", flush=True)
    py, rs = [], []
    for k in range(a.runs):
        # Alternate which side runs first, so that neither always follows the other.
        if k % 2 == 0:
            rs.append(rust_run(a.exe, a.scene, a.steps, a.threads))
            py.append(python_run(a.scene, a.steps, a.threads))
        else:
            py.append(python_run(a.scene, a.steps, a.threads))
            rs.append(rust_run(a.exe, a.scene, a.steps, a.threads))
        print(f"run {k + 1}: rust {rs[-1]:.3f} ms/step, python {py[-1]:.3f} ms/step", flush=True)
    mr, mp = statistics.median(rs), statistics.median(py)
    ratios = [p / r for p, r in zip(py, rs)]
    paired = statistics.median(ratios)
    print(f"median rust {mr:.3f} ms/step, python {mp:.3f} ms/step: overhead {100 * (mp / mr - 1):+.2f} %")
    print(f"median of the paired ratios python/rust: {paired:.4f} ({100 * (paired - 1):+.2f} %)")
    if len(ratios) >= 4:
        q1, _, q3 = statistics.quantiles(ratios, n=4)
        print(f"paired ratios: quartiles {q1:.4f} .. {q3:.4f}, min {min(ratios):.4f}, max {max(ratios):.4f}")
    print(f"load average at end {os.getloadavg()}")


if __name__ == "__main__":
    main()
