"""Gymnasium envs: registration and gymnasium's own env checker in every observation / action mode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from simbench.envs import OBSERVATIONS, SimbenchEnv, register_envs
from simbench.observe.bev import BevConfig
from simbench.runner import reference_log
from simbench.scenario import load_scenario


def test_one_env_per_scenario():
    ids = register_envs()
    assert "simbench/Merge-v0" in ids and "simbench/SumoMerge-v0" in ids and len(ids) == len(set(ids))


FAST_ENVS = ("simbench/Merge-v0", "simbench/SumoMerge-v0")  # one per backend by default; CI runs the rest (slow)


@pytest.mark.parametrize("observation", OBSERVATIONS)
@pytest.mark.parametrize(
    "env_name", [name if name in FAST_ENVS else pytest.param(name, marks=pytest.mark.slow) for name in register_envs()]
)
def test_check_env(env_name, observation):
    """gymnasium's checker in every observation mode; stable-baselines3's in the modes a policy trains on."""
    env = gym.make(env_name, observation=observation, score=False)  # the score (a reference run) is tested below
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


def test_bev_status_carries_what_the_student_sees():
    env = SimbenchEnv("merge", observation="bev+status", action="control")
    obs, _ = env.reset(seed=1)
    assert obs["bev"].shape == (11, 128, 128) and obs["bev"].dtype == np.uint8
    assert obs["status"].shape == (10,) and obs["status"][6] > 0 and obs["command"] in (0, 1, 2)
    env.close()
    student_raster = BevConfig(96, 0.75, 0.27)
    env = SimbenchEnv("merge", observation="bev+status", action="control", bev=student_raster)
    obs, _ = env.reset(seed=1)
    assert obs["bev"].shape == (11, 96, 96) and env.observation_space["bev"].shape == (11, 96, 96)
    env.close()


def test_the_last_step_carries_the_episode_score_and_close_releases_the_simulator(tmp_path, monkeypatch):
    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path))
    env = SimbenchEnv("tests/data/merge-short.yaml", action="control")
    env.reset(seed=0)
    infos = []
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(np.array([0.0, 0.0], np.float32))
        infos.append(info)
        done = terminated or truncated
    assert all("score" not in info for info in infos[:-1])
    score = infos[-1]["score"]
    assert 0.0 <= score["pdms"] <= 1.0 and score["reference_progress_m"] > 50.0 and score["failure"] is None
    assert env.loop.backend is not None
    env.close()
    assert env.loop.backend is None


SHORT = "tests/data/merge-short.yaml"


def _play(env: SimbenchEnv, seed: int, accel: float) -> tuple[list, list[float], dict]:
    """One episode at a constant acceleration: (observations, rewards, the last step's info)."""
    observation, _ = env.reset(seed=seed)
    observations, rewards, done = [observation], [], False
    while not done:
        observation, reward, terminated, truncated, info = env.step(np.array([accel, 0.0], np.float32))
        observations.append(observation)
        rewards.append(reward)
        done = terminated or truncated
    return observations, rewards, info


def test_replay_traffic_follows_the_log_whatever_the_ego_does(tmp_path, monkeypatch):
    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path))
    env = gym.make("simbench/Merge-v0", traffic="replay").unwrapped  # the registered ids take it too
    assert env.traffic == "replay"
    env = SimbenchEnv(SHORT, action="control", traffic="replay")
    first, rewards, info = _play(env, 0, 1.0)
    again, rewards_again, _ = _play(env, 0, 1.0)  # reset(seed=...) replays the same log: the same episode
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a["agents"], b["agents"])
    assert rewards == rewards_again and 0.0 <= info["score"]["pdms"] <= 1.0
    _play(env, 0, -3.0)  # the ego brakes to a stop; the others drive on as logged
    trace, log = env.loop.trace({}), reference_log(load_scenario(SHORT), 0)
    assert np.abs(trace.ego[-1, :2] - log.ego[len(trace) - 1, :2]).max() > 10.0
    for k in range(len(trace)):
        n = int(trace.agent_valid[k].sum())
        assert n == int(log.agent_valid[k].sum())
        np.testing.assert_array_equal(trace.agent_xy[k, :n], log.agent_xy[k, :n])
    env.close()


@pytest.mark.parametrize(
    ("setting", "message"),
    [({"mode": "open-loop"}, "open loop does not fit a Gymnasium env"), ({"traffic": "frozen"}, "unknown traffic")],
)
def test_open_loop_and_unknown_traffic_are_refused(setting, message):
    with pytest.raises(ValueError, match=message):
        SimbenchEnv(SHORT, **setting)
