"""Stretch on the rubber band: two pegs inside a band pull it to a target width."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import scene_path
from .base import DeformEnv


class Stretch(DeformEnv):
    """Stretch the rubber band of ``band_coarse`` (a torus of 3 cm centre-line radius
    in the x-z plane, 2,720 particles) with the two pegs inside it until its width
    along x is ``target`` (default 1.3) times the width at rest.

    Tools: ``left_peg``, ``right_peg`` (vertical cylinders; action: their velocities,
    up to ``max_speed`` = 0.2 m/s per axis; workspace: x on their own side of the
    band's centre, 4 mm from it to 4 mm inside the domain, y ± 5 mm, z ± 1 cm).
    Control period 5 ms; at most ``max_episode_steps`` = 40 periods (0.2 s).

    **Reward** per period, with λ the band's current width over its rest width (from
    all particles' x extent) and a the action::

        r = -|λ - target|  -  0.01 * mean(a**2)

    There is no terminal state (the task is to reach and hold the width); a failed
    solver step ends the episode with reward -1. ``info`` carries ``stretch`` (λ) and
    ``tension`` (N: the mean of the pegs' inward pull along x, from their sensors).

    **Randomisation** at ``reset(seed)``: each peg starts up to 1 mm off its scene
    position along x (uniform), and the point sample is drawn from the seed.
    """

    def __init__(
        self,
        *,
        target: float = 1.3,
        max_episode_steps: int = 40,
        n_points: int = 64,
        threads: int | None = 1,
    ) -> None:
        cx = 0.1
        super().__init__(
            scene_path("band_coarse"),
            ["left_peg", "right_peg"],
            [
                ((0.004, 0.025, 0.05), (cx - 0.004, 0.035, 0.07)),
                ((cx + 0.004, 0.025, 0.05), (0.196, 0.035, 0.07)),
            ],
            max_speed=0.2,
            control_dt=0.005,
            max_episode_steps=max_episode_steps,
            n_points=n_points,
            threads=threads,
        )
        self.target = float(target)
        x = self.sim.positions()[:, 0]
        self._width0 = float(x.max() - x.min())

    def _randomize(self) -> None:
        for name in ("left_peg", "right_peg"):
            self._shift_tool(name, (self.np_random.uniform(-0.001, 0.001), 0.0, 0.0))

    def _reward(self, action: np.ndarray) -> tuple[float, bool, dict[str, Any]]:
        x = self.sim.positions()[:, 0]
        stretch = float(x.max() - x.min()) / self._width0
        reward = -abs(stretch - self.target) - 0.01 * float(np.mean(action**2))
        fl, _ = self.sim.tool_wrench("left_peg")
        fr, _ = self.sim.tool_wrench("right_peg")
        info = {"stretch": stretch, "tension": 0.5 * (float(fl[0]) - float(fr[0]))}
        return reward, False, info
