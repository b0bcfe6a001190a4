"""The trajectory tracker: it follows the plan's speed profile and path, and past a short plan's end it steers
along the plan's own end heading."""

from dataclasses import astuple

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


class _NumpyTracker(Tracker):
    """The tracker as it was written on numpy scalars (before its Python-float rewrite): the reference."""

    def control(self, ego: EgoState, t: float):
        from simbench.control import SPEED_GAIN, Control

        tau = t - self._t0
        plan_speed = float(np.interp(tau, self._times, self._speeds))
        index = int(np.clip(np.searchsorted(self._times, tau, side="right") - 1, 0, len(self._times) - 2))
        plan_accel = float(
            (self._speeds[index + 1] - self._speeds[index]) / (self._times[index + 1] - self._times[index])
        )
        accel = plan_accel + SPEED_GAIN * (plan_speed - ego.speed)
        if float(np.interp(tau + PLAN_DT, self._times, self._speeds)) < 0.3 and ego.speed < 0.5:
            accel = min(accel, -ego.speed / self.dt)
        jerk = self.limits.emergency_jerk if plan_accel < -self.limits.emergency_decel else self.limits.max_jerk
        max_change = jerk * self.dt
        accel = float(np.clip(accel, self._last_accel - max_change, self._last_accel + max_change))
        accel = float(np.clip(accel, -self.limits.max_decel, self.limits.max_accel))
        self._last_accel = accel
        return Control(accel, self._numpy_pursuit(ego))

    def _numpy_pursuit(self, ego: EgoState) -> float:
        from simbench.geometry import interpolate_polyline, project_on_polyline, wrap_angle

        rear_axle = ego.xy - 0.5 * self.limits.wheelbase * np.array([np.cos(ego.heading), np.sin(ego.heading)])
        lookahead = float(np.clip(0.6 * ego.speed, 4.0, 25.0))
        if self._stations[-1] < 0.5:
            return 0.0
        station = float(project_on_polyline(rear_axle[None], self._path)[0][0])
        target = station + lookahead
        if target <= self._stations[-1]:
            goal = interpolate_polyline(self._path, np.array([target]))[0][0]
        else:
            goal = self._path[-1] + (target - self._stations[-1]) * self._end_direction
        delta = goal - rear_axle
        alpha = wrap_angle(np.arctan2(delta[1], delta[0]) - ego.heading)
        ld = max(np.linalg.norm(delta), 1e-3)
        return float(np.arctan2(2.0 * self.limits.wheelbase * np.sin(alpha), ld))


def _numpy_bicycle_step(ego: EgoState, control, dt: float, limits=None) -> EgoState:
    """bicycle_step as it was written on numpy scalars: the reference."""
    from simbench.control import VehicleLimits
    from simbench.geometry import wrap_angle

    limits = limits or VehicleLimits()
    accel = float(np.clip(control.accel, -limits.max_decel, limits.max_accel))
    steer = float(np.clip(control.steer, -limits.max_steer, limits.max_steer))
    max_dsteer = limits.max_steer_rate * dt
    steer = float(np.clip(steer, ego.steer - max_dsteer, ego.steer + max_dsteer))
    beta = np.arctan(0.5 * np.tan(steer))
    speed = max(0.0, ego.speed + accel * dt)
    mean_speed = 0.5 * (ego.speed + speed)
    yaw_rate = mean_speed * np.sin(beta) / (0.5 * limits.wheelbase)
    heading = ego.heading + yaw_rate * dt
    mid_heading = ego.heading + 0.5 * yaw_rate * dt + beta
    x = ego.x + mean_speed * np.cos(mid_heading) * dt
    y = ego.y + mean_speed * np.sin(mid_heading) * dt
    return EgoState(
        x=float(x),
        y=float(y),
        heading=float(wrap_angle(heading)),
        speed=float(speed),
        accel=(speed - ego.speed) / dt,
        yaw_rate=float(yaw_rate),
        steer=steer,
        length=ego.length,
        width=ego.width,
    )


def test_float_tracker_and_bicycle_give_the_numpy_versions_bits():
    """The tracker and bicycle model on Python floats drive exactly as their numpy-scalar originals did:
    random plans (curves, stops, reversing noise), replanning every 0.5 s, 40 s each."""
    from simbench.control import Control

    rng = np.random.default_rng(7)
    for trial in range(40):
        fast, reference = Tracker(DT), _NumpyTracker(DT)
        state = ref_state = EgoState(
            x=float(rng.normal() * 50), y=float(rng.normal() * 50), heading=float(rng.uniform(-4, 4)), speed=5.0
        )
        for step in range(400):
            if step % 5 == 0:
                speed = max(0.0, float(rng.normal(8.0, 6.0))) if trial % 4 else 0.05 * rng.uniform()
                t = np.arange(1, PLAN_STEPS + 1) * PLAN_DT
                curve = rng.normal() * 0.05
                poses = np.stack([speed * t, 0.5 * curve * (speed * t) ** 2, curve * speed * t], -1)
                poses += rng.normal(size=poses.shape) * 0.01 * (trial % 3)
                fast.set_plan(Plan(poses), state, step * DT)
                reference.set_plan(Plan(poses), ref_state, step * DT)
            control, ref_control = fast.control(state, step * DT), reference.control(ref_state, step * DT)
            assert (
                np.array([control.accel, control.steer]).tobytes()
                == np.array([ref_control.accel, ref_control.steer]).tobytes()
            )
            if step % 50 == 7:  # a direct control beyond the limits
                control = ref_control = Control(float(rng.normal() * 20), float(rng.normal()))
            state = bicycle_step(state, control, DT)
            ref_state = _numpy_bicycle_step(ref_state, ref_control, DT)
            assert np.array(astuple(state)).tobytes() == np.array(astuple(ref_state)).tobytes()
