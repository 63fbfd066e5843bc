"""The part the deform environments share: a :class:`deform.Simulation` stepped by a
fixed control period, tools driven by velocity commands inside a workspace box,
and the observation every task gets."""

from __future__ import annotations

from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .._deform import Simulation, StepError

Box3 = tuple[tuple[float, float, float], tuple[float, float, float]]


class DeformEnv(gym.Env):
    """A gymnasium environment on a deform scene.

    **Action**: a float32 array of shape ``(len(tools) * 3,)`` in [-1, 1]: the linear
    velocity of each tool in units of ``max_speed`` (m/s), tool after tool (x, y, z).
    It is held for one control period (``control_dt`` s of simulated time, several
    solver steps). A command that would take a tool outside its workspace box is
    reduced along that axis so the tool stops at the box face.

    **Observation** (a ``Dict`` of float32 arrays):

    * ``wrenches`` ``(n_tools, 6)``: force (N) and torque (N m) the material exerts
      on each tool during the last solver step, what a wrist sensor reads;
    * ``poses`` ``(n_tools, 6)``: each tool's position (m) and rotation vector (rad);
    * ``com`` ``(3,)``: the object's centre of mass (m);
    * ``points`` ``(n_points, 3)``: positions (m) of a fixed sample of particles,
      drawn without replacement at ``reset`` from the episode's seed.

    ``reset(seed=s)`` restores the scene's initial state (a checkpoint taken at
    construction), then applies the task's seeded randomisation: the same seed gives
    the same episode bit for bit. Subclasses define the reward (``_reward``) and the
    randomisation (``_randomize``).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        scene: str,
        tools: Sequence[str],
        workspace: Sequence[Box3],
        *,
        max_speed: float,
        control_dt: float,
        max_episode_steps: int,
        n_points: int,
        threads: int | None = 1,
    ) -> None:
        super().__init__()
        self.sim = Simulation(scene, threads=threads)
        self.tools = list(tools)
        self.workspace = np.asarray(workspace, dtype=np.float64)
        self.max_speed = float(max_speed)
        self.control_dt = float(control_dt)
        self.max_episode_steps = int(max_episode_steps)
        self.n_points = int(n_points)
        if self.n_points > self.sim.particle_count:
            raise ValueError(
                f"n_points = {n_points} but the scene has {self.sim.particle_count} particles"
            )
        self._initial = self.sim.save_checkpoint()
        n = len(self.tools)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3 * n,), dtype=np.float32)
        inf = np.inf
        self.observation_space = spaces.Dict(
            {
                "wrenches": spaces.Box(-inf, inf, shape=(n, 6), dtype=np.float32),
                "poses": spaces.Box(-inf, inf, shape=(n, 6), dtype=np.float32),
                "com": spaces.Box(-inf, inf, shape=(3,), dtype=np.float32),
                "points": spaces.Box(-inf, inf, shape=(self.n_points, 3), dtype=np.float32),
            }
        )
        self._points = np.arange(self.n_points)
        self._elapsed = 0

    # -- what a task defines --------------------------------------------------------

    def _randomize(self) -> None:
        """Seeded changes to the initial state (use ``self.np_random``)."""

    def _reward(self, action: np.ndarray) -> tuple[float, bool, dict[str, Any]]:
        """(reward, terminated, info) after a control period."""
        raise NotImplementedError

    def _start(self) -> None:
        """Called at the end of ``reset``: remember what the reward compares with."""

    # -- gymnasium API --------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.sim.restore(self._initial)
        n = self.sim.particle_count
        self._points = np.sort(self.np_random.choice(n, size=self.n_points, replace=False))
        self._randomize()
        self._elapsed = 0
        self._start()
        return self._observation(), {}

    def step(self, action):
        action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        velocities = action.reshape(len(self.tools), 3) * self.max_speed
        for name, v, (lo, hi) in zip(self.tools, velocities, self.workspace):
            p, _ = self.sim.tool_pose(name)
            # Stop at the workspace box: at most the distance to its face per period.
            v = np.clip(v, (lo - p) / self.control_dt, (hi - p) / self.control_dt)
            self.sim.set_tool_velocity(name, v.tolist())
        t_end = self.sim.time + self.control_dt
        try:
            while self.sim.time < t_end - 1e-12:
                self.sim.step()
        except StepError as e:
            # The solver refused the state (e.g. a tool crushed the material): end the
            # episode with a penalty; reset() restores the initial state.
            self._elapsed += 1
            return self._observation(), -1.0, True, False, {"error": str(e)}
        self._elapsed += 1
        reward, terminated, info = self._reward(action)
        truncated = (not terminated) and self._elapsed >= self.max_episode_steps
        return self._observation(), float(reward), bool(terminated), bool(truncated), info

    # -- helpers --------------------------------------------------------------------

    def _observation(self) -> dict[str, np.ndarray]:
        wrenches = np.empty((len(self.tools), 6))
        poses = np.empty((len(self.tools), 6))
        for k, name in enumerate(self.tools):
            f, t = self.sim.tool_wrench(name)
            wrenches[k, :3], wrenches[k, 3:] = f, t
            p, r = self.sim.tool_pose(name)
            poses[k, :3], poses[k, 3:] = p, r
        positions = self.sim.positions()
        return {
            "wrenches": wrenches.astype(np.float32),
            "poses": poses.astype(np.float32),
            "com": np.asarray(self.sim.diagnostics()["center_of_mass"], dtype=np.float32),
            "points": positions[self._points].astype(np.float32),
        }

    def _shift_tool(self, name: str, offset: Sequence[float]) -> None:
        """Moves a tool by ``offset`` (m) from its current position and holds it."""
        p, r = self.sim.tool_pose(name)
        self.sim.set_tool_pose(name, (p + np.asarray(offset)).tolist(), r.tolist())
