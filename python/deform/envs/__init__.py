"""Gymnasium environments on deform scenes (``pip install deform[envs]``).

* :class:`PinchLift` (``"deform/PinchLift-v0"``): pinch the dough ball with two
  fingers and lift it;
* :class:`Stretch` (``"deform/Stretch-v0"``): stretch a rubber band with two pegs to
  a target width;
* :func:`make_vec`: N of them in parallel worker processes.

Both use coarse scenes shipped with the package (about 2,500 particles), so an
episode costs about a second of CPU. Actions are tool velocities, observations
tool wrenches, tool poses, the object's centre of mass and a fixed-size point
sample (:class:`deform.envs.base.DeformEnv`); the rewards are documented on each
class. ``reset(seed=...)`` is reproducible bit for bit.

>>> import gymnasium as gym, deform.envs
>>> env = gym.make("deform/PinchLift-v0")
>>> obs, info = env.reset(seed=0)
"""

from __future__ import annotations

import gymnasium as gym

from .base import DeformEnv
from .pinch_lift import PinchLift
from .stretch import Stretch
from .vector import make_vec

__all__ = ["DeformEnv", "PinchLift", "Stretch", "make_vec"]

for _id, _entry in (
    ("deform/PinchLift-v0", "deform.envs.pinch_lift:PinchLift"),
    ("deform/Stretch-v0", "deform.envs.stretch:Stretch"),
):
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=_entry)
