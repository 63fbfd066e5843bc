"""Type stubs of deform's native module (``deform._deform``, re-exported by ``deform``)."""

from __future__ import annotations

import os
from typing import Any, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, os.PathLike[str]]
_Vec3 = Sequence[float]
_F64 = npt.NDArray[np.float64]

class DeformError(Exception):
    """Base class of every error deform raises."""

class SceneError(DeformError):
    """A scene that cannot be read, parsed, validated or built; the message starts
    with ``file:line:column`` where the scene has a location."""

class MaterialError(DeformError):
    """A material model or parameter that the registry rejects; located at the key
    for scene files."""

class StepError(DeformError):
    """A call the simulation cannot carry out: a failed step or run, an unknown tool,
    a non-finite command, a checkpoint of another scene or a corrupt one."""

class InternalError(DeformError):
    """A Rust panic inside deform (a bug). The interpreter goes on; a Simulation that
    panicked must be restored from a checkpoint."""

class Simulation:
    """A steppable MPM simulation with kinematic tools, built from a scene file.

    ``threads``: worker threads of this simulation (default: the process-wide pool,
    one per core). With ``threads=N`` a step runs on the calling thread and N - 1
    workers of a pool the calling thread joins for its lifetime. Results are
    bit-identical for any thread count.
    """

    def __init__(self, path: _Path, *, threads: Optional[int] = None) -> None: ...
    @staticmethod
    def from_toml(
        text: str, *, origin: str = "<string>", threads: Optional[int] = None
    ) -> Simulation:
        """Builds a simulation from scene text; ``origin`` names it in error
        locations and anchors its relative paths."""
    def step(self, n: int = 1) -> None:
        """Advances ``n`` steps (GIL released during each; Ctrl-C between steps).
        Raises :class:`StepError` on a failed step (state of the last good step kept)."""
    @property
    def time(self) -> float:
        """Simulated time, s."""
    @property
    def dt(self) -> float:
        """The size of the next step, s (fixed, or the stable one for ``dt = "auto"``)."""
    @property
    def steps(self) -> int:
        """Steps taken since t = 0."""
    @property
    def particle_count(self) -> int: ...
    @property
    def tool_names(self) -> list[str]:
        """The scene's colliders, in scene order."""
    @property
    def material_names(self) -> list[str]:
        """The scene's materials; ``material_ids()`` indexes this list."""
    @property
    def scene_toml(self) -> str: ...
    @property
    def origin(self) -> str: ...
    @property
    def scene_hash(self) -> str: ...
    @property
    def threads(self) -> Optional[int]: ...
    def set_tool_velocity(self, name: str, linear: _Vec3, angular: _Vec3 = ...) -> None:
        """Tool origin moves at ``linear`` m/s and turns at ``angular`` rad/s (world
        frame) from the next step on, from its current pose."""
    def set_tool_pose(self, name: str, position: _Vec3, rotation_vector: _Vec3 = ...) -> None:
        """Puts the tool at ``position`` (m) with orientation ``rotation_vector``
        (axis × angle, rad) and holds it."""
    def tool_pose(self, name: str) -> Tuple[_F64, _F64]:
        """``(position, rotation_vector)`` now, two (3,) arrays."""
    def tool_wrench(self, name: str) -> Tuple[_F64, _F64]:
        """``(force, torque)`` the material exerted on the tool in the last step
        (N; N m about its reference point), two (3,) arrays."""
    def positions(self) -> _F64:
        """(N, 3) float64 copy, row i = particle i, m."""
    def velocities(self) -> _F64:
        """(N, 3) float64 copy, row i = particle i, m/s."""
    def deformation_gradients(self) -> _F64:
        """(N, 3, 3) float64 copy of the elastic Fe, ``F[i, r, c]``."""
    def material_ids(self) -> npt.NDArray[np.uint32]:
        """(N,) uint32 copy: index into :attr:`material_names`."""
    def diagnostics(self) -> dict[str, Any]:
        """Energies (J), momentum, angular momentum, centre of mass, min det F."""
    def save_checkpoint(self) -> bytes:
        """The whole state; :meth:`restore` continues bit-identically."""
    def restore(self, bytes: bytes) -> None:
        """Restores a checkpoint of the same scene (unchanged state if rejected)."""
    def __reduce__(self) -> Tuple[Any, Tuple[str, str, Optional[int], bytes]]: ...

def run(
    scene: _Path,
    out: Optional[_Path] = None,
    *,
    threads: Optional[int] = None,
    checkpoint_every: Optional[float] = None,
    resume: Optional[_Path] = None,
    quiet: bool = True,
) -> dict[str, Any]:
    """``deform run SCENE --out OUT``: frames, ``series.csv``, ``summary.json``;
    returns the summary."""

def curves(
    model: str,
    params: Mapping[str, Union[float, str]],
    mode: str,
    stretches: Sequence[float],
    *,
    stress: str = "nominal",
    plugins: Sequence[_Path] = ...,
) -> _F64:
    """Homogeneous stress–stretch curve (``deform curves``): P11 (or σ11 with
    ``stress="cauchy"``), Pa, per stretch; NaN where the point has no solution."""

def materials() -> list[dict[str, Any]]:
    """The model catalogue (``deform materials``): elastic and plastic models with
    their parameter schemas."""

def _unpickle_simulation(
    text: str, origin: str, threads: Optional[int], checkpoint: bytes
) -> Simulation: ...
def _panic_for_tests(place: str) -> None: ...
