"""PDMS scoring rules (DESIGN.md "Scoring") on small hand-built Traces.

The road is two parallel straight lanes 4 m wide (centrelines y=0 and y=4, x from -50 to 300), so the
drivable area is the strip -2 <= y <= 6; the route follows lane 0. The ego box is 5 m x 2 m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from simbench.geometry import box_corners, wrap_angle
from simbench.scoring import pdms
from simbench.scoring.collisions import CollisionType, lane_context
from simbench.trace import EGO_FIELDS, Trace
from simbench.world import AgentKind, Command, LaneMap, LaneType, Route

DT = 0.1
EGO_LENGTH, EGO_WIDTH = 5.0, 2.0


def two_lane_map() -> LaneMap:
    xs = np.linspace(-50.0, 300.0, 36)  # a vertex every 10 m
    return LaneMap(
        ids=("lane0", "lane1"),
        centerlines=(np.stack([xs, np.zeros_like(xs)], -1), np.stack([xs, np.full_like(xs, 4.0)], -1)),
        widths=np.array([4.0, 4.0]),
        types=np.array([LaneType.ROAD, LaneType.ROAD]),
        speed_limits=np.array([30.0, 30.0]),
        successors=((), ()),
    )


LANES = two_lane_map()
ROUTE = Route.from_lanes(LANES, (0,), Command.STRAIGHT)


@dataclass
class Other:
    """Another road user; every field is a scalar or a per-step array. valid=False rows are padding."""

    x: object
    y: object = 0.0
    heading: object = 0.0
    vx: object = 0.0
    vy: object = 0.0
    length: float = 5.0
    width: float = 2.0
    kind: AgentKind = AgentKind.VEHICLE
    valid: object = True


def make_trace(
    x,
    y=0.0,
    heading=0.0,
    speed=0.0,
    accel=0.0,
    yaw_rate=0.0,
    others: tuple[Other, ...] = (),
    n_steps: int | None = None,
    meta: dict | None = None,
) -> Trace:
    """A Trace at DT from per-step ego arrays (scalars broadcast) and a list of other agents."""
    if n_steps is None:
        n_steps = max(np.size(v) for v in (x, y, heading, speed, accel, yaw_rate))
    columns = {"x": x, "y": y, "heading": heading, "speed": speed, "accel": accel, "yaw_rate": yaw_rate}
    columns.update(steer=0.0, length=EGO_LENGTH, width=EGO_WIDTH)
    ego = np.stack([np.broadcast_to(np.asarray(columns[f], float), (n_steps,)) for f in EGO_FIELDS], -1)
    n_agents = len(others)

    def per_step(value, dtype=float) -> np.ndarray:
        return np.broadcast_to(np.asarray(value, dtype), (n_steps,))

    ids = np.full((n_steps, n_agents), -1, np.int64)
    xy = np.zeros((n_steps, n_agents, 2))
    agent_heading = np.zeros((n_steps, n_agents))
    velocity = np.zeros((n_steps, n_agents, 2))
    length = np.zeros((n_steps, n_agents))
    width = np.zeros((n_steps, n_agents))
    kind = np.zeros((n_steps, n_agents), np.int8)
    for k, other in enumerate(others):
        valid = per_step(other.valid, bool)
        ids[valid, k] = 100 + k
        xy[valid, k, 0], xy[valid, k, 1] = per_step(other.x)[valid], per_step(other.y)[valid]
        agent_heading[valid, k] = per_step(other.heading)[valid]
        velocity[valid, k, 0], velocity[valid, k, 1] = per_step(other.vx)[valid], per_step(other.vy)[valid]
        length[valid, k], width[valid, k], kind[valid, k] = other.length, other.width, other.kind
    return Trace(
        meta={"agent": "test", "scenario": "two-lane", "seed": 0, "dt": DT, **(meta or {})},
        t=np.arange(n_steps) * DT,
        ego=ego,
        agent_ids=ids,
        agent_xy=xy,
        agent_heading=agent_heading,
        agent_velocity=velocity,
        agent_length=length,
        agent_width=width,
        agent_kind=kind,
        signals=np.full((n_steps, len(LANES)), -1, np.int8),
        lanes=LANES,
        route=ROUTE,
    )


def positions(x0: float, speed: float, n_steps: int) -> np.ndarray:
    """Positions along x at constant speed."""
    return x0 + speed * DT * np.arange(n_steps)


def score(trace: Trace, reference: float | None = None) -> pdms.EpisodeScore:
    return pdms.score_trace(trace, reference)


# -- NC: collisions and fault ----------------------------------------------------------------------------


def test_rear_ended_is_not_at_fault() -> None:
    n = 30
    ego_x = positions(0.0, 10.0, n)
    # 15 m/s from 3 m behind the ego's rear (centre 8 m behind): contact after 0.6 s.
    other = Other(x=positions(-8.0, 15.0, n), vx=15.0)
    trace = make_trace(ego_x, speed=10.0, others=(other,))
    nc, collisions = pdms.no_collision(trace)
    assert [(c.agent_id, c.kind, c.at_fault, c.static_object) for c in collisions] == [
        (100, CollisionType.REAR, False, False)
    ]
    assert collisions[0].step in (6, 7)  # the gap of 3 m closes at 5 m/s
    assert nc == 1.0
    result = score(trace)
    assert result.any_collision
    assert result.collision_types == ["rear"]
    assert not result.at_fault_collision
    assert result.nc == 1.0


def test_front_collision_is_at_fault() -> None:
    n = 30
    ego_x = positions(0.0, 15.0, n)
    other = Other(x=positions(12.0, 5.0, n), vx=5.0)  # slower car 7 m ahead of the ego's front
    result = score(make_trace(ego_x, speed=15.0, others=(other,)))
    assert result.collision_types == ["front"]
    assert result.at_fault_collision
    assert result.nc == 0.0
    assert result.pdms == 0.0


def _lateral_trace(ego_y: float) -> Trace:
    """The other car drifts sideways into the ego's left side, level with it (1 m further back)."""
    n = 20
    ego_x = positions(0.0, 10.0, n)
    left_edge = ego_y + EGO_WIDTH / 2
    other_y = left_edge + 1.0 + 0.5 - 0.1 * np.arange(n)  # 0.5 m gap, closing at 1 m/s
    other = Other(x=ego_x - 1.0, y=other_y, vx=10.0, vy=-1.0)
    return make_trace(ego_x, y=ego_y, speed=10.0, others=(other,))


@pytest.mark.parametrize(
    "ego_y",
    [
        2.0,  # centre exactly on the lane boundary
        1.5,
        2.5,
    ],
)
def test_lateral_collision_while_spanning_lanes_is_at_fault(ego_y: float) -> None:
    result = score(_lateral_trace(ego_y))
    assert result.collision_types == ["lateral"]
    assert result.at_fault_collision
    assert result.nc == 0.0


def test_lateral_collision_inside_own_lane_is_not_at_fault() -> None:
    result = score(_lateral_trace(0.0))
    assert result.collision_types == ["lateral"]
    assert not result.at_fault_collision
    assert result.nc == 1.0


def test_lane_context_spanning_and_off_road() -> None:
    centres = np.array([[10.0, 0.0], [10.0, 1.5], [10.0, 4.0], [10.0, -1.5]])
    corners = box_corners(centres[:, 0], centres[:, 1], 0.0, EGO_LENGTH, EGO_WIDTH)
    multiple, off_road, junction = lane_context(LANES, corners, centres)
    assert multiple.tolist() == [False, True, False, False]
    assert off_road.tolist() == [False, False, False, True]
    assert not junction.any()


def test_stopped_ego_hit_is_not_at_fault() -> None:
    n = 20
    other = Other(x=positions(-10.0, 5.0, n), vx=5.0)  # reaches the stopped ego's rear after 1 s
    result = score(make_trace(np.zeros(n), speed=0.0, others=(other,)))
    assert result.collision_types == ["stopped_ego"]
    assert not result.at_fault_collision
    assert result.nc == 1.0


@pytest.mark.parametrize(
    ("kind", "length", "expected_nc"),
    [(AgentKind.STATIC, 1.0, 0.5), (AgentKind.VEHICLE, 5.0, 0.0), (AgentKind.PEDESTRIAN, 0.6, 0.0)],
)
def test_stopped_track_collision_at_fault(kind: AgentKind, length: float, expected_nc: float) -> None:
    """Driving into something standing still is at fault: 0.5 for a static object, 0 for a road user."""
    n = 20
    ego_x = positions(0.0, 10.0, n)
    obstacle = Other(x=8.0 + length / 2, length=length, width=1.0, kind=kind)
    result = score(make_trace(ego_x, speed=10.0, others=(obstacle,)))
    assert result.collision_types == ["stopped_track"]
    assert result.at_fault_collision
    assert result.nc == expected_nc


def test_nc_is_min_over_collisions_and_first_contact_only() -> None:
    n = 40
    ego_x = positions(0.0, 10.0, n)
    cone = Other(x=8.0, length=1.0, width=1.0, kind=AgentKind.STATIC)  # hit at ~0.5 s: 0.5
    car = Other(x=positions(30.0, 2.0, n), vx=2.0)  # slower car ahead, hit at ~3.1 s: 0
    result = score(make_trace(ego_x, speed=10.0, others=(cone, car)))
    assert result.collision_types == ["stopped_track", "front"]  # each agent once, in time order
    assert result.nc == 0.0


# -- DAC ---------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("y", "heading"),
    [
        (np.full(20, -1.5), 0.0),  # right corners at y=-2.5, beyond the road edge at -2.0
        (np.where(np.arange(20) == 10, -1.5, 0.0), 0.0),  # the same for a single step
        (-0.5, 0.3),  # centre well inside, but turned: the rear-right corner reaches y=-2.19
    ],
    ids=["near-edge", "one-step", "rotated"],
)
def test_one_corner_off_road_zeroes_dac(y, heading: float) -> None:
    n = 20
    result = score(make_trace(positions(0.0, 10.0, n), y=y, heading=heading, speed=10.0))
    assert result.dac == 0.0
    assert result.off_road
    assert result.pdms == 0.0


def test_fully_inside_keeps_dac() -> None:
    n = 20
    result = score(make_trace(positions(0.0, 10.0, n), y=-0.9, speed=10.0))  # right corners at -1.9
    assert result.dac == 1.0
    assert not result.off_road


# -- TTC ---------------------------------------------------------------------------------------------------


def _stopped_car_ahead(distance: float) -> Trace:
    """Ego at 20 m/s; a stopped car appears `distance` m (centre to centre) ahead of it at t = 1.0 s."""
    n = 20
    ego_x = positions(0.0, 20.0, n)
    appears = np.arange(n) >= 10
    car = Other(x=ego_x[10] + distance, valid=appears)
    return make_trace(ego_x, speed=20.0, others=(car,))


def test_ttc_stopped_car_close_ahead() -> None:
    result = score(_stopped_car_ahead(10.0))
    assert result.ttc == 0.0
    # The ego front (x+2.5) passes the car's rear (x=27.5) at step 13; the 0.9 s projection (18 m) from
    # step 4 (x=8) already reaches it, against the car's recorded (future) box.
    assert result.ttc_violation_s == pytest.approx(0.4)


def test_ttc_stopped_car_far_ahead() -> None:
    result = score(_stopped_car_ahead(60.0))
    assert result.ttc == 1.0
    assert result.ttc_violation_s is None


def _car_beside(ego_y: float, speed: float) -> Trace:
    """A car level with the ego (1 m further back) at the same speed, brushing its left side (0.2 m)."""
    n = 20
    ego_x = positions(0.0, speed, n)
    other = Other(x=ego_x - 1.0, y=ego_y + EGO_WIDTH - 0.2, vx=speed)
    return make_trace(ego_x, y=ego_y, speed=speed, others=(other,))


def test_ttc_car_beside_ego_in_lane_does_not_count() -> None:
    # At 3 m/s the car's box at t+0.9 s is still > 30 deg off the ego's heading seen from its pose at t.
    result = score(_car_beside(0.0, 3.0))
    assert result.collision_types == ["lateral"] and result.nc == 1.0
    assert result.ttc == 1.0
    assert result.ttc_violation_s is None


def test_ttc_car_closing_in_beside_counts_while_spanning_lanes() -> None:
    """Not touching now, but the projected ego meets it within 0.9 s; the ego straddles two lanes."""
    n = 20
    ego_x = positions(0.0, 3.0, n)
    other_y = 1.5 + EGO_WIDTH + 0.3 - 0.5 * 0.1 * np.arange(n)  # 0.3 m gap, closing at 0.5 m/s
    other = Other(x=ego_x - 1.0, y=other_y, vx=3.0, vy=-0.5)
    result = score(make_trace(ego_x, y=1.5, speed=3.0, others=(other,)))
    assert result.ttc == 0.0
    assert result.ttc_violation_s == pytest.approx(0.0)


def test_ttc_zero_horizon_counts_a_new_overlap() -> None:
    """As NAVSIM: at the 0 s horizon a first contact counts (here: the ego straddles two lanes and the car
    beside is not behind it), though no projection reached the car before it."""
    result = score(_car_beside(1.5, 3.0))
    assert result.any_collision
    assert result.ttc == 0.0
    assert result.ttc_violation_s == pytest.approx(0.0)


def test_ttc_skips_a_car_already_in_collision() -> None:
    """A faster car brushes the ego's left side (first contact level with it, not ahead) and, still touching,
    draws 25 deg ahead: an old contact is NC's business, so TTC does not count it at any horizon."""
    n = 20
    ego_x = positions(0.0, 10.0, n)
    other = Other(x=positions(-1.0, 13.0, n), y=EGO_WIDTH - 0.2, vx=13.0)
    result = score(make_trace(ego_x, speed=10.0, others=(other,)))
    assert result.collision_types == ["lateral"] and result.nc == 1.0
    assert result.ttc == 1.0


def test_ttc_car_beside_at_speed_does_not_count() -> None:
    result = score(_car_beside(0.0, 10.0))
    assert result.collision_types == ["lateral"] and result.nc == 1.0  # side-swiped, not at fault
    assert result.ttc == 1.0


@pytest.mark.parametrize(("speed", "expected"), [(1e-3, 1.0), (0.0, 1.0), (1e-2, 0.0)])
def test_ttc_skipped_below_min_speed(speed: float, expected: float) -> None:
    n = 10
    car = Other(x=EGO_LENGTH + 0.004)  # stopped car 4 mm ahead: the 0.9 s projection at 1 cm/s reaches it
    trace = make_trace(np.zeros(n), speed=speed, others=(car,))
    ttc = score(trace).ttc
    assert ttc == expected


def test_ttc_braking_ego_violates_without_colliding() -> None:
    result = score(_braking_before_stopped_car())
    assert not result.any_collision
    assert result.ttc == 0.0
    assert result.ttc_violation_s == pytest.approx(0.9)


# -- Comfort -----------------------------------------------------------------------------------------------


def comfort_checks(trace: Trace) -> dict[str, bool]:
    """Whether each comfort bound holds at every step."""
    return {name: bool(ok.all()) for name, ok in pdms.comfortable_steps(trace).items()}


N_COMFORT = 40
T_COMFORT = np.arange(N_COMFORT) * DT


def _integrate(values: np.ndarray, start: float) -> np.ndarray:
    return start + np.concatenate([[0.0], np.cumsum(values[:-1]) * DT])


def _motion(speed: np.ndarray, accel: np.ndarray, yaw_rate: np.ndarray) -> Trace:
    """An ego time series consistent with the given speed / accel / yaw rate (heading recorded wrapped)."""
    heading = _integrate(yaw_rate, 0.0)
    x = _integrate(speed * np.cos(heading), 0.0)
    y = _integrate(speed * np.sin(heading), 0.0)
    return make_trace(x, y=y, heading=wrap_angle(heading), speed=speed, accel=accel, yaw_rate=yaw_rate)


def _constant_accel(accel: float, speed0: float) -> Trace:
    a = np.full(N_COMFORT, accel)
    return _motion(_integrate(a, speed0), a, np.zeros(N_COMFORT))


def _constant_turn(speed: float, yaw_rate: float) -> Trace:
    return _motion(np.full(N_COMFORT, speed), np.zeros(N_COMFORT), np.full(N_COMFORT, yaw_rate))


def _yaw_rate_ramp() -> Trace:
    """Yaw rate swings from -0.85 to +0.85 rad/s in 0.2 s at walking pace."""
    yaw_rate = np.clip(-0.85 + (T_COMFORT - 2.0) / 0.2 * 1.7, -0.85, 0.85)
    return _motion(np.full(N_COMFORT, 1.0), np.zeros(N_COMFORT), yaw_rate)


def _accel_ramp() -> Trace:
    """Longitudinal accel ramps from -3.8 to +2.2 m/s2 in 0.8 s (both within the accel bounds)."""
    accel = np.clip(-3.8 + (T_COMFORT - 2.0) / 0.8 * 6.0, -3.8, 2.2)
    return _motion(_integrate(accel, 20.0), accel, np.zeros(N_COMFORT))


def _lateral_accel_step() -> Trace:
    """Lateral accel steps from 0 to 4 m/s2 (yaw rate 0.2 at 20 m/s) 0.4 s before the episode ends.

    |jerk| is bounded by the change of |a| (< 6.4 m/s2 while the accel bounds hold) in the interior
    of the episode, so the jerk bound alone can only be broken at the end, where the Savitzky-Golay
    filter extrapolates its edge polynomial (the start is padded with the spawn state); this step is
    placed there on purpose.
    """
    yaw_rate = np.where(np.arange(N_COMFORT) < N_COMFORT - 4, 0.0, 0.2)
    return _motion(np.full(N_COMFORT, 20.0), np.zeros(N_COMFORT), yaw_rate)


COMFORT_CASES = {
    "min_lon_accel": lambda: _constant_accel(-5.0, 20.0),
    "max_lon_accel": lambda: _constant_accel(3.0, 5.0),
    "max_abs_lat_accel": lambda: _constant_turn(10.0, 0.6),  # 6 m/s2 lateral, 0.6 rad/s yaw rate
    "max_abs_yaw_rate": lambda: _constant_turn(2.0, 1.2),  # 2.4 m/s2 lateral
    "max_abs_yaw_accel": _yaw_rate_ramp,
    "max_abs_lon_jerk": _accel_ramp,
    "max_abs_jerk": _lateral_accel_step,
}


@pytest.mark.parametrize("bound", list(COMFORT_CASES))
def test_each_comfort_bound_alone_flips_comfort(bound: str) -> None:
    trace = COMFORT_CASES[bound]()
    checks = comfort_checks(trace)
    assert not checks[bound]
    assert all(ok for name, ok in checks.items() if name != bound), checks
    c, fraction = pdms.comfort(trace)
    assert c == 0.0
    assert fraction < 1.0
    assert score(trace).comfort == 0.0


def test_smooth_constant_speed_is_comfortable() -> None:
    trace = make_trace(positions(0.0, 15.0, N_COMFORT), speed=15.0)
    assert all(comfort_checks(trace).values())
    assert pdms.comfort(trace) == (1.0, 1.0)
    result = score(trace)
    assert result.comfort == 1.0
    assert result.comfortable_fraction == 1.0


def test_the_spawn_state_pads_the_start() -> None:
    """A car spawned at 25 m/s that brakes at 2 m/s2 from the second step: the only jerk is that step,
    2 m/s3 through the 15-sample derivative (its slope of a step H is H per second), not the edge filter's
    extrapolation."""
    accel = np.r_[0.0, np.full(N_COMFORT - 1, -2.0)]
    trace = _motion(_integrate(accel, 25.0), accel, np.zeros(N_COMFORT))
    lon_jerk = pdms.comfort_signals(trace)["lon_jerk"]
    assert np.abs(lon_jerk).max() == pytest.approx(2.0, abs=0.05)
    assert pdms.comfort(trace) == (1.0, 1.0)


def test_yaw_rate_is_filtered_over_5_samples() -> None:
    """Half a second at 1.1 rad/s breaks the 0.95 rad/s bound; a 15-sample filter would average it to 0.5."""
    yaw_rate = np.where((T_COMFORT >= 1.5) & (T_COMFORT < 2.0), 1.1, 0.0)
    trace = _motion(np.full(N_COMFORT, 1.0), np.zeros(N_COMFORT), yaw_rate)
    assert np.abs(pdms.comfort_signals(trace)["yaw_rate"]).max() == pytest.approx(1.1, abs=0.02)
    assert not comfort_checks(trace)["max_abs_yaw_rate"]


def test_gentle_curve_is_comfortable() -> None:
    trace = _constant_turn(10.0, 0.2)  # 2 m/s2 lateral
    assert pdms.comfort(trace) == (1.0, 1.0)


# -- EP ----------------------------------------------------------------------------------------------------


def test_progress_along_route() -> None:
    trace = make_trace(positions(3.0, 10.0, 21), speed=10.0)  # x from 3 to 23
    assert pdms.progress_along_route(trace) == pytest.approx(20.0)
    backwards = make_trace(positions(3.0, -1.0, 21), speed=1.0)
    assert pdms.progress_along_route(backwards) == 0.0


def test_ep_caps_at_one() -> None:
    trace = make_trace(positions(0.0, 10.0, 21), speed=10.0)  # 20 m
    assert score(trace, reference=15.0).ep == 1.0
    assert pdms.ego_progress(50.0, 40.0) == 1.0


def test_ep_is_progress_over_reference() -> None:
    trace = make_trace(positions(0.0, 10.0, 21), speed=10.0)  # 20 m
    result = score(trace, reference=80.0)
    assert result.ep == pytest.approx(0.25)
    assert result.progress_m == pytest.approx(20.0)
    assert result.reference_progress_m == 80.0
    assert pdms.ego_progress(30.0, 60.0) == pytest.approx(0.5)


def test_ep_is_one_when_reference_makes_under_5m() -> None:
    stopped = make_trace(np.zeros(21), speed=0.0)
    assert score(stopped, reference=4.9).ep == 1.0
    assert score(stopped, reference=None).ep == 1.0
    assert score(stopped, reference=5.0).ep == 0.0
    assert pdms.ego_progress(0.0, 4.99) == 1.0


# -- PDMS --------------------------------------------------------------------------------------------------


def test_combine_formula() -> None:
    assert pdms.combine(1.0, 1.0, 1.0, 1.0, 1.0) == pytest.approx(1.0)
    assert pdms.combine(1.0, 1.0, 0.0, 0.5, 1.0) == pytest.approx((5 * 0 + 5 * 0.5 + 2 * 1) / 12)
    assert pdms.combine(0.5, 1.0, 1.0, 0.4, 0.0) == pytest.approx(0.5 * (5 + 2) / 12)
    assert pdms.combine(1.0, 0.0, 1.0, 1.0, 1.0) == 0.0


def _braking_before_stopped_car() -> Trace:
    """Ego from 10 m/s braking at 4 m/s2 for 2.3 s (12.42 m) behind a stopped car whose rear is at x=15.5:
    no contact, but the constant-speed projection reaches the car from t = 0.9 s."""
    n = 24
    t = np.arange(n) * DT
    speed = 10.0 - 4.0 * t
    x = 10.0 * t - 2.0 * t**2
    car = Other(x=18.0)
    return make_trace(x, speed=speed, accel=-4.0, others=(car,))


def test_pdms_known_case() -> None:
    trace = _braking_before_stopped_car()
    progress = 10.0 * 2.3 - 2.0 * 2.3**2
    result = score(trace, reference=2 * progress)
    assert (result.nc, result.dac, result.ttc, result.comfort) == (1.0, 1.0, 0.0, 1.0)
    assert result.ep == pytest.approx(0.5)
    assert result.pdms == pytest.approx(result.nc * result.dac * (5 * 0.0 + 5 * 0.5 + 2 * 1.0) / 12)
    assert result.pdms == pytest.approx(0.375)
    assert result.progress_m == pytest.approx(progress)
    assert result.duration_s == pytest.approx(2.3)


def test_clean_drive_scores_one() -> None:
    trace = make_trace(positions(0.0, 15.0, 40), speed=15.0)
    result = score(trace, reference=50.0)
    assert result.pdms == pytest.approx(1.0)
    assert not result.any_collision and not result.off_road and result.failure is None


def test_failed_episode_scores_zero_with_reason() -> None:
    trace = make_trace(positions(0.0, 15.0, 40), speed=15.0, meta={"failure": "agent error: boom"})
    result = score(trace, reference=50.0)
    assert result.failure == "agent error: boom"
    assert (result.pdms, result.epdms) == (0.0, 0.0)
    assert (result.nc, result.dac, result.ttc, result.comfort, result.ep, result.tlc) == (None,) * 6
    assert result.progress_m == pytest.approx(15.0 * DT * 39)  # what it drove before failing is kept


def test_empty_trace_is_a_failure() -> None:
    result = score(make_trace(np.zeros(1), speed=25.0), reference=50.0)
    assert result.failure == "empty trace"
    assert result.pdms == 0.0
    assert result.mean_speed is None and result.progress_m is None  # nothing was driven


# -- persistence -------------------------------------------------------------------------------------------


def test_trace_save_load_round_trip(tmp_path) -> None:
    n = 30
    ego_x = positions(0.0, 15.0, n)
    others = (
        Other(x=positions(12.0, 5.0, n), vx=5.0),
        Other(x=40.0, y=4.0, kind=AgentKind.STATIC, length=1.0, width=1.0, valid=np.arange(n) < 15),
    )
    trace = make_trace(ego_x, speed=15.0, others=others)
    path = tmp_path / "sub" / "trace.npz"
    trace.save(path)
    loaded = Trace.load(path)
    assert loaded.meta == trace.meta
    for name in ("t", "ego", "agent_ids", "agent_xy", "agent_kind", "agent_velocity"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(trace, name))
    np.testing.assert_array_equal(loaded.route.centerline, trace.route.centerline)
    assert loaded.lanes.successors == trace.lanes.successors
    original = score(trace, reference=30.0).to_dict()
    assert original["collision_types"] == ["front"]
    assert score(loaded, reference=30.0).to_dict() == original
