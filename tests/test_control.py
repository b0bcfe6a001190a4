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


def braking(speed: float, decel: float) -> np.ndarray:
    """Poses of a plan that brakes at a constant rate from speed until it stands."""
    t = np.minimum(np.arange(1, PLAN_STEPS + 1) * PLAN_DT, speed / decel)
    return np.stack([speed * t - 0.5 * decel * t**2, np.zeros(PLAN_STEPS), np.zeros(PLAN_STEPS)], -1)


@pytest.mark.parametrize("decel", [1.0, 2.0, 3.0, 4.0, 5.0])
def test_a_braking_plan_is_executed_at_the_planned_deceleration(decel):
    """Replanned every 0.5 s from the current state, a constant-deceleration plan is driven at that
    deceleration (within 10%), not amplified by a speed correction that counts the plan's braking twice."""
    tracker, state, executed = Tracker(DT), ego(25.0), []
    for step in range(40):
        if step % 5 == 0:
            tracker.set_plan(Plan(braking(state.speed, decel)), state, step * DT)
        state = bicycle_step(state, tracker.control(state, step * DT), DT)
        executed.append(state.accel)
    steady = np.array(executed[10:])  # after the jerk-limited onset
    assert np.abs(steady + decel).max() < 0.1 * decel
    assert -min(executed) < 1.15 * decel


def test_a_steady_plan_gives_no_jerk():
    tracker, state, executed = Tracker(DT), ego(15.0), []
    for step in range(30):
        if step % 5 == 0:
            tracker.set_plan(Plan(straight(15.0)), state, step * DT)
        state = bicycle_step(state, tracker.control(state, step * DT), DT)
        executed.append(state.accel)
    assert np.abs(executed).max() < 1e-9


def test_the_emergency_jerk_limit_follows_the_plan_not_the_correction():
    """A plan braking at 3 m/s^2 from a speed it is already behind keeps the comfortable jerk limit."""
    tracker, state = Tracker(DT), ego(20.0)
    tracker.set_plan(Plan(braking(18.0, 3.0)), ego(18.0), 0.0)  # the ego is 2 m/s faster than the plan
    first = tracker.control(state, 0.0).accel
    assert first == pytest.approx(-tracker.limits.max_jerk * DT)
