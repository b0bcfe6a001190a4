"""The fast road (simbench.backends.fast_road) must leave every highway-env episode unchanged, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from highway_env.road.regulation import RegulatedRoad
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.kinematics import Vehicle
from highway_env.vehicle.objects import Obstacle

from simbench.backends.fast_road import FastIDMVehicle, FastRegulatedRoad, FastRoad, FastRoadNetwork
from simbench.backends.highway import HarnessEgo, HighwayBackend
from simbench.control import Control
from simbench.scenario import load_scenario

SCENARIOS = ["highway", "merge", "roundabout", "intersection"]


def _backend(scenario: str, fast: bool) -> HighwayBackend:
    backend = HighwayBackend(load_scenario(scenario))
    backend.env.fast_road = fast
    return backend


def _state(backend: HighwayBackend) -> list[tuple]:
    """Everything the traffic model decides, for every vehicle and object in road order."""
    road = backend.road
    return [
        (
            next(c for c in type(v).__mro__ if c.__module__.startswith("highway_env")).__name__,
            v.position.tobytes(),
            float(v.heading),
            float(v.speed),
            v.lane_index,
            getattr(v, "target_lane_index", None),
            bool(v.crashed),
            float(getattr(v, "target_speed", 0.0)),
        )
        for v in road.vehicles + road.objects
    ]


def _add_obstacles(backend: HighwayBackend) -> None:
    """Stalled cars ahead on the highway, so that traffic brakes for, swerves around and hits road objects."""
    road, x = backend.road, backend.ego.x
    for lane, ahead in ((0, 80.0), (1, 150.0), (2, 220.0), (3, 60.0)):
        road.objects.append(Obstacle(road, road.network.get_lane(("0", "1", lane)).position(x + ahead, 0.0)))


def _control(step: int) -> Control:
    """A weaving, speed-changing ego, so that traffic reacts to it (lane changes, yielding, crashes)."""
    return Control(accel=2.0 * np.sin(0.05 * step), steer=0.03 * np.sin(0.1 * step))


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_fast_road_reproduces_highway_env(scenario: str) -> None:
    fast, plain = _backend(scenario, True), _backend(scenario, False)
    for seed in (3, 11):
        fast.reset(seed)
        plain.reset(seed)
        if scenario == "highway":
            _add_obstacles(fast)
            _add_obstacles(plain)
        assert type(fast.road) in (FastRoad, FastRegulatedRoad) and type(fast.road.network) is FastRoadNetwork
        assert type(plain.road) in (Road, RegulatedRoad) and type(plain.road.network) is RoadNetwork
        assert any(isinstance(v, FastIDMVehicle) for v in fast.road.vehicles)
        assert not any(isinstance(v, FastIDMVehicle) for v in plain.road.vehicles)
        assert _state(fast) == _state(plain)
        for step in range(150):
            fast.step(_control(step))
            plain.step(_control(step))
            assert _state(fast) == _state(plain), f"{scenario} seed {seed}: traffic differs at step {step + 1}"


def test_closest_lane_matches_a_full_scan() -> None:
    """The pruned closest-lane search returns highway-env's lane for positions all over every map."""
    rng = np.random.default_rng(0)
    for scenario in SCENARIOS:
        backend = _backend(scenario, True)
        backend.reset(0)
        network = backend.road.network
        xy = np.array([v.position for v in backend.road.vehicles])
        low, high = xy.min(axis=0) - 60.0, xy.max(axis=0) + 60.0
        for _ in range(300):
            position = rng.uniform(low, high)
            heading = rng.uniform(-np.pi, np.pi) if rng.uniform() < 0.8 else None
            assert network.get_closest_lane_index(position, heading) == RoadNetwork.get_closest_lane_index(
                network, position, heading
            )


def test_harness_ego_prediction_matches_highway_env() -> None:
    """HarnessEgo's shortcut equals highway-env's deep-copy-and-step prediction (the ego never moves by itself)."""
    backend = _backend("intersection", True)
    backend.reset(5)
    ego = backend.ego_vehicle
    assert isinstance(ego, HarnessEgo)
    times = np.arange(0.25, 3, 0.25)
    positions, headings = ego.predict_trajectory_constant_speed(times)
    expected_positions, expected_headings = Vehicle.predict_trajectory_constant_speed(ego, times)
    assert [p.tobytes() for p in positions] == [p.tobytes() for p in expected_positions]
    assert headings == expected_headings


def test_speed_envelope_matches_the_numpy_scalar_loop() -> None:
    """agents.planning's speed envelope, rewritten on Python floats for speed, gives the same bits."""
    from agents.planning import COMFORT_DECEL, MAX_LAT_ACCEL, _speed_envelope

    rng = np.random.default_rng(1)
    for _ in range(20):
        stations = np.cumsum(rng.uniform(0.2, 1.5, 300))
        headings = np.cumsum(rng.normal(0.0, 0.05, 300))
        limit, top = rng.uniform(5.0, 30.0), rng.uniform(5.0, 40.0)
        heading = np.unwrap(headings)
        curvature = np.abs(np.gradient(heading, stations + 1e-9 * np.arange(len(stations))))
        curvature = np.convolve(curvature, np.ones(5) / 5.0, mode="same")
        expected = np.minimum(min(limit, top), np.sqrt(MAX_LAT_ACCEL / np.maximum(curvature, 1e-6)))
        for i in range(len(expected) - 2, -1, -1):  # the original loop, on numpy scalars
            step = stations[i + 1] - stations[i]
            expected[i] = min(expected[i], np.sqrt(expected[i + 1] ** 2 + 2.0 * COMFORT_DECEL * step))
        assert _speed_envelope(stations, headings, limit, top).tobytes() == expected.tobytes()


def test_at_fault_check_broad_phase_changes_nothing() -> None:
    """The runner's bounding-circle shortcut agrees with classifying every agent, touching or not."""
    from simbench.runner import ClosedLoop
    from simbench.scenario import load_scenario
    from simbench.scoring import classify_collisions
    from simbench.trace import EGO_FIELDS

    backend = _backend("highway", True)
    backend.reset(3)
    road, ego = backend.road, backend.ego_vehicle
    road.vehicles.append(Vehicle(road, ego.position + np.array([40.0, 0.0]), ego.heading, 0.0))  # stalled car
    outcomes, loop = [], ClosedLoop(load_scenario("highway"), frozenset())
    for _ in range(30):
        world = backend.step(Control(accel=0.0, steer=0.0))
        agents = world.agents
        ego = np.array([getattr(world.ego, f) for f in EGO_FIELDS])
        fields = (agents.ids, agents.xy, agents.heading, agents.speed, agents.length, agents.width, agents.kind)
        collisions = classify_collisions(world.step, ego, *fields, world.lanes)
        expected = any(c.at_fault and not c.static_object for c in collisions)
        loop.contacts = set()  # judge every contact as a first one, as classifying them all does
        assert loop._first_contact_at_fault(world) == expected
        outcomes.append((bool(collisions), expected))
    assert (True, True) in outcomes and (False, False) in outcomes


def test_neighbour_index_breaks_ties_like_highway_env() -> None:
    """Vehicles at exactly the same longitudinal position, objects, a landmark and a car between lanes:
    the index picks the same front and rear vehicles as highway-env's scan, on every lane."""
    from highway_env.vehicle.objects import Landmark

    from simbench.backends.fast_road import _NeighbourIndex

    backend = _backend("highway", True)
    backend.reset(0)
    road = backend.road
    spots = [(0, 100.0), (0, 100.0), (0, 110.0), (0, 120.0), (0, 120.0), (0, 120.0), (1, 100.0), (1, 105.0)]
    spots += [(1, 105.0), (2, 100.0), (2, 130.0), (3, 90.0)]
    x0 = backend.ego.x
    for vehicle, (lane, s) in zip(road.vehicles, spots):
        vehicle.position = road.network.get_lane(("0", "1", lane)).position(x0 + s, 0.0)
        vehicle.on_state_update()
    road.vehicles[len(spots)].position = np.array([x0 + 115.0, 2.0])  # on the line between lanes 0 and 1
    road.vehicles[len(spots)].on_state_update()
    road.objects += [Obstacle(road, [x0 + 110.0, 4.0]), Obstacle(road, [x0 + 120.0, 0.0])]
    road.objects.append(Landmark(road, [x0 + 107.0, 4.0]))
    lanes = [None] + [("0", "1", i) for i in range(4)]
    vehicles = road.vehicles
    expected = {(i, lane): Road.neighbour_vehicles(road, v, lane) for i, v in enumerate(vehicles) for lane in lanes}
    road._neighbour_index = _NeighbourIndex(road.vehicles + road.objects)
    for (i, lane), (front, rear) in expected.items():
        got_front, got_rear = road.neighbour_vehicles(road.vehicles[i], lane)
        assert got_front is front and got_rear is rear, (i, lane)


def _crowd(rng: np.random.Generator, road: Road, n: int, spread: float) -> list[Vehicle]:
    """n vehicles (and their speeds, headings) packed within `spread` metres: pairs touch, nearly touch or not."""
    vehicles = []
    for _ in range(n):
        position = rng.uniform(-spread, spread, 2) * np.array([1.0, 0.3])
        vehicle = Vehicle(road, position, rng.uniform(-np.pi, np.pi), rng.uniform(-2.0, 30.0))
        vehicles.append(vehicle)
    return vehicles


def test_separating_axis_reject_only_skips_pairs_highway_env_leaves_alone() -> None:
    """Where _surely_apart skips a pair, highway-env's polygon test reports no overlap, now or next step;
    and it does skip most nearby pairs that do not touch (what makes it worth having)."""
    from simbench.backends.fast_road import _surely_apart

    rng = np.random.default_rng(2)
    backend = _backend("merge", True)
    backend.reset(0)
    road = backend.road
    skipped = touching = 0
    for _ in range(300):
        a, b = _crowd(rng, road, 2, 6.0)
        if rng.uniform() < 0.2:
            b = Obstacle(road, b.position, b.heading)
        for dt in (0.1, 1.0):
            intersecting, will_intersect, _ = a._is_colliding(b, dt)
            if _surely_apart(a, b, dt):
                skipped += 1
                assert not intersecting and not will_intersect
            touching += intersecting or will_intersect
    assert skipped > 150 and touching > 50


def test_sweep_and_prune_finds_the_all_pairs_candidates() -> None:
    """The sorted sweep returns exactly the vectorised all-pairs broad phase's pairs, in its order."""
    from simbench.backends.fast_road import _all_pairs_candidates, _collision_candidates

    rng = np.random.default_rng(3)
    backend = _backend("merge", True)
    backend.reset(0)
    road = backend.road
    found = 0
    for _ in range(200):
        vehicles = _crowd(rng, road, int(rng.integers(1, 15)), rng.uniform(5.0, 80.0))
        objects = [Obstacle(road, o.position) for o in _crowd(rng, road, int(rng.integers(0, 3)), 40.0)]
        expected = _all_pairs_candidates(vehicles, objects, 0.1)
        assert _collision_candidates(vehicles, objects, 0.1) == expected
        found += len(expected)
    vehicles[0].position = np.array([np.nan, 0.0])  # NaN: the vectorised rules (a candidate with everyone)
    assert _collision_candidates(vehicles, objects, 0.1) == _all_pairs_candidates(vehicles, objects, 0.1)
    assert found > 200


def test_an_unchanged_map_stays_the_same_object_and_changes_no_episode() -> None:
    """A reset that builds the same lane map and route as the episode before keeps the old objects (what is
    cached per map carries over); a changed map does not, and the episode is the one a fresh backend plays."""
    spec = load_scenario("merge")
    backend = HighwayBackend(spec)
    first, second = backend.reset(0), backend.reset(1)
    assert second.lanes is first.lanes and second.route is first.route
    fresh = HighwayBackend(spec)
    expected = fresh.reset(1)
    assert expected.lanes is not second.lanes
    for _ in range(30):
        world, expected = backend.step(Control(0.5, 0.01)), fresh.step(Control(0.5, 0.01))
        assert world.agents.xy.tobytes() == expected.agents.xy.tobytes() and world.ego == expected.ego
    motorway = HighwayBackend(load_scenario("highway"))
    assert motorway.reset(0).lanes is not motorway.reset(1).lanes  # its lanes are cut around the ego's start
