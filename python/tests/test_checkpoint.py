"""Checkpoint bytes and pickling: a simulation pickled mid-run (tool commands
included) and unpickled continues exactly as the original, bit for bit."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import deform


def drive(sim: deform.Simulation, steps: range) -> list[tuple[np.ndarray, np.ndarray]]:
    """Steps with velocity commands at steps 0, 100 and 140 (close 12.5 mm, hold, lift)
    and returns the left finger's wrench after each step."""
    trace = []
    for k in steps:
        if k == 0:
            sim.set_tool_velocity("left_finger", [0.5, 0.0, 0.0])
            sim.set_tool_velocity("right_finger", [-0.5, 0.0, 0.0])
        elif k == 100:
            sim.set_tool_velocity("left_finger", [0.0, 0.0, 0.0])
            sim.set_tool_velocity("right_finger", [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        elif k == 140:
            sim.set_tool_velocity("left_finger", [0.0, 0.2, 0.0])
            sim.set_tool_velocity("right_finger", [0.0, 0.2, 0.0])
        sim.step()
        trace.append(sim.tool_wrench("left_finger"))
    return trace


def test_pickle_round_trip_continues_identically(pinch_scene):
    a = deform.Simulation(pinch_scene, threads=2)
    trace_a = drive(a, range(0, 117))
    blob = pickle.dumps(a)
    b = pickle.loads(blob)
    assert isinstance(b, deform.Simulation)
    assert b.time == a.time and b.steps == a.steps == 117
    assert b.save_checkpoint() == a.save_checkpoint()
    rest_a = drive(a, range(117, 170))
    rest_b = drive(b, range(117, 170))
    assert a.save_checkpoint() == b.save_checkpoint()
    for (fa, ta), (fb, tb) in zip(rest_a, rest_b):
        assert np.array_equal(fa, fb) and np.array_equal(ta, tb)
    assert np.array_equal(a.positions(), b.positions())
    assert np.array_equal(a.deformation_gradients(), b.deformation_gradients())
    # The run did something: the fingers squeezed (a grip force on the left finger).
    assert min(f[0] for f, _ in trace_a + rest_a) < -0.1


def test_restore_into_a_fresh_simulation_and_thread_counts(pinch_scene):
    a = deform.Simulation(pinch_scene, threads=1)
    drive(a, range(0, 103))
    ck = a.save_checkpoint()
    assert isinstance(ck, bytes) and ck[:8] == b"DFMSIMCK"
    b = deform.Simulation(pinch_scene, threads=2)
    b.restore(ck)
    drive(a, range(103, 150))
    drive(b, range(103, 150))
    assert a.save_checkpoint() == b.save_checkpoint()


def test_a_rejected_checkpoint_leaves_the_state(pinch_scene):
    a = deform.Simulation(pinch_scene)
    a.step(3)
    before = a.save_checkpoint()
    with pytest.raises(deform.StepError, match="checkpoint"):
        a.restore(before[:100])
    other = deform.Simulation(deform.scene_path("band_coarse"))
    with pytest.raises(deform.StepError, match="scene"):
        a.restore(other.save_checkpoint())
    assert a.save_checkpoint() == before
