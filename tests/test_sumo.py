"""SUMO backend: network build and cache, World geometry, determinism, signals, ego robustness, error recovery."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
from pathlib import Path

import libsumo
import numpy as np
import pytest
import sumolib

from simbench.backends import sumo
from simbench.backends.sumo import EGO_ID, SumoBackend, build_network, load_network, network_file
from simbench.control import Control
from simbench.errors import UserError
from simbench.geometry import boxes_overlap
from simbench.scenario import load_scenario
from simbench.world import Command, EgoState, LaneType, Signal, World

REPO = Path(__file__).resolve().parent.parent
CONTROL = Control(accel=0.5, steer=0.02)


@pytest.fixture(scope="module", autouse=True)
def sumo_cache(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Build networks into a throw-away cache (inherited by subprocesses through the environment)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SIMBENCH_CACHE", str(tmp_path_factory.mktemp("cache")))
        yield


@pytest.fixture(scope="module")
def merge() -> SumoBackend:
    backend = SumoBackend(load_scenario("sumo-merge"))
    yield backend
    backend.close()


@pytest.fixture(scope="module")
def intersection() -> SumoBackend:
    backend = SumoBackend(load_scenario("sumo-intersection"))
    yield backend
    backend.close()


def fingerprint(world: World) -> np.ndarray:
    ego = world.ego
    agents = world.agents
    return np.concatenate(
        [
            [world.t, ego.x, ego.y, ego.heading, ego.speed],
            agents.ids,
            agents.xy.ravel(),
            agents.heading,
            agents.velocity.ravel(),
            agents.length,
            world.signals,
        ]
    )


def rollout(backend: SumoBackend, seed: int, steps: int = 50) -> list[np.ndarray]:
    worlds = [backend.reset(seed)]
    worlds += [backend.step(CONTROL) for _ in range(steps)]
    return [fingerprint(world) for world in worlds]


def digest(prints: list[np.ndarray]) -> str:
    return hashlib.sha256(b"".join(p.astype(np.float64).tobytes() for p in prints)).hexdigest()


@pytest.mark.parametrize("map_name", ["sumo-merge", "sumo-intersection", "sumo-crossing"])
def test_shipped_networks_are_used_without_netconvert(map_name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    def no_build(*args: object, **kwargs: object) -> None:
        raise AssertionError("netconvert ran although the shipped network matches its sources")

    monkeypatch.setattr(sumo.subprocess, "run", no_build)
    assert network_file(map_name) == sumo.NETWORK_DIR / map_name / f"{map_name}.net.xml"


@pytest.mark.parametrize("map_name", ["sumo-merge", "sumo-intersection", "sumo-crossing"])
def test_shipped_networks_are_what_netconvert_builds_from_their_sources(map_name: str, tmp_path: Path) -> None:
    if shutil.which(sumolib.checkBinary("netconvert")) is None:
        pytest.skip("netconvert is not installed (pip install 'simbench[sumo-build]')")
    build_network(map_name, tmp_path / "fresh.net.xml")
    shipped = sumo.NETWORK_DIR / map_name / f"{map_name}.net.xml"
    assert (tmp_path / "fresh.net.xml").read_text() == shipped.read_text(), (
        f"refresh it: python -c \"from simbench.backends.sumo import *; build_network('{map_name}', "
        f"NETWORK_DIR / '{map_name}' / '{map_name}.net.xml')\""
    )


@pytest.fixture
def edited_sources(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A copy of the network sources with sumo-intersection's nodes edited (a comment: same road, new digest)."""
    root = tmp_path / "networks"
    shutil.copytree(sumo.NETWORK_DIR, root)
    nodes = root / "sumo-intersection" / "intersection.nod.xml"
    nodes.write_text(nodes.read_text() + "<!-- edited -->\n")
    monkeypatch.setattr(sumo, "NETWORK_DIR", root)
    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_an_edited_network_is_built_once_into_the_cache(edited_sources: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    if shutil.which(sumolib.checkBinary("netconvert")) is None:
        pytest.skip("netconvert is not installed (pip install 'simbench[sumo-build]')")
    path = network_file("sumo-intersection")
    assert path.is_file() and path.is_relative_to(edited_sources)
    assert "<tlLogic" in path.read_text()
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary leftovers

    def no_rebuild(*args: object, **kwargs: object) -> None:
        raise AssertionError("netconvert ran although the network was cached")

    monkeypatch.setattr(sumo.subprocess, "run", no_rebuild)
    assert network_file("sumo-intersection") == path


def test_rebuilding_without_netconvert_names_the_extra(edited_sources: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sumo.sumolib, "checkBinary", lambda name: str(edited_sources / "no-such-netconvert"))
    with pytest.raises(UserError, match=r"pip install 'simbench\[sumo-build\]'"):
        network_file("sumo-intersection")


def test_lane_map_covers_the_network(merge: SumoBackend, intersection: SumoBackend) -> None:
    lanes = merge.lanes
    types = dict(zip(lanes.ids, lanes.types))
    assert types["ramp_0"] == types["hw_acc_0"] == LaneType.RAMP
    assert types["hw_acc_1"] == LaneType.ROAD and types[":merge_0_0"] == LaneType.JUNCTION
    ramp, via = lanes.ids.index("ramp_0"), lanes.ids.index(":merge_0_0")
    assert lanes.successors[ramp] == (via,) and lanes.successors[via] == (lanes.ids.index("hw_acc_0"),)
    # A left turn passes two internal lanes (it waits inside the junction).
    ids = intersection.lanes.ids
    left = next(i for i, lane in enumerate(ids) if lane == "s_in_1")
    chain = [ids[j] for j in intersection.lanes.successors[left]]
    assert any(lane.startswith(":center_") and intersection.lanes.successors[ids.index(lane)] for lane in chain)


@pytest.mark.parametrize("name", ["merge", "intersection"])
def test_world_geometry(name: str, request: pytest.FixtureRequest) -> None:
    backend: SumoBackend = request.getfixturevalue(name)
    world = backend.reset(4)
    assert len(world.agents) >= 10
    first_lane = world.route.lanes[0]
    assert world.lanes.lane_membership(world.ego.corners())[:, first_lane].all()
    front = world.ego.xy + 0.5 * world.ego.length * np.array([np.cos(world.ego.heading), np.sin(world.ego.heading)])
    np.testing.assert_allclose(libsumo.vehicle.getPosition(EGO_ID), front, atol=1e-6)
    for _ in range(40):
        assert world.lanes.on_drivable_area(world.agents.xy).all()
        # Each heading points along the lane the box centre is on (front bumper converted correctly).
        ahead = world.agents.xy + 1.0 * np.stack([np.cos(world.agents.heading), np.sin(world.agents.heading)], -1)
        assert world.lanes.on_drivable_area(ahead).mean() > 0.9
        world = backend.step(Control(0.0, 0.0))


def test_merge_route_and_intersection_commands(merge: SumoBackend, intersection: SumoBackend) -> None:
    route = merge.reset(0).route
    assert [merge.lanes.ids[i] for i in route.lanes] == [
        "ramp_0",
        ":merge_0_0",
        "hw_acc_0",
        ":lane_drop_0_0",
        "hw_out_0",
    ]
    assert route.command == Command.STRAIGHT
    exits = {Command.LEFT: "w_out", Command.STRAIGHT: "n_out", Command.RIGHT: "e_out"}
    seen = set()
    for seed in range(12):
        route = intersection.reset(seed).route
        assert intersection.lanes.ids[route.lanes[-1]].startswith(exits[route.command])
        seen.add(route.command)
    assert seen == set(Command)


def test_same_seed_same_worlds_across_resets_and_processes(merge: SumoBackend) -> None:
    first = rollout(merge, seed=7)
    second = rollout(merge, seed=7)
    assert len(first) == 51 and all(np.array_equal(a, b) for a, b in zip(first, second))
    code = (
        "from simbench.backends.sumo import SumoBackend; from simbench.scenario import load_scenario;"
        "import tests.test_sumo as t; b = SumoBackend(load_scenario('sumo-merge')); print(t.digest(t.rollout(b, 7)))"
    )
    fresh = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert fresh.stdout.strip() == digest(first)


def test_different_seed_different_traffic(merge: SumoBackend) -> None:
    a, b = merge.reset(1).agents, merge.reset(2).agents
    assert len(a) != len(b) or not np.allclose(a.xy, b.xy)


def test_signals_present_and_changing(intersection: SumoBackend) -> None:
    world = intersection.reset(0)
    ids = world.lanes.ids
    approaches = [ids.index(f"{arm}_in_{lane}") for arm in "nsew" for lane in (0, 1)]
    assert (world.signals[approaches] != Signal.NONE).all()
    others = np.setdiff1d(np.arange(len(ids)), approaches)
    assert (world.signals[others] == Signal.NONE).all()
    seen = {tuple(world.signals[approaches])}
    for _ in range(200):
        world = intersection.step(Control(-1.0, 0.0))
        seen.add(tuple(world.signals[approaches]))
    states = {int(s) for state in seen for s in state}
    assert len(seen) >= 3 and states == {Signal.GREEN, Signal.YELLOW, Signal.RED}


def test_ego_is_not_removed_when_hit(merge: SumoBackend) -> None:
    """With --collision.action none SUMO does not even detect the crash; the boxes must overlap anyway."""
    world = merge.reset(5)
    fast = np.nonzero((world.agents.speed > 20.0) & (world.agents.xy[:, 0] < -100.0))[0]
    victim = world.agents.ids[fast[np.argmax(world.agents.xy[fast, 0])]]
    row = int(np.nonzero(world.agents.ids == victim)[0][0])
    heading = float(world.agents.heading[row])
    direction = np.array([np.cos(heading), np.sin(heading)])
    stop = world.agents.xy[row] + 8.0 * direction  # just ahead of a car doing > 20 m/s: it cannot stop
    merge.ego = EgoState(float(stop[0]), float(stop[1]), heading, 0.0)
    hit = False
    for _ in range(30):
        world = merge.step(Control(-5.0, 0.0))
        assert EGO_ID in libsumo.vehicle.getIDList()
        np.testing.assert_allclose(world.ego.xy, stop, atol=1e-9)
        np.testing.assert_allclose(libsumo.vehicle.getPosition(EGO_ID), stop + 2.5 * direction, atol=1e-6)
        rows = np.nonzero(world.agents.ids == victim)[0]
        hit |= bool(len(rows) and boxes_overlap(world.ego.corners(), world.agents.corners()[rows[0]]))
    assert hit


def test_sumo_error_propagates_and_reset_recovers(merge: SumoBackend, monkeypatch: pytest.MonkeyPatch) -> None:
    expected = fingerprint(merge.reset(3))

    def broken_step(*args: object) -> None:
        raise libsumo.TraCIException("injected failure")

    monkeypatch.setattr(libsumo, "simulationStep", broken_step)
    with pytest.raises(libsumo.TraCIException, match="injected"):
        merge.step(CONTROL)
    monkeypatch.undo()
    with pytest.raises(RuntimeError):
        merge.step(CONTROL)  # the failed simulation is gone, not silently reused
    assert np.array_equal(fingerprint(merge.reset(3)), expected)

    libsumo.close()  # the simulation dies under the backend
    with pytest.raises(libsumo.FatalTraCIError):
        merge.step(CONTROL)
    assert np.array_equal(fingerprint(merge.reset(3)), expected)
    merge.step(CONTROL)


def test_one_simulation_per_process(merge: SumoBackend, intersection: SumoBackend) -> None:
    merge.reset(0)
    intersection.reset(0)
    with pytest.raises(RuntimeError, match="took over"):
        merge.step(CONTROL)
    intersection.step(CONTROL)


def test_sumo_crossing_makes_the_side_road_yield_to_the_main_road() -> None:
    """sumo-crossing's point: no signals; every link from the side road (where the ego starts) must yield
    ('m'), and the main road's straight links have right of way ('M')."""
    net = load_network("sumo-crossing").net
    assert not net.getTrafficLights()
    for side in ("s_in", "n_in"):
        links = net.getEdge(side).getOutgoing()
        assert {connection.getState() for target in links for connection in links[target]} == {"m"}
    for main, straight in (("e_in", "w_out"), ("w_in", "e_out")):
        connections = net.getEdge(main).getOutgoing()[net.getEdge(straight)]
        assert {connection.getState() for connection in connections} == {"M"}
