"""Gymnasium envs: registration and gymnasium's own env checker in every observation / action mode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from simbench.envs import register_envs


def test_one_env_per_scenario():
    ids = register_envs()
    assert "simbench/Merge-v0" in ids and "simbench/SumoMerge-v0" in ids and len(ids) == len(set(ids))


FAST_ENVS = ("simbench/Merge-v0", "simbench/SumoMerge-v0")  # one per backend by default; CI runs the rest (slow)


@pytest.mark.parametrize("observation", ["structured", "bev", "dict"])
@pytest.mark.parametrize(
    "env_name", [name if name in FAST_ENVS else pytest.param(name, marks=pytest.mark.slow) for name in register_envs()]
)
def test_check_env(env_name, observation):
    """gymnasium's checker in every observation mode; stable-baselines3's in the modes a policy trains on."""
    env = gym.make(env_name, observation=observation)
    check_env(env.unwrapped, skip_render_check=True)
    if observation != "dict":
        sb3_check_env(env.unwrapped, warn=False)


def test_reset_seed_is_deterministic_and_control_actions_move_the_ego():
    env = gym.make("simbench/Highway-v0", observation="structured", action="control")
    first, _ = env.reset(seed=3)
    again, _ = env.reset(seed=3)
    np.testing.assert_array_equal(first["agents"], again["agents"])
    speed0 = float(first["status"][6])
    obs, reward, *_ = env.step(np.array([2.0, 0.0], np.float32))
    assert float(obs["status"][6]) > speed0
    assert 0.0 <= reward <= 1.0
