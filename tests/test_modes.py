"""The three evaluation settings: log-replay traffic, open loop, and results that keep them apart."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml
from test_scoring import two_lane_map

from agents.constant_velocity import ConstantVelocityAgent
from agents.planning import straight_plan
from simbench.agent import Agent, AgentInput
from simbench.backends.replay import ReplayBackend
from simbench.control import Plan
from simbench.errors import UserError
from simbench.runner import EpisodeRunner, Job, run_episode, trace_path
from simbench.scenario import load_scenario
from simbench.scoring import score_trace
from simbench.scoring.open_loop import score_open_loop, score_plan, score_plans
from simbench.trace import PLAN_FIELDS, STEP_FIELDS, Trace
from simbench.world import AgentKind, Agents, Command, EgoState, Route, World

SHORT = "tests/data/merge-short.yaml"
REPLAY = ("closed-loop", "replay")
OPEN_LOOP = ("open-loop", "replay")


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.fixture(scope="module")
def sumo_short(tmp_path_factory) -> str:
    """The signalized SUMO crossing, 6 s long: replayed signals as well as replayed traffic."""
    path = tmp_path_factory.mktemp("scenarios") / "sumo-crossing-short.yaml"
    data = load_scenario("sumo-intersection").to_dict() | {"name": "sumo-crossing-short", "duration_s": 6.0}
    path.write_text(yaml.safe_dump(data))
    return str(path)


def _played(job: Job, folder) -> tuple[dict, Trace]:
    record = run_episode(job, save_traces=str(folder))
    spec = load_scenario(job.scenario)
    return record, Trace.load(trace_path(folder, job.agent, spec.name, job.seed, job.mode, job.traffic))


@pytest.mark.parametrize("scenario", [SHORT, "sumo"])
def test_the_reference_replaying_its_own_log_reproduces_its_episode(scenario, sumo_short, tmp_path):
    scenario = sumo_short if scenario == "sumo" else scenario
    reactive, log = _played(Job("pdm-closed", scenario, 3), tmp_path)
    replayed, trace = _played(Job("pdm-closed", scenario, 3, *REPLAY), tmp_path)
    for name in STEP_FIELDS + PLAN_FIELDS[:2]:  # the same plans, into the same traffic, under the same signals
        np.testing.assert_array_equal(getattr(trace, name), getattr(log, name), err_msg=name)
    np.testing.assert_array_equal(trace.plan_modes, log.plan_modes)
    assert (replayed["mode"], replayed["traffic"]) == REPLAY and reactive["traffic"] == "reactive"
    for key in ("termination", "steps", "pdms", "nc", "ttc", "comfort", "ep", "progress_m"):
        assert replayed[key] == reactive[key], key


def test_open_loop_scores_the_experts_own_plans_without_error(tmp_path):
    record, trace = _played(Job("pdm-closed", SHORT, 3, *OPEN_LOOP), tmp_path)
    assert record["failure"] is None
    assert record["l2_1s"] == record["l2_2s"] == record["l2_3s"] == 0.0
    assert record["plan_collision"] == 0.0 and record["any_collision"] is False
    assert record["ep"] == 1.0  # its own plan's rollout is the reference rollout
    assert len(trace.plan_steps) == 12  # one plan every 0.5 s of the 6 s log


def test_open_loop_moves_the_ego_along_the_log_whatever_the_agent_plans(tmp_path):
    _, log = _played(Job("pdm-closed", SHORT, 3), tmp_path)
    record, trace = _played(Job("constant-velocity", SHORT, 3, *OPEN_LOOP), tmp_path)
    np.testing.assert_array_equal(trace.ego, log.ego)
    assert record["l2_3s"] > record["l2_1s"] > 0.0


def test_open_loop_refuses_a_policy_that_returns_controls(tmp_path):
    record = run_episode(Job("tests.agents_for_tests:NaNControlAgent", SHORT, 3, *OPEN_LOOP))
    assert record["failure"].startswith("invalid_action")


def test_a_setting_that_does_not_exist_is_refused():
    with pytest.raises(UserError, match="open-loop goes with --traffic replay"):
        Job("idm", SHORT, 0, "open-loop", "reactive")
    with pytest.raises(UserError, match="unknown mode"):
        Job("idm", SHORT, 0, "sideways")


# -- a hand-made log -------------------------------------------------------------------------------------


def _log(other_x: float, other_speed: float, frames: int = 41) -> Trace:
    """The logged ego drives lane 0 at 10 m/s from x = 10; one other vehicle in lane 0 at other_speed."""
    lanes = two_lane_map()
    route = Route.from_lanes(lanes, (0,), Command.STRAIGHT)
    worlds = []
    for step in range(frames):
        t = 0.1 * step
        other = Agents(
            ids=np.array([7]),
            xy=np.array([[other_x + other_speed * t, 0.0]]),
            heading=np.zeros(1),
            velocity=np.array([[other_speed, 0.0]]),
            length=np.array([5.0]),
            width=np.array([2.0]),
            kind=np.array([AgentKind.VEHICLE], np.int8),
        )
        ego = EgoState(x=10.0 + 10.0 * t, y=0.0, heading=0.0, speed=10.0)
        worlds.append(World(t, step, ego, other, lanes, route, np.full(2, -1, np.int8)))
    return Trace.from_worlds(worlds, [], {"dt": 0.1, "seed": 0})


class SlowAgent(Agent):
    """Plans 5 m/s: slower than the logged ego, so the replayed traffic behind catches up with it."""

    def act(self, observation: AgentInput) -> Plan:
        return straight_plan(5.0)


@pytest.mark.parametrize(
    "other_x, other_speed, agent, kind, at_fault, termination",
    [
        (50.0, 0.0, ConstantVelocityAgent(), "stopped_track", True, "at_fault_collision"),  # stopped in the lane
        (-2.0, 10.0, SlowAgent(), "rear", False, "log_end"),  # keeps the log's speed behind a slower ego
    ],
)
def test_replayed_agents_are_judged_by_the_closed_loop_fault_rules(
    other_x, other_speed, agent, kind, at_fault, termination
):
    spec = load_scenario(SHORT)
    replay = ReplayBackend(spec, _log(other_x, other_speed))
    trace = EpisodeRunner(agent, spec, replay=replay).run(0, {"agent": "test"})
    score = score_trace(trace, None)
    assert score.collision_types == [kind] and score.at_fault_collision is at_fault
    assert score.nc == (0.0 if at_fault else 1.0)
    assert trace.meta["termination"] == termination


def test_one_plan_against_a_hand_made_log():
    log = _log(other_x=200.0, other_speed=0.0)
    expert = straight_plan(10.0).poses
    same = score_plan(log, 0, expert, expert)
    assert (same.l2_1s, same.l2_3s, same.plan_collision, same.ep, same.nc) == (0.0, 0.0, 0.0, 1.0, 1.0)
    standing = score_plan(log, 0, straight_plan(0.0).poses, expert)
    assert standing.l2_1s == pytest.approx(10.0) and standing.l2_3s == pytest.approx(30.0)
    assert 0.0 < standing.ep < 0.5  # braking from 10 m/s still covers ~11 m of the expert's 40
    blocked = _log(other_x=35.0, other_speed=0.0)  # the plan's pose at 2 s (x = 30) overlaps it
    assert score_plan(blocked, 0, expert, expert).plan_collision == 1.0


def test_open_loop_extended_comfort_is_per_pair_of_consecutive_plans():
    """Nine plans 0.5 s apart on an 8 s log; the expert cruises, the agent too, but plan 3 brakes at 2 m/s2.
    Each plan is driven from the logged state, so only the two pairs with plan 3 disagree."""
    log = _log(other_x=500.0, other_speed=0.0, frames=81)
    log.plan_steps = np.arange(0, 45, 5)
    log.plan_poses = np.stack([straight_plan(10.0).poses] * len(log.plan_steps))
    t = np.arange(1, 9) * 0.5
    braking = np.stack([10.0 * t - t**2, np.zeros(8), np.zeros(8)], -1)
    trace = dataclasses.replace(log, plan_poses=np.where(np.arange(9)[:, None, None] == 3, braking, log.plan_poses))
    trace.plan_latency_ms = np.zeros(9)
    plans = score_plans(trace, log)
    assert [p.ec for p in plans] == [None, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]
    first = plans[0]  # no previous plan: EPDMS without EC, over the weights 5 + 5 + 2 + 2
    weighted = 5 * first.ttc + 5 * first.ep + 2 * first.lane_keeping + 2 * first.comfort
    assert first.epdms == pytest.approx(first.nc * first.dac * first.tlc * weighted / 14)
    assert plans[3].epdms < plans[3].pdms  # its EC of 0 costs it 2 of 16
    episode = score_open_loop(trace, log, plans)
    assert episode.ec == pytest.approx(6 / 8)  # the per-plan mean, over the plans that have a pair
    assert episode.epdms == pytest.approx(np.mean([p.epdms for p in plans]))
