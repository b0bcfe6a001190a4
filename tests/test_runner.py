"""Runner: failure isolation, input declaration, determinism across executors, traces."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from test_scoring import two_lane_map

from simbench.executors import iter_results
from simbench.runner import ClosedLoop, Job, run_episode
from simbench.scenario import load_scenario
from simbench.scoring.pdms import no_collision
from simbench.trace import Trace
from simbench.world import AgentKind, Agents, Command, EgoState, Route, World

SHORT = "tests/data/merge-short.yaml"


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.mark.parametrize(
    "agent, reason",
    [
        ("tests.agents_for_tests:RaisingAgent", "agent_error: RuntimeError: boom"),
        ("tests.agents_for_tests:NaNAgent", "invalid_action: plan contains NaN or inf"),
        ("tests.agents_for_tests:WrongShapeAgent", "invalid_action: plan poses must have shape (8, 3)"),
        ("tests.agents_for_tests:InfAgent", "invalid_action: plan contains NaN or inf"),
        ("tests.agents_for_tests:NaNControlAgent", "invalid_action: control contains NaN or inf"),
        ("tests.agents_for_tests:InfControlAgent", "invalid_action: control contains NaN or inf"),
    ],
)
def test_a_broken_agent_fails_only_its_episode(agent, reason):
    jobs = [Job(agent, SHORT, 0), Job("constant-velocity", SHORT, 0)]
    records = list(iter_results(jobs, workers=1, executor="serial"))
    broken, healthy = records
    assert broken["failure"].startswith(reason)
    assert broken["pdms"] == 0.0 and broken["termination"] == "failure"
    assert healthy["failure"] is None and healthy["steps"] > 0


def test_user_agent_gets_only_declared_inputs():
    record = run_episode(Job("tests.agents_for_tests:DuckTypedAgent", SHORT, 1))
    assert record["failure"] is None, record["failure"]
    assert record["steps"] > 0


def test_same_seed_same_scores_serial_and_process():
    jobs = [Job("idm", SHORT, seed) for seed in (0, 1)]
    serial = sorted(iter_results(jobs, workers=1, executor="serial"), key=lambda r: r["seed"])
    parallel = sorted(iter_results(jobs, workers=2, executor="process"), key=lambda r: r["seed"])
    for a, b in zip(serial, parallel, strict=True):
        for key in ("pdms", "nc", "dac", "ttc", "comfort", "ep", "progress_m", "steps"):
            assert a[key] == b[key], key


def test_saved_trace_rescores_identically(tmp_path):
    from simbench.scoring import score_trace

    record = run_episode(Job("pdm-closed", SHORT, 2), save_traces=str(tmp_path))
    trace = Trace.load(tmp_path / "pdm-closed" / "merge-short" / "seed2.npz")
    assert len(trace) == record["steps"] + 1
    assert score_trace(trace, record["reference_progress_m"]).pdms == record["pdms"]
    assert trace.plan_modes is not None and trace.plan_poses.shape[1:] == (8, 3)


def test_source_digest_follows_the_sources_only(tmp_path):
    from simbench.runner import source_digest

    (tmp_path / "simbench").mkdir()
    (tmp_path / "scenarios").mkdir()
    source = tmp_path / "simbench" / "tracker.py"
    source.write_text("GAIN = 1.0\n")
    (tmp_path / "scenarios" / "merge.yaml").write_text("duration: 10\n")
    before = source_digest(tmp_path)
    (tmp_path / "simbench" / "tracker.cpython-311.pyc").write_bytes(b"compiled")
    assert source_digest(tmp_path) == before  # build artefacts do not count
    source.write_text("GAIN = 2.0\n")
    assert source_digest(tmp_path) != before
    before = source_digest(tmp_path)
    (tmp_path / "agents" / "distilldrive").mkdir(parents=True)
    (tmp_path / "agents" / "distilldrive" / "student.py").write_text("WIDTH = 64\n")
    assert source_digest(tmp_path) == before  # a student's code: no reference episode runs it
    (tmp_path / "agents" / "pdm_closed.py").write_text("HORIZON = 4.0\n")
    assert source_digest(tmp_path) != before  # the expert's does


def test_a_reference_episode_runs_none_of_the_sources_its_digest_leaves_out(tmp_path, monkeypatch):
    """What REFERENCE_INDEPENDENT names must not run in a reference episode: importing the expert imports none of
    those agents, and the episode never draws a raster."""
    from simbench import runner
    from simbench.observe.bev import BevRenderer
    from simbench.scenario import load_scenario

    code = "import sys, agents.pdm_closed, simbench.runner; print(' '.join(sys.modules))"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    left_out = [p.removesuffix(".py").removesuffix("/").replace("/", ".") for p in runner.REFERENCE_INDEPENDENT]
    assert not [m for m in loaded if m.startswith("agents.") and m.startswith(tuple(left_out))]

    def no_raster(*args, **kwargs):
        raise AssertionError("the reference episode drew a BEV raster")

    monkeypatch.setattr(BevRenderer, "__call__", no_raster)
    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path))
    trace = runner._play_reference(load_scenario(SHORT), 1)
    assert trace.meta.get("failure") is None and len(trace) > 10


def test_reference_cache_is_keyed_by_code_version(monkeypatch):
    from simbench import runner
    from simbench.scenario import load_scenario

    spec = load_scenario(SHORT)
    monkeypatch.setattr(runner, "code_digest", lambda: "older-code")
    before = runner._reference_key(spec, 3)
    monkeypatch.setattr(runner, "code_digest", lambda: "newer-code")
    after = runner._reference_key(spec, 3)
    assert before != after and before.name == after.name == "3.json"


def _world(step: int, other_speed: float) -> World:
    """The ego in lane 0 at 10 m/s; a car level with it on the left, brushing it (0.2 m of overlap)."""
    lanes = two_lane_map()
    ego = EgoState(x=10.0 + step, y=0.0, heading=0.0, speed=10.0, length=5.0, width=2.0)
    agents = Agents(
        ids=np.array([7]),
        xy=np.array([[9.0 + step, 1.8]]),
        heading=np.zeros(1),
        velocity=np.array([[other_speed, 0.0]]),
        length=np.array([5.0]),
        width=np.array([2.0]),
        kind=np.array([AgentKind.VEHICLE], np.int8),
    )
    route = Route.from_lanes(lanes, (0,), Command.STRAIGHT)
    return World(t=0.1 * step, step=step, ego=ego, agents=agents, lanes=lanes, route=route, signals=np.zeros(2))


def test_the_episode_ends_where_nc_says_so():
    """First contact: a side-swipe that is not the ego's fault. Then the other car stops while still touching:
    judged anew that would be an at-fault 'stopped track' collision; judged at first contact (NC's rule) it
    is not. The runner must agree with NC and go on."""
    worlds = [_world(0, 10.0), _world(1, 0.0), _world(2, 0.0)]
    loop = ClosedLoop(load_scenario("highway"), frozenset())
    loop.contacts = set()
    assert [loop._first_contact_at_fault(w) for w in worlds] == [False, False, False]
    nc, collisions = no_collision(Trace.from_worlds(worlds, [], {"dt": 0.1}))
    assert nc == 1.0 and [c.kind.value for c in collisions] == ["lateral"]
    fresh = ClosedLoop(load_scenario("highway"), frozenset())
    fresh.contacts = set()
    assert fresh._first_contact_at_fault(worlds[1])  # the same contact seen first while stopped is at fault
