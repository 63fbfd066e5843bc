"""N environments stepped in parallel: gymnasium's ``AsyncVectorEnv``, one process per
environment, each simulation on one thread."""

from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym


def make_vec(env_id: str, num_envs: int, *, context: str = "spawn", **kwargs: Any) -> gym.vector.VectorEnv:
    """``num_envs`` copies of ``env_id`` (e.g. ``"deform/PinchLift-v0"``) in as many
    worker processes (``gymnasium.vector.AsyncVectorEnv``). Each simulation uses one
    thread (``threads=1``), so N environments keep N cores busy. ``kwargs`` go to the
    environment's constructor. ``reset(seed=s)`` seeds environment k with ``s + k``
    (gymnasium's convention), so a vector run is reproducible and environment k
    follows exactly the single environment reset with ``seed=s + k``.

    ``context``: the multiprocessing start method; ``"spawn"`` (default) starts
    clean interpreters, which is safe with the solver's worker threads.
    """
    kwargs.setdefault("threads", 1)
    make = functools.partial(_make, env_id, **kwargs)
    return gym.vector.AsyncVectorEnv([make] * num_envs, context=context)


def _make(env_id: str, **kwargs: Any) -> gym.Env:
    # Runs in the worker: unpickling this function imported deform.envs, which
    # registered the ids.
    return gym.make(env_id, **kwargs)
