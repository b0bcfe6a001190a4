"""Plans, controls, the ego's kinematic bicycle model and the trajectory tracker."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from simbench.geometry import PolylineProjector, clip_float, interp_float, to_world
from simbench.world import EgoState

PLAN_STEPS = 8
PLAN_DT = 0.5  # seconds between plan poses: 8 x 0.5 s = a 4 s horizon
SPEED_GAIN = 1.0  # 1/s: how fast the tracker closes a gap to the plan's speed


@dataclass(frozen=True)
class Control:
    """Low-level command applied for one physics step."""

    accel: float  # m/s^2
    steer: float  # front-wheel angle, rad, left positive


@dataclass(frozen=True)
class Plan:
    """A planned trajectory: 8 poses (x, y, heading) at 0.5 s in the ego frame at planning time.

    Multi-modal planners may also return every mode and its score (used by the
    renderer and by the trace, never by the tracker).
    """

    poses: np.ndarray  # [8, 3]
    modes: np.ndarray | None = None  # [M, 8, 3]
    mode_scores: np.ndarray | None = None  # [M]

    def validate(self) -> None:
        """Raise ValueError for a plan the tracker cannot follow."""
        poses = np.asarray(self.poses)
        if poses.shape != (PLAN_STEPS, 3):
            raise ValueError(f"plan poses must have shape ({PLAN_STEPS}, 3), got {poses.shape}")
        if not np.all(np.isfinite(poses)):
            raise ValueError("plan contains NaN or inf")
        if np.abs(poses[:, :2]).max() > 500.0:
            raise ValueError("plan poses are more than 500 m from the ego")


@dataclass(frozen=True)
class VehicleLimits:
    wheelbase: float = 2.9
    max_accel: float = 3.0
    max_decel: float = 8.0
    max_steer: float = 0.6
    max_steer_rate: float = 0.6  # rad/s
    max_jerk: float = 3.0  # m/s^3, applied by the tracker to keep the ride comfortable
    emergency_decel: float = 4.0  # m/s^2: a plan braking harder than this is followed without the jerk limit
    emergency_jerk: float = 15.0


def _clip_scalar(value: float, low: float, high: float) -> float:
    """``float(np.clip(value, low, high))``: on Python floats without numpy (a float32 keeps numpy's clip,
    which rounds the bounds to float32)."""
    if type(value) is float:
        return clip_float(value, low, high)
    return float(np.clip(value, low, high))


def bicycle_step(ego: EgoState, control: Control, dt: float, limits: VehicleLimits = VehicleLimits()) -> EgoState:
    """Advance the kinematic bicycle model (centre-of-box reference, rear axle at the box centre offset).

    Python floats, with numpy's own ufuncs for the trigonometry: the same bits as the numpy scalar code
    this was, several times faster."""
    accel = _clip_scalar(control.accel, -limits.max_decel, limits.max_accel)
    steer = _clip_scalar(control.steer, -limits.max_steer, limits.max_steer)
    max_dsteer = limits.max_steer_rate * dt
    steer = _clip_scalar(steer, ego.steer - max_dsteer, ego.steer + max_dsteer)
    beta = float(np.arctan(0.5 * np.tan(steer)))
    speed = max(0.0, ego.speed + accel * dt)
    mean_speed = 0.5 * (ego.speed + speed)
    yaw_rate = mean_speed * float(np.sin(beta)) / (0.5 * limits.wheelbase)
    heading = ego.heading + yaw_rate * dt
    mid_heading = ego.heading + 0.5 * yaw_rate * dt + beta
    x = ego.x + mean_speed * float(np.cos(mid_heading)) * dt
    y = ego.y + mean_speed * float(np.sin(mid_heading)) * dt
    return EgoState(
        x=float(x),
        y=float(y),
        heading=_wrap(float(heading)),
        speed=float(speed),
        accel=(speed - ego.speed) / dt,
        yaw_rate=float(yaw_rate),
        steer=steer,
        length=ego.length,
        width=ego.width,
    )


def _wrap(angle: float) -> float:
    """``float(wrap_angle(angle))`` of a Python float (Python's % and numpy's are the same fmod-based rule)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class Tracker:
    """Turns the latest plan into (accel, steer) at every physics step.

    Longitudinal: the plan's own acceleration (feed-forward) plus a P-correction toward the
    plan's own speed *now*, jerk-limited.  The speed profile starts at the ego's speed at
    planning time, so a plan that brakes at -3 m/s^2 is executed at -3 m/s^2: correcting
    toward a speed further ahead would add the plan's acceleration a second time.  The
    emergency branch (a steeper jerk limit) opens when the plan itself brakes harder than
    ``emergency_decel``, not when the correction does.  Lateral: pure pursuit on the plan's
    path, with a speed-dependent look-ahead; past the end of a plan shorter than that
    (creeping, stopping), along the plan's end heading.
    """

    def __init__(self, dt: float, limits: VehicleLimits = VehicleLimits(), accel: float = 0.0) -> None:
        """``accel``: the acceleration applied before the first step, from which the jerk limit starts (a rollout
        from a recorded state continues that state's acceleration instead of restarting from 0)."""
        self.dt = dt
        self.limits = limits
        self._path: np.ndarray | None = None
        self._times: np.ndarray | None = None
        self._speeds: np.ndarray | None = None
        self._stations: np.ndarray | None = None
        self._end_direction = np.array([1.0, 0.0])
        self._t0 = 0.0
        self._last_accel = accel

    def set_plan(self, plan: Plan, ego: EgoState, t: float) -> None:
        xy = np.array([ego.x, ego.y])
        poses_world = to_world(plan.poses[:, :2], xy, ego.heading)
        path = np.concatenate([xy[None], poses_world])
        self._path = path
        self._projector = PolylineProjector(path)
        end_heading = ego.heading + plan.poses[-1, 2]
        self._end_direction = np.array([np.cos(end_heading), np.sin(end_heading)])
        self._stations = self._projector.arclength  # polyline_arclength(path)
        # Speed profile: the ego's speed at planning time, then each segment's mean speed at its middle.
        self._times = np.concatenate([[0.0], (np.arange(PLAN_STEPS) + 0.5) * PLAN_DT])
        self._speeds = np.concatenate([[ego.speed], np.diff(self._stations) / PLAN_DT])
        # The same values as Python floats, for the per-step control below.
        self._time_list, self._speed_list = self._times.tolist(), self._speeds.tolist()
        self._end = (float(path[-1, 0]), float(path[-1, 1]), float(self._stations[-1]))
        self._end_xy = tuple(self._end_direction.tolist())
        self._t0 = t

    def reset(self) -> None:
        self._path = None
        self._last_accel = 0.0

    def _speed_at(self, tau: float) -> float:
        """The plan's speed at tau seconds after planning (``np.interp`` on the speed profile)."""
        return interp_float(tau, self._time_list, self._speed_list)

    def _accel_at(self, tau: float) -> float:
        """The plan's acceleration at tau: the slope of the speed profile there."""
        times, speeds = self._time_list, self._speed_list
        index = min(max(bisect.bisect_right(times, tau) - 1, 0), len(times) - 2)
        return (speeds[index + 1] - speeds[index]) / (times[index + 1] - times[index])

    def control(self, ego: EgoState, t: float) -> Control:
        if self._path is None:
            return Control(0.0, 0.0)
        tau = t - self._t0
        plan_speed, plan_accel = self._speed_at(tau), self._accel_at(tau)
        accel = plan_accel + SPEED_GAIN * (plan_speed - ego.speed)
        if self._speed_at(tau + PLAN_DT) < 0.3 and ego.speed < 0.5:
            accel = min(accel, -ego.speed / self.dt)  # come to a clean stop
        jerk = self.limits.emergency_jerk if plan_accel < -self.limits.emergency_decel else self.limits.max_jerk
        max_change = jerk * self.dt
        accel = _clip_scalar(accel, self._last_accel - max_change, self._last_accel + max_change)
        accel = _clip_scalar(accel, -self.limits.max_decel, self.limits.max_accel)
        self._last_accel = accel
        return Control(accel, self._pure_pursuit(ego))

    def _pure_pursuit(self, ego: EgoState) -> float:
        half_wheelbase = 0.5 * self.limits.wheelbase
        rear_x = ego.x - half_wheelbase * float(np.cos(ego.heading))
        rear_y = ego.y - half_wheelbase * float(np.sin(ego.heading))
        lookahead = _clip_scalar(0.6 * ego.speed, 4.0, 25.0)
        end_x, end_y, end_station = self._end
        if end_station < 0.5:  # a plan to stand still: keep the wheels straight
            return 0.0
        station, _ = self._projector.project_point(rear_x, rear_y)
        target = station + lookahead
        if target <= end_station:
            goal_x, goal_y = self._projector.point_at(target)
        else:  # a short plan's last segment may be centimetres of a learned planner's noise: not a direction
            goal_x = end_x + (target - end_station) * self._end_xy[0]
            goal_y = end_y + (target - end_station) * self._end_xy[1]
        delta_x, delta_y = goal_x - rear_x, goal_y - rear_y
        alpha = _wrap(float(np.arctan2(delta_y, delta_x)) - ego.heading)
        ld = max(np.linalg.norm(np.array([delta_x, delta_y])), 1e-3)
        return float(np.arctan2(2.0 * self.limits.wheelbase * np.sin(alpha), ld))
