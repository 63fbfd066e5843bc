"""The gymnasium environments: gymnasium's checker, reproducible resets, a scripted
grasp that lifts the dough, a stretch that stretches, and the vectorised env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import deform.envs
from deform.envs import PinchLift, Stretch


@pytest.mark.parametrize("cls", [PinchLift, Stretch])
def test_gymnasium_env_checker_passes(cls):
    env = cls(max_episode_steps=4)
    check_env(env, skip_render_check=True)


def rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return out, rewards


def same(a, b):
    return all(np.array_equal(x[k], y[k]) for x, y in zip(a, b) for k in x)


def test_reset_with_a_seed_is_reproducible():
    env = PinchLift()
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, size=(5, 6)).astype(np.float32)
    o1, r1 = rollout(env, 7, actions)
    o2, r2 = rollout(env, 7, actions)
    assert same(o1, o2) and r1 == r2
    o3, _ = rollout(env, 8, actions)
    assert not np.array_equal(o1[0]["points"], o3[0]["points"])
    assert not np.array_equal(o1[0]["poses"], o3[0]["poses"])


def test_a_scripted_grasp_lifts_the_dough():
    # Close 15 mm per finger at 0.5 m/s, then lift at 0.2 m/s while still squeezing
    # at 0.05 m/s (the plastic dough relaxes: without the squeeze the fingers slide).
    env = PinchLift()
    env.reset(seed=0)
    close = np.array([1, 0, 0, -1, 0, 0], dtype=np.float32)
    lift = np.array([0.1, 0.4, 0, -0.1, 0.4, 0], dtype=np.float32)
    grips, total, info = [], 0.0, {}
    for k in range(40):
        _, r, term, trunc, info = env.step(close if k < 6 else lift)
        grips.append(info["grip_force"])
        total += r
        if term or trunc:
            break
    assert term and info["success"]  # the centre of mass rose by lift_target
    assert info["lift"] >= env.lift_target
    assert max(grips) > 0.5  # N: the wrist sensors feel the squeeze
    assert total > 1.5  # the rise term (about 1) plus the success bonus


def test_stretching_the_band_raises_tension_and_reward():
    env = Stretch()
    env.reset(seed=0)
    apart = np.array([-1, 0, 0, 1, 0, 0], dtype=np.float32)  # 0.2 m/s outwards each
    infos, rewards = [], []
    for _ in range(12):
        _, r, _, _, info = env.step(apart)
        infos.append(info)
        rewards.append(r)
    assert infos[-1]["stretch"] > 1.1
    assert infos[-1]["tension"] > 0.0
    assert rewards[-1] > rewards[0]


def test_registered_ids_and_vector_env_match_single_envs():
    env = gym.make("deform/PinchLift-v0")
    assert isinstance(env.unwrapped, PinchLift)
    actions = np.random.default_rng(3).uniform(-1, 1, size=(3, 2, 6)).astype(np.float32)
    vec = deform.envs.make_vec("deform/PinchLift-v0", 2)
    try:
        obs, _ = vec.reset(seed=10)
        vec_obs = [obs]
        for a in actions:
            obs, *_ = vec.step(a)
            vec_obs.append(obs)
    finally:
        vec.close()
    for k in range(2):
        single, _ = rollout(PinchLift(), 10 + k, actions[:, k])
        for t, o in enumerate(single):
            for key in o:
                assert np.array_equal(vec_obs[t][key][k], o[key]), (k, t, key)
