"""The teacher's collision-aware rescore: forecasts, contact and off-road checks, and the mode it picks."""

from dataclasses import replace

import numpy as np

from agents.distilldrive.rescore import densify, ego_boxes, first_contact, first_off_road, forecast, select_mode
from simbench.control import PLAN_DT, PLAN_STEPS
from simbench.observe.structured import AGENT_FEATURES, LANE_FEATURES, STATUS_DIM, StructuredObservation

T = np.arange(1, PLAN_STEPS + 1) * PLAN_DT


def scene(agents: list[tuple[float, float, float, float, float]], lane_end: float = 60.0) -> StructuredObservation:
    """One straight 4 m lane along x from -10 m to lane_end; agents (x, y, heading, speed, turn rate) in the
    ego frame, with a 2-frame history consistent with their turn rate."""
    lanes = np.zeros((1, 20, LANE_FEATURES), np.float32)
    lanes[0, :, 0] = np.linspace(-10.0, lane_end, 20)
    lanes[0, :, 2] = 1.0
    lanes[0, :, 4] = 4.0
    history = np.zeros((max(len(agents), 1), 4, AGENT_FEATURES), np.float32)
    for i, (x, y, heading, speed, turn_rate) in enumerate(agents):
        for frame, age in ((3, 0.0), (2, 0.5)):
            h = heading - turn_rate * age
            history[i, frame] = (x, y, np.cos(h), np.sin(h), speed * np.cos(h), speed * np.sin(h), 4.0, 2.0, 1.0)
    return StructuredObservation(
        agents=history,
        agent_mask=np.arange(len(history)) < len(agents),
        agent_ids=np.arange(len(history)),
        lanes=lanes,
        lane_mask=np.ones((1, 20), bool),
        lane_types=np.zeros(1, np.int64),
        command=1,
        status=np.zeros(STATUS_DIM, np.float32),
        ego_history=np.zeros((4, 6), np.float32),
    )


def straight(speed: float, lateral_end: float = 0.0) -> np.ndarray:
    """A plan at constant speed along x, drifting linearly to lateral_end (m) at 4 s."""
    return np.stack([speed * T, lateral_end * T / T[-1], np.zeros_like(T)], axis=-1)


def test_a_plan_into_a_stopped_car_makes_contact_and_a_stopping_plan_does_not():
    observation = scene([(20.0, 0.0, 0.0, 0.0, 0.0)])
    fast, stop = straight(8.0), np.minimum(straight(8.0), [[8.0, 0.0, 0.0]])
    contact = first_contact(_dense([fast, stop]), observation)
    assert contact[1] == 40
    # fast reaches the car's rear (20 - 2 - 2.5 m, 10% larger box) at about 1.9 s
    assert 15 <= contact[0] <= 20


def test_agents_behind_the_ego_are_left_out():
    faster_from_behind = scene([(-12.0, 0.0, 0.0, 15.0, 0.0)])
    assert (first_contact(_dense([straight(2.0)]), faster_from_behind) == 40).all()


def test_a_plan_leaving_the_lane_is_off_road_and_a_lane_keeping_one_is_not():
    observation = scene([])
    off = first_off_road(_dense([straight(4.0), straight(4.0, lateral_end=8.0)]), observation)
    assert off[0] == 40
    assert off[1] < 40  # the box's left corners cross y = 2 m when the centre passes y = 1 m, about 0.5 s
    assert 3 <= off[1] <= 8


def test_open_ends_extend_only_lanes_that_leave_the_observation():
    dead_end = scene([], lane_end=20.0)
    through = _dense([straight(8.0)])  # front corners 1.7 m past the lane's end (x = 20 m) at about 2.4 s
    assert 22 <= first_off_road(through, dead_end)[0] <= 26
    assert first_off_road(through, dead_end, open_ends=True)[0] == 40
    turning = dead_end.lanes.copy()  # a successor that turns left where the lane ends: not an open end
    turning[0] = 0.0
    turning[0, :, 0] = 20.0
    turning[0, :, 1] = np.linspace(0.0, 30.0, 20)
    turning[0, :, 3] = 1.0
    turning[0, :, 4] = 4.0
    junction = replace(
        dead_end,
        lanes=np.concatenate([dead_end.lanes, turning]),
        lane_mask=np.ones((2, 20), bool),
        lane_types=np.zeros(2, np.int64),
    )
    assert first_off_road(through, junction, open_ends=True)[0] < 40


def test_the_rescore_takes_the_clear_on_road_mode_over_a_higher_logit():
    observation = scene([(20.0, 0.0, 0.0, 0.0, 0.0)])
    modes = np.stack([straight(8.0), straight(6.0, lateral_end=8.0), np.minimum(straight(8.0), [[8.0, 0.0, 0.0]])])
    logits = np.array([3.0, 2.0, 1.0])
    assert select_mode(modes, logits, np.arange(3), observation) == 2
    clear = scene([])
    assert select_mode(modes, logits, np.arange(3), clear) == 0  # nothing in the way: the model's choice
    assert select_mode(modes, logits, np.array([0, 1]), observation) == 0  # on-road beats clear-but-off-road


def test_forecast_keeps_speed_and_turn_rate():
    speed, turn_rate = 6.0, 0.3
    history = scene([(10.0, 5.0, 0.2, speed, turn_rate)]).agents[:1]
    xy, heading = forecast(history, 40, 0.1)
    np.testing.assert_allclose(heading[0, -1], 0.2 + 4.0 * turn_rate, atol=1e-5)
    radius = speed / turn_rate
    centre = np.array([10.0, 5.0]) + radius * np.array([-np.sin(0.2), np.cos(0.2)])
    np.testing.assert_allclose(np.linalg.norm(xy[0] - centre, axis=-1), radius, rtol=1e-3)


def _dense(plans: list[np.ndarray]) -> np.ndarray:
    """The ego boxes along the plans at the checks' 0.1 s steps."""
    return ego_boxes(densify(np.stack(plans)))
