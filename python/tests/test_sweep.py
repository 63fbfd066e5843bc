"""A 4-point sweep on a local Ray with 2 CPUs gives the numbers of the 4 runs done
one after another."""

from __future__ import annotations

import numpy as np
import pytest
import ray

import deform
from deform.sweep import apply_overrides, grid, sweep


COLUMNS = ["time", "left_finger_fx", "com_y"]


def points():
    base = {"simulation.end_time": 0.025}
    return [
        {**base, **p}
        for p in grid(
            **{
                "material.dough.youngs_modulus": [2.0e4, 4.0e4],
                "material.dough.yield_stress": [500.0, 1000.0],
            }
        )
    ]


def test_grid_and_overrides():
    assert grid(a=[1, 2], b=["x"]) == [{"a": 1, "b": "x"}, {"a": 2, "b": "x"}]
    text = open(deform.scene_path("pinch_coarse")).read()
    new = apply_overrides(text, {"material.dough.youngs_modulus": 5e4, "mpm.dx": 0.008})
    sim = deform.Simulation.from_toml(new)
    assert sim.particle_count < deform.Simulation.from_toml(text).particle_count
    with pytest.raises(KeyError, match="no \\[\\[material\\]\\] named `clay`"):
        apply_overrides(text, {"material.clay.mu": 1.0})


def test_ray_sweep_equals_sequential_runs(tmp_path):
    ray.init(num_cpus=2, include_dashboard=False, object_store_memory=80 * 1024**2)
    try:
        scene = deform.scene_path("pinch_coarse")
        par = sweep(scene, points(), COLUMNS)
    finally:
        ray.shutdown()
    seq = sweep(scene, points(), COLUMNS, use_ray=False)
    assert len(par) == len(seq) == 4
    for a, b in zip(par, seq):
        assert a["material.dough.youngs_modulus"] == b["material.dough.youngs_modulus"]
        for c in COLUMNS:
            assert np.array_equal(a["series"][c], b["series"][c]), c
        for k in ("steps", "simulated_time", "particles", "scene_hash", "stop_reason"):
            assert a["summary"][k] == b["summary"][k]
        assert a["summary"]["steps"] == 100
    # The points differ: a stiffer dough pushes back harder on the finger.
    peak = [float(np.max(r["series"]["left_finger_fx"])) for r in seq]
    assert len(set(peak)) == 4
