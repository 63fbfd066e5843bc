"""Thread pools of `Simulation(threads=N)`: a step runs on the calling thread as
worker 0 of that thread's own pool; another N on the same thread, another Python
thread and `threads=None` after it take the other paths. All give the same state."""

from __future__ import annotations

import threading

import numpy as np

import deform


def run(scene: str, threads: int | None, steps: int = 12) -> np.ndarray:
    sim = deform.Simulation(scene, threads=threads)
    sim.set_tool_velocity("left_finger", [0.5, 0.0, 0.0])
    sim.step(steps)
    return sim.positions()


def test_every_pool_path_gives_the_same_state(pinch_scene: str) -> None:
    # On this thread: its own pool (2), the fallback pool (3), then the process-wide
    # pool for None once the thread is worker 0 of its own pool.
    ref = run(pinch_scene, 2)
    others = [run(pinch_scene, 3), run(pinch_scene, None), run(pinch_scene, 2)]
    out: dict[str, np.ndarray] = {}
    # A second Python thread gets a pool of its own.
    t = threading.Thread(target=lambda: out.update(x=run(pinch_scene, 2)))
    t.start()
    t.join()
    for x in [*others, out["x"]]:
        assert np.array_equal(x, ref)
