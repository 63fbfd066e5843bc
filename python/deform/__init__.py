"""deform: simulation of highly deformable objects (MPM) for robot loops.

The native part (``deform._deform``, Rust through pyo3) holds the solver; this
package re-exports it and adds the gymnasium environments (:mod:`deform.envs`) and
sweeps over Ray (:mod:`deform.sweep`). The user guide is ``docs/python.md``.

>>> import deform
>>> sim = deform.Simulation(deform.scene_path("pinch_coarse"))
>>> sim.step(10)
>>> force, torque = sim.tool_wrench("left_finger")

Everything public:

* :class:`Simulation` — build from a scene file or text, ``step(n)``, ``time``, ``dt``,
  tool commands (``set_tool_velocity``, ``set_tool_pose``), wrench readout
  (``tool_wrench``), particle arrays (``positions()``, ``velocities()``,
  ``deformation_gradients()``, ``material_ids()``: NumPy copies in particle order),
  checkpoints (``save_checkpoint()`` → bytes, ``restore(bytes)``) and pickling;
* :func:`run` — ``deform run`` (frames, ``series.csv``, ``summary.json``);
* :func:`curves` — ``deform curves`` for one material, as an array;
* :func:`materials` — ``deform materials`` as data;
* exceptions :class:`DeformError` and its subclasses :class:`SceneError`,
  :class:`MaterialError`, :class:`StepError`, :class:`InternalError` (a Rust panic);
* :func:`scene_path` — the coarse scenes shipped with the package.
"""

from __future__ import annotations

import os
from pathlib import Path

# NumPy now, not at the first call that returns an array: the extension imports it
# lazily, which made the first `tool_wrench` of a loop take 0.1-0.4 s (its import and
# the start of its BLAS threads).
import numpy  # noqa: F401

from ._deform import (
    DeformError,
    InternalError,
    MaterialError,
    SceneError,
    Simulation,
    StepError,
    __version__,
    curves,
    materials,
    run,
)

__all__ = [
    "DeformError",
    "InternalError",
    "MaterialError",
    "SceneError",
    "Simulation",
    "StepError",
    "__version__",
    "curves",
    "materials",
    "run",
    "scene_path",
    "SCENES",
]

_SCENE_DIR = Path(__file__).resolve().parent / "scenes"

#: The scenes shipped with the package (coarse variants of the repository's
#: ``scenes/`` for tests, environments and examples).
SCENES = ("pinch_coarse", "band_coarse")


def scene_path(name: str) -> str:
    """Path of a scene shipped with the package (one of :data:`SCENES`)."""
    if name not in SCENES:
        raise ValueError(f"unknown packaged scene {name!r}; expected one of {SCENES}")
    return os.fspath(_SCENE_DIR / f"{name}.toml")
