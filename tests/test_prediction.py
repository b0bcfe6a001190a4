"""The expert at junctions: lane-following predictions of the other agents and the give-way line.

A hand-made crossing, right-hand traffic. The ego's road runs north along x = 0 (lane 0 up to y = -6,
junction lane 1 across, lane 2 beyond). Oncoming cars drive south along x = -3.5 (lane 3 down to y = 6);
at the junction they go straight on (lane 4, then 6) or turn left across the ego's path (lane 5, a
quarter circle of radius 9.5 about (6, 6) that crosses x = 0 at y = -1.4) into an eastward road (lane 7).
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.pdm_closed import PDMClosedAgent
from agents.planning import current_lane, junction_entry, lane_path
from agents.prediction import junction_hypotheses
from simbench.agent import AgentInput
from simbench.world import Agents, Command, EgoState, LaneMap, LaneType, Route, World


def _line(start: tuple[float, float], end: tuple[float, float], n: int = 13) -> np.ndarray:
    return np.linspace(start, end, n)


def crossing() -> LaneMap:
    angle = np.linspace(np.pi, 1.5 * np.pi, 13)
    left_turn = np.stack([6.0 + 9.5 * np.cos(angle), 6.0 + 9.5 * np.sin(angle)], -1)  # (-3.5, 6) to (6, -3.5)
    centerlines = (
        _line((0.0, -60.0), (0.0, -6.0)),  # 0: the ego's approach
        _line((0.0, -6.0), (0.0, 6.0)),  # 1: across the junction
        _line((0.0, 6.0), (0.0, 60.0)),  # 2: the ego's exit
        _line((-3.5, 60.0), (-3.5, 6.0)),  # 3: the oncoming approach, southward
        _line((-3.5, 6.0), (-3.5, -6.0)),  # 4: straight across
        left_turn,  # 5: left turn across the ego's path
        _line((-3.5, -6.0), (-3.5, -60.0)),  # 6: beyond, southward
        _line((6.0, -3.5), (60.0, -3.5)),  # 7: the eastward road the left turn leads to
    )
    road, junction = LaneType.ROAD, LaneType.JUNCTION
    return LaneMap(
        ids=tuple(f"lane{i}" for i in range(8)),
        centerlines=centerlines,
        widths=np.full(8, 3.5),
        types=np.array([road, junction, road, road, junction, junction, road, road]),
        speed_limits=np.full(8, 14.0),
        successors=((1,), (2,), (), (4, 5), (6,), (7,), (), ()),
    )


LANES = crossing()
ROUTE = Route.from_lanes(LANES, (0, 1, 2), Command.STRAIGHT)


def world(ego: EgoState, others: list[tuple[float, float, float, float]]) -> World:
    """others: (x, y, heading, speed) of cars driving along their heading."""
    rows = np.array(others, dtype=float).reshape(-1, 4)
    velocity = rows[:, 3:4] * np.stack([np.cos(rows[:, 2]), np.sin(rows[:, 2])], -1)
    agents = Agents(
        ids=np.arange(len(rows), dtype=np.int64),
        xy=rows[:, :2],
        heading=rows[:, 2],
        velocity=velocity,
        length=np.full(len(rows), 5.0),
        width=np.full(len(rows), 2.0),
        kind=np.zeros(len(rows), np.int8),
    )
    return World(0.0, 0, ego, agents, LANES, ROUTE, np.full(len(LANES), -1, np.int8), speed_range=(0.0, 14.0))


NORTH, SOUTH = 0.5 * np.pi, -0.5 * np.pi


def test_an_agent_approaching_a_fork_is_predicted_along_each_way_out() -> None:
    scene = world(EgoState(0.0, -40.0, NORTH, 10.0), [(-3.5, 20.0, SOUTH, 8.0), (0.0, 30.0, NORTH, 8.0)])
    times = np.arange(1, 41) * 0.1
    turns = junction_hypotheses(scene, np.arange(2), times)
    # The car on the exit road (lane 2, no junction ahead) has none; the oncoming one, one per way out.
    assert turns.owner.tolist() == [0, 0]
    ends, end_headings = turns.xy[:, -1], turns.heading[:, -1]
    straight, turned = np.argmin(ends[:, 1]), np.argmax(ends[:, 0])
    # 32 m along its lanes from y = 20: 14 m to the junction, then 18 m on.
    np.testing.assert_allclose(ends[straight], [-3.5, 20.0 - 32.0], atol=1e-6)
    assert end_headings[straight] == pytest.approx(SOUTH)
    # Turning: the arc (14.9 m as a circle, a little less along its 12 chords), then east along lane 7.
    assert ends[turned][1] == pytest.approx(-3.5) and 6.0 + 3.0 < ends[turned][0] < 6.0 + 3.3
    assert end_headings[turned] == pytest.approx(0.0)


def test_a_stopped_or_misaligned_agent_gets_no_lane_prediction() -> None:
    scene = world(EgoState(0.0, -40.0, NORTH, 10.0), [(-3.5, 20.0, SOUTH, 0.0), (-3.5, 20.0, 0.0, 8.0)])
    assert len(junction_hypotheses(scene, np.arange(2), np.arange(1, 41) * 0.1).owner) == 0


def test_the_give_way_line_is_where_the_junction_begins() -> None:
    approaching = world(EgoState(0.0, -30.0, NORTH, 10.0), [])
    lane = current_lane(approaching)
    path = lane_path(approaching, lane)
    assert lane == 0
    assert junction_entry(approaching, lane, path) - path.ego_station == pytest.approx(24.0, abs=1e-6)
    inside = world(EgoState(0.0, 0.0, NORTH, 10.0), [])
    lane = current_lane(inside)
    assert lane == 1 and junction_entry(inside, lane, lane_path(inside, lane)) == np.inf


def test_the_expert_gives_way_to_an_oncoming_car_that_may_turn_across_its_path(monkeypatch) -> None:
    """At constant velocity the oncoming car passes 3.5 m to the ego's left; turning left, it would cross
    the ego's lane at y = -1.4 just as the ego gets there (both 2.6 s away). The expert stops short of it."""
    oncoming = (-3.5, 6.0 + 8.0 * 2.6 - 8.4, SOUTH, 8.0)

    def plan_end_y(others: list[tuple[float, float, float, float]]) -> float:
        expert = PDMClosedAgent()
        expert.reset(None, 0)
        scene = world(EgoState(0.0, -22.0, NORTH, 8.0), others)
        plan = expert.act(AgentInput(t=0.0, command=Command.STRAIGHT, status=np.zeros(10), world=scene))
        return -22.0 + float(plan.poses[-1, 0])  # the ego frame's x is north here

    assert plan_end_y([]) > 6.0  # alone, it drives through the junction
    assert plan_end_y([oncoming]) + 2.5 < -1.4 - 1.0  # its front short of the turning car's side
    empty = junction_hypotheses(world(EgoState(0.0, -22.0, NORTH, 8.0), []), np.zeros(0, int), np.ones(40))
    monkeypatch.setattr("agents.pdm_closed.junction_hypotheses", lambda *args: empty)
    assert plan_end_y([oncoming]) > 6.0  # constant velocity alone drives on into the turn


def test_the_give_way_proposals_stop_before_the_junction() -> None:
    expert = PDMClosedAgent()
    expert.reset(None, 0)
    scene = world(EgoState(0.0, -22.0, NORTH, 8.0), [])
    plan = expert.act(AgentInput(t=0.0, command=Command.STRAIGHT, status=np.zeros(10), world=scene))
    fronts = -22.0 + plan.modes[:, -1, 0] + 2.5
    # 5 target speeds x 2 braking limits on the own lane, then the same stopping at the line (y = -6).
    assert len(fronts) == 20 and (fronts[:10].max() > 6.0) and (fronts[10:] < -6.0).all()
