"""The sweep's speed-up on 2 CPUs: the same 4-point sweep (the coarse pinch at four
dough stiffnesses, 360 steps each, one solver thread per run) one run after another in
this process, and as Ray tasks on a local Ray with 2 CPUs; checks that both give the
same numbers and prints the wall times.

    python python/bench/sweep_speedup.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
import ray

import deform
from deform.sweep import grid, sweep

COLUMNS = ["time", "left_finger_fx", "com_y"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    scene = deform.scene_path("pinch_coarse")
    points = grid(**{"material.dough.youngs_modulus": [2e4, 3e4, 4e4, 5e4]})
    t0 = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False)
    t_init = time.perf_counter() - t0
    t0 = time.perf_counter()
    first = sweep(scene, points, COLUMNS)
    t_cold = time.perf_counter() - t0
    seq_t, par_t = [], []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        seq = sweep(scene, points, COLUMNS, use_ray=False)
        seq_t.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        par = sweep(scene, points, COLUMNS)
        par_t.append(time.perf_counter() - t0)
        for x, y, z in zip(seq, par, first):
            for c in COLUMNS:
                assert np.array_equal(x["series"][c], y["series"][c])
                assert np.array_equal(x["series"][c], z["series"][c])
        print(f"sequential {seq_t[-1]:.2f} s, ray 2 CPUs {par_t[-1]:.2f} s", flush=True)
    ray.shutdown()
    ms, mp = statistics.median(seq_t), statistics.median(par_t)
    print(f"ray.init {t_init:.1f} s; first (cold) ray sweep {t_cold:.2f} s")
    print(f"median sequential {ms:.2f} s, ray {mp:.2f} s: speed-up {ms / mp:.2f}x (same numbers)")
    print(f"load average {os.getloadavg()}")


if __name__ == "__main__":
    main()
