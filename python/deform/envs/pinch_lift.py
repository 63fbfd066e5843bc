"""Pinch-and-lift on the dough: two parallel fingers squeeze a dough ball resting on a
table and lift it."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import scene_path
from .base import DeformEnv


class PinchLift(DeformEnv):
    """Grip the 5 cm dough ball of ``pinch_coarse`` (2,448 particles) between the two
    fingers and lift it by ``lift_target`` (default 1 cm).

    Tools: ``left_finger``, ``right_finger`` (action: their velocities, up to
    ``max_speed`` = 0.5 m/s per axis; workspace: x within 10 mm of the ball's
    centre line to 4 mm outside the start, y from 2 mm above the table to 4 cm up,
    z ± 1 cm). Control period 5 ms (20 solver steps of 0.25 ms); an episode is at
    most ``max_episode_steps`` = 40 periods (0.2 s).

    **Reward** per period, with h the rise of the dough's centre of mass above its
    start (m) and a the action::

        r = (h_now - h_before) / lift_target  -  0.01 * mean(a**2)  [+ 1 on success]

    The first term sums over an episode to h_final / lift_target. The episode
    terminates with the +1 bonus once h ≥ ``lift_target``; a failed solver step ends
    it with reward -1. ``info`` carries ``lift`` (h, m) and ``grip_force`` (N, the
    mean of the fingers' squeezing forces along x, what the wrist sensors read).

    **Randomisation** at ``reset(seed)``: each finger starts up to 2 mm further
    out or in (uniform), and the point sample is drawn from the seed.
    """

    def __init__(
        self,
        *,
        lift_target: float = 0.01,
        max_episode_steps: int = 40,
        n_points: int = 64,
        threads: int | None = 1,
    ) -> None:
        cx = 0.08
        super().__init__(
            scene_path("pinch_coarse"),
            ["left_finger", "right_finger"],
            [
                ((0.040, 0.048, 0.07), (cx - 0.010, 0.088, 0.09)),
                ((cx + 0.010, 0.048, 0.07), (0.120, 0.088, 0.09)),
            ],
            max_speed=0.5,
            control_dt=0.005,
            max_episode_steps=max_episode_steps,
            n_points=n_points,
            threads=threads,
        )
        self.lift_target = float(lift_target)
        self._com0 = 0.0
        self._h = 0.0

    def _randomize(self) -> None:
        for name, sign in (("left_finger", -1.0), ("right_finger", 1.0)):
            self._shift_tool(name, (sign * self.np_random.uniform(-0.002, 0.002), 0.0, 0.0))

    def _start(self) -> None:
        self._com0 = float(self.sim.diagnostics()["center_of_mass"][1])
        self._h = 0.0

    def _reward(self, action: np.ndarray) -> tuple[float, bool, dict[str, Any]]:
        h = float(self.sim.diagnostics()["center_of_mass"][1]) - self._com0
        reward = (h - self._h) / self.lift_target - 0.01 * float(np.mean(action**2))
        self._h = h
        success = h >= self.lift_target
        if success:
            reward += 1.0
        fl, _ = self.sim.tool_wrench("left_finger")
        fr, _ = self.sim.tool_wrench("right_finger")
        info = {"lift": h, "grip_force": 0.5 * (float(fr[0]) - float(fl[0])), "success": success}
        return reward, success, info
