"""The planners' fast paths (agents/planning.py) give the bits of the plain numpy code."""

from __future__ import annotations

import numpy as np

from agents.idm import idm_accel
from agents.planning import current_lane, time_derivative
from simbench.world import World


def test_float_rollout_and_pruned_neighbours_give_the_numpy_bits(monkeypatch) -> None:
    """The planners' fast paths (the IDM rollout on Python floats, the neighbour search that skips lanes by
    their bounding box, the per-episode path shapes) give exactly what the plain numpy code gives, on the
    Worlds of real episodes."""
    import agents.planning as planning
    from simbench.agent import make_agent
    from simbench.runner import ClosedLoop
    from simbench.scenario import load_scenario

    def full_scan(world: World, lane: int) -> list[int]:  # neighbour_lanes without the bounding-box skip
        monkeypatch.setattr(planning, "NEIGHBOUR_SLACK", np.inf)
        try:
            return planning.neighbour_lanes(world, lane)
        finally:
            monkeypatch.undo()

    targets = (np.array([np.inf]), np.array([0.0, 2.5, 5.0, 7.5, 10.0]))
    for scenario in ("merge", "roundabout", "intersection"):
        spec = load_scenario(scenario)
        agent = make_agent("idm")
        loop = ClosedLoop(spec, agent.inputs)
        agent.reset(spec, 4)
        loop.reset(4)
        while not loop.done:
            observation = loop.observe()
            world = observation.world
            lane = current_lane(world)
            assert planning.neighbour_lanes(world, lane) == full_scan(world, lane)
            for other in [lane, *planning.neighbour_lanes(world, lane)]:
                path = planning.lane_path(world, other)
                gap, leader_speed = path.leader(world)
                assert not idm_accel(path, world) > idm_accel(path, world, free_road=True)  # IDMAgent._gains
                for speeds in targets:
                    fast = planning.idm_rollout(path, world.ego.speed, speeds, gap, leader_speed)
                    monkeypatch.setattr(planning, "FLOAT_ROLLOUT_MAX_TARGETS", 0)  # the vectorised rollout
                    slow = planning.idm_rollout(path, world.ego.speed, speeds, gap, leader_speed)
                    monkeypatch.undo()
                    assert fast[0].tobytes() == slow[0].tobytes() and fast[1].tobytes() == slow[1].tobytes()
            loop.apply(agent.act(observation))


def test_lanes_under_the_ego_match_lane_membership() -> None:
    """current_lane's membership test, on the lanes near the point only, gives LaneMap.lane_membership's lanes."""
    import agents.planning as planning
    from simbench.backends.highway import HighwayBackend
    from simbench.scenario import load_scenario

    rng = np.random.default_rng(0)
    for scenario in ("highway", "merge", "roundabout", "intersection"):
        world = HighwayBackend(load_scenario(scenario)).reset(2)
        lanes = world.lanes
        for _ in range(500):
            line = lanes.centerlines[rng.integers(len(lanes))]
            point = line[rng.integers(len(line))] + rng.normal(size=2) * rng.choice([0.5, 2.0, 5.0])
            expected = np.nonzero(lanes.lane_membership(point[None])[0])[0]
            assert planning._lanes_under(world, float(point[0]), float(point[1])).tobytes() == expected.tobytes()


def test_time_derivative_is_numpys_gradient() -> None:
    rng = np.random.default_rng(1)
    for shape in ((1, 80), (3, 2), (5, 17)):
        values = np.cumsum(rng.uniform(0.0, 3.0, shape), axis=1)
        for dt in (0.1, 0.25, 0.5):
            assert time_derivative(values, dt).tobytes() == np.gradient(values, dt, axis=1).tobytes()
