"""The trajectory tracker: it follows the plan's speed profile and path, and past a short plan's end it steers
along the plan's own end heading."""

import numpy as np
import pytest

from simbench.control import PLAN_DT, PLAN_STEPS, Plan, Tracker, bicycle_step
from simbench.world import EgoState

DT = 0.1


def ego(speed: float, heading: float = 0.0) -> EgoState:
    return EgoState(x=0.0, y=0.0, heading=heading, speed=speed, accel=0.0, yaw_rate=0.0, steer=0.0)


def straight(speed: float) -> np.ndarray:
    t = np.arange(1, PLAN_STEPS + 1) * PLAN_DT
    return np.stack([speed * t, np.zeros(PLAN_STEPS), np.zeros(PLAN_STEPS)], -1)


def test_follows_a_straight_plan_at_its_speed():
    tracker, state = Tracker(DT), ego(8.0)
    for step in range(30):
        if step % 5 == 0:  # replans every 0.5 s, from the current pose
            tracker.set_plan(Plan(straight(10.0)), state, step * DT)
        state = bicycle_step(state, tracker.control(state, step * DT), DT)
    assert state.speed == pytest.approx(10.0, abs=0.3)
    assert abs(state.y) < 1e-6 and abs(state.heading) < 1e-6


def test_follows_a_left_curve():
    radius, speed = 25.0, 8.0
    angle = speed * np.arange(1, PLAN_STEPS + 1) * PLAN_DT / radius
    poses = np.stack([radius * np.sin(angle), radius * (1 - np.cos(angle)), angle], -1)
    tracker, state = Tracker(DT), ego(speed)
    tracker.set_plan(Plan(poses), state, 0.0)
    for step in range(10):
        state = bicycle_step(state, tracker.control(state, step * DT), DT)
    assert state.steer > 0.05 and state.heading > 0.1  # turning left, as planned


@pytest.mark.parametrize("end_heading", [0.0, 0.2, -0.2])
def test_past_a_short_plans_end_it_steers_along_the_end_heading(end_heading):
    """A creeping plan covers less than the 4 m look-ahead, so the pursuit point lies past its end. Its last
    segment is centimetres long, here pointing back and to the right, as a learned planner's noise makes
    it; the pursuit point must follow the plan's end heading, not that segment."""
    poses = np.zeros((PLAN_STEPS, 3))
    poses[:, 0] = [0.4, 0.8, 1.2, 1.5, 1.7, 1.8, 1.85, 1.8]
    poses[-1, 1] = -0.05
    poses[:, 2] = end_heading
    tracker, state = Tracker(DT), ego(1.0)
    tracker.set_plan(Plan(poses), state, 0.0)
    steer = tracker.control(state, 0.0).steer
    if end_heading == 0.0:
        assert abs(steer) < 0.03  # along the last segment it would be a hard right (about -1 rad)
    else:
        assert np.sign(steer) == np.sign(end_heading) and 0.03 < abs(steer) < abs(end_heading)
