"""Every ClosedLoop / SimbenchEnv owns its simulator: envs in one process do not share a simulation (DummyVecEnv
once trained on corrupted data), the runner still reuses its own across a worker's episodes, and a second live
SUMO simulation (libsumo runs one per process) is refused with the way out."""

from __future__ import annotations

import numpy as np
import pytest

from simbench.envs import SimbenchEnv
from simbench.errors import UserError
from simbench.runner import ClosedLoop, Job, run_episode, worker_loop
from simbench.scenario import load_scenario

SHORT = "tests/data/merge-short.yaml"
ACTIONS = [np.array([a, s], np.float32) for a, s in ((1.0, 0.0), (-2.0, 0.02), (0.5, -0.02), (0.0, 0.0))] * 2


def _observations(env: SimbenchEnv, seed: int):
    obs, _ = env.reset(seed=seed)
    yield obs
    for action in ACTIONS:
        obs, *_ = env.step(action)
        yield obs


def _assert_same(first: list[dict], second: list[dict]) -> None:
    assert len(first) == len(second)
    for a, b in zip(first, second):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize(
    "scenarios",
    [("merge", "merge"), ("highway", "merge"), ("intersection", "highway"), ("intersection", "merge")],
)
def test_two_envs_stepped_alternately_match_their_solo_runs_bit_for_bit(scenarios):
    envs = [SimbenchEnv(name, observation="structured", action="control") for name in scenarios]
    together: list[list[dict]] = [[], []]
    for pair in zip(_observations(envs[0], 1), _observations(envs[1], 2)):
        for k, obs in enumerate(pair):
            together[k].append(obs)
    assert envs[0].loop.backend is not envs[1].loop.backend
    for env in envs:
        env.close()
    for k, (name, seed) in enumerate(zip(scenarios, (1, 2))):
        solo = SimbenchEnv(name, observation="structured", action="control")
        _assert_same(together[k], list(_observations(solo, seed)))
        solo.close()


def test_the_runner_reuses_its_simulator_across_episodes_and_a_new_loop_builds_its_own(tmp_path, monkeypatch):
    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path))
    spec = load_scenario(SHORT)
    assert run_episode(Job("idm", SHORT, 0))["failure"] is None
    backend = worker_loop(spec, frozenset({"status"})).backend
    assert backend is not None
    assert run_episode(Job("constant-velocity", SHORT, 1))["failure"] is None
    assert worker_loop(spec, frozenset({"status"})).backend is backend
    own = ClosedLoop(spec, frozenset({"status"}))
    own.reset(0)
    assert own.backend is not backend
    own.close()
    assert own.backend is None


def test_a_second_live_sumo_simulation_is_refused_naming_subprocvecenv():
    first, second = SimbenchEnv("sumo-merge"), SimbenchEnv("sumo-merge")
    first.reset(seed=0)
    with pytest.raises(UserError, match="SubprocVecEnv"):
        second.reset(seed=0)
    first.close()
    obs, _ = second.reset(seed=0)  # the first has released libsumo
    assert second.observation_space.contains(obs)
    second.close()


def test_episodes_on_a_reused_loop_score_as_on_fresh_ones(tmp_path, monkeypatch):
    """The runner's worker reuses one loop across episodes (sumo-intersection draws its route per seed): the
    teacher, which reads the structured scene, must drive each episode as in a fresh process."""
    import simbench.runner as runner

    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path))
    seeds = range(1000, 1004)
    reused = [run_episode(Job("teacher", "sumo-intersection", seed)) for seed in seeds]
    fresh = []
    for seed in seeds:
        monkeypatch.setattr(runner, "_WORKER_LOOP", None)
        fresh.append(run_episode(Job("teacher", "sumo-intersection", seed)))
    for a, b in zip(reused, fresh):
        assert (a["seed"], a["steps"], a["pdms"], a["progress_m"]) == (
            b["seed"],
            b["steps"],
            b["pdms"],
            b["progress_m"],
        )


def test_an_intersection_leaves_no_idm_values_on_the_vehicle_class_the_next_scene_drives() -> None:
    """intersection-v0 sets its jam distance and accelerations on its traffic's class: intersection-dense on
    AggressiveVehicle, which merge-dense drives too. The next scene's reset restores highway-env's values."""
    from highway_env.vehicle.behavior import AggressiveVehicle, IDMVehicle

    from simbench.backends.highway import HighwayBackend

    HighwayBackend(load_scenario("intersection-dense")).reset(0)
    assert "DISTANCE_WANTED" in vars(AggressiveVehicle)  # what the intersection set
    HighwayBackend(load_scenario("merge-dense")).reset(0)
    assert not {"DISTANCE_WANTED", "COMFORT_ACC_MAX", "COMFORT_ACC_MIN"} & set(vars(AggressiveVehicle))
    assert (IDMVehicle.DISTANCE_WANTED, IDMVehicle.COMFORT_ACC_MAX) == (10.0, 3.0)  # highway-env's own
