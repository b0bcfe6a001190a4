"""Lane-following building blocks shared by the rule-based agents (IDM, PDM-Closed).

A :class:`LanePath` is a lane centreline continued through its successors, on which
an IDM longitudinal profile is rolled out; poses along it blend out the ego's
current lateral offset so a lane change is one path with a large offset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from simbench.control import PLAN_DT, PLAN_STEPS, Plan
from simbench.geometry import (
    interpolate_polyline,
    polyline_arclength,
    project_on_polyline,
    resample_polyline,
    to_local,
    wrap_angle,
)
from simbench.world import STOP_SIGNALS, LaneType, World

PATH_SPACING = 1.0  # metres between path points
LANE_CHANGE_LAT_ACCEL = 1.5  # m/s^2: the peak lateral acceleration a plan back to a lane centre asks for
MIN_SETTLE_S = 1.0  # s: the shortest return to the centreline (for small offsets)
MAX_LAT_ACCEL = 2.5  # m/s^2 allowed in curves when choosing speeds
COMFORT_DECEL = 1.5  # m/s^2 used to slow down ahead of curves
CURVE_LOOKAHEAD_S = 1.5


@dataclass(frozen=True)
class IDMParams:
    max_accel: float = 1.5
    comfort_decel: float = 2.0
    max_decel: float = 6.0
    time_headway: float = 1.5
    min_gap: float = 3.0
    delta: float = 4.0


@dataclass(frozen=True)
class LanePath:
    lanes: tuple[int, ...]
    points: np.ndarray  # [P, 2]
    stations: np.ndarray  # [P]
    headings: np.ndarray  # [P]
    speed_envelope: np.ndarray  # [P] highest speed that can still make the curves ahead comfortably
    ego_station: float
    ego_offset: float  # left positive
    width: float
    stop_station: float  # first red / yellow stop line ahead (inf if none)

    def leader(self, world: World, lateral_margin: float = 0.3, yield_to_merging: bool = False) -> tuple[float, float]:
        """Bumper-to-bumper gap and along-path speed of the nearest agent ahead on this path (inf, 0 if none);
        a red stop line counts as a stopped leader. With yield_to_merging, a vehicle ahead on an adjacent
        merging (ramp) lane counts as if already in this lane: it is about to cut in."""
        gap, speed = self.stop_station - self.ego_station - 0.5 * world.ego.length, 0.0
        agents = world.agents
        if len(agents):
            near = np.linalg.norm(agents.xy - world.ego.xy, axis=-1) < 150.0
            if near.any():
                station, lateral = project_on_polyline(agents.xy[near], self.points)
                path_heading = np.interp(station, self.stations, np.unwrap(self.headings))
                aligned = np.abs(wrap_angle(agents.heading[near] - path_heading)) < np.pi / 3
                inside = (station > self.ego_station) & (station < self.stations[-1] - 1.0)
                on_lane = np.abs(lateral) < 0.5 * self.width + lateral_margin
                if yield_to_merging and not (world.lanes.types[list(self.lanes)] == LaneType.RAMP).any():
                    ramp = world.lanes.lane_membership(agents.xy[near])[:, world.lanes.types == LaneType.RAMP]
                    on_lane |= ramp.any(axis=1) & (np.abs(lateral) < 1.5 * self.width)
                ahead = aligned & inside & on_lane
                if ahead.any():
                    gaps = station[ahead] - self.ego_station - 0.5 * (world.ego.length + agents.length[near][ahead])
                    best = int(np.argmin(gaps))
                    if gaps[best] < gap:
                        along = np.stack([np.cos(path_heading[ahead]), np.sin(path_heading[ahead])], -1)
                        gap = float(gaps[best])
                        speed = float(max(0.0, (agents.velocity[near][ahead] * along).sum(-1)[best]))
        return gap, speed


def current_lane(world: World) -> int:
    """The lane under the ego centre best aligned with its heading (the nearest one when off-road)."""
    lanes = world.lanes
    ego = world.ego
    member = np.nonzero(lanes.lane_membership(ego.xy[None])[0])[0]
    on_route = np.isin(member, world.route.lanes)
    if on_route.any():  # at a fork, a connector that leaves the route (a roundabout exit) is not our lane
        member = member[on_route | (lanes.types[member] != LaneType.JUNCTION)]
    candidates = member if len(member) else np.arange(len(lanes))
    best, best_cost = int(candidates[0]), np.inf
    for lane in candidates:
        line = lanes.centerlines[lane]
        station, lateral = project_on_polyline(ego.xy[None], line)
        _, heading = interpolate_polyline(line, station)
        misalignment = abs(float(wrap_angle(heading[0] - ego.heading)))
        cost = abs(float(lateral[0])) + 10.0 * misalignment
        if world.route.lanes and lane in world.route.lanes:
            cost -= 0.5  # on overlapping junction lanes, prefer the one the route takes
        if cost < best_cost:
            best, best_cost = int(lane), cost
    return best


def _next_lane(world: World, lane: int, visited: set[int]) -> int | None:
    successors = [s for s in world.lanes.successors[lane] if s not in visited]
    if not successors:
        return None
    on_route = [s for s in successors if s in world.route.lanes]
    if on_route:
        return on_route[0]
    line = world.lanes.centerlines[lane]
    end_heading = np.arctan2(*(line[-1] - line[-2])[::-1])

    def turn(s: int) -> float:
        nxt = world.lanes.centerlines[s]
        return abs(float(wrap_angle(np.arctan2(*(nxt[min(3, len(nxt) - 1)] - nxt[0])[::-1]) - end_heading)))

    candidates = [s for s in successors if world.lanes.types[s] != LaneType.RAMP] or successors
    return min(candidates, key=turn)


def lane_path(world: World, lane: int, length_ahead: float = 160.0) -> LanePath:
    """The centreline of `lane` and its successors (route first, else straightest), from behind the ego to
    `length_ahead` metres past it."""
    lanes = world.lanes
    chain = [lane]
    predecessors = [p for p in lanes.predecessors[lane] if p in world.route.lanes] or list(lanes.predecessors[lane])
    total = polyline_arclength(lanes.centerlines[lane])[-1]  # what lies ahead: a long predecessor must not count
    if predecessors:
        chain.insert(0, predecessors[0])
    while total < length_ahead + 60.0:
        nxt = _next_lane(world, chain[-1], set(chain))
        if nxt is None:
            break
        chain.append(nxt)
        total += polyline_arclength(lanes.centerlines[nxt])[-1]
    raw = np.concatenate([lanes.centerlines[i] for i in chain])
    keep = np.concatenate([[True], np.linalg.norm(np.diff(raw, axis=0), axis=-1) > 1e-3])
    points = resample_polyline(raw[keep], PATH_SPACING)
    if len(points) < 2:
        points = np.stack([points[0], points[0] + np.array([np.cos(world.ego.heading), np.sin(world.ego.heading)])])
    stations = polyline_arclength(points)
    delta = np.diff(points, axis=0)
    headings = np.arctan2(delta[:, 1], delta[:, 0])
    headings = np.append(headings, headings[-1])
    station, offset = project_on_polyline(world.ego.xy[None], points)
    stop_station = _stop_station(world, chain, points)
    return LanePath(
        lanes=tuple(chain),
        points=points,
        stations=stations,
        headings=headings,
        speed_envelope=_speed_envelope(stations, headings, float(lanes.speed_limits[lane]), world.speed_range[1]),
        ego_station=float(station[0]),
        ego_offset=float(offset[0]),
        width=float(lanes.widths[lane]),
        stop_station=stop_station if stop_station > station[0] else np.inf,
    )


def _stop_station(world: World, chain: list[int], points: np.ndarray) -> float:
    for lane in chain:
        if world.signals[lane] in STOP_SIGNALS:
            end = world.lanes.centerlines[lane][-1]
            return float(project_on_polyline(end[None], points)[0][0])
    return np.inf


def _speed_envelope(stations: np.ndarray, headings: np.ndarray, speed_limit: float, max_speed: float) -> np.ndarray:
    """Per path point: the speed limit, capped by curvature and by braking comfortably for what follows."""
    heading = np.unwrap(headings)
    curvature = np.abs(np.gradient(heading, stations + 1e-9 * np.arange(len(stations))))
    kernel = np.ones(5) / 5.0
    curvature = np.convolve(curvature, kernel, mode="same")
    allowed = np.minimum(min(speed_limit, max_speed), np.sqrt(MAX_LAT_ACCEL / np.maximum(curvature, 1e-6)))
    # Python floats: the same IEEE operations as on numpy scalars (** is pow() in both), ~10x faster
    envelope, station = allowed.tolist(), stations.tolist()
    for i in range(len(envelope) - 2, -1, -1):
        step = station[i + 1] - station[i]
        envelope[i] = min(envelope[i], math.sqrt(envelope[i + 1] ** 2 + 2.0 * COMFORT_DECEL * step))
    return np.array(envelope, dtype=float)


def idm_rollout(
    path: LanePath,
    speed0: float,
    target_speeds: np.ndarray,
    leader_gap: float,
    leader_speed: float,
    dt: float = 0.1,
    horizon_s: float = PLAN_STEPS * PLAN_DT,
    params: IDMParams = IDMParams(),
) -> tuple[np.ndarray, np.ndarray]:
    """IDM behind a constant-speed leader, vectorised over target speeds: stations and speeds [K, T]."""
    n_steps = int(round(horizon_s / dt))
    k = len(target_speeds)
    s = np.full(k, path.ego_station)
    v = np.full(k, max(speed0, 0.0))
    gap0 = leader_gap
    stations, speeds = np.zeros((k, n_steps)), np.zeros((k, n_steps))
    for step in range(n_steps):
        t = step * dt
        # The curve envelope where the car will be in CURVE_LOOKAHEAD_S: IDM's free-road term brakes gently and
        # late, so aiming at the envelope under the car itself would enter a bend too fast.
        desired = np.minimum(target_speeds, np.interp(s + v * CURVE_LOOKAHEAD_S, path.stations, path.speed_envelope))
        desired = np.maximum(desired, 0.1)
        # Improved IDM free-road term: above the desired speed, slow down at most at the comfortable rate.
        ratio = v / desired
        exponent = params.max_accel * params.delta / params.comfort_decel
        free = np.where(
            ratio <= 1.0,
            1.0 - ratio**params.delta,
            -(params.comfort_decel / params.max_accel) * (1.0 - np.maximum(ratio, 1.0) ** (-exponent)),
        )
        if np.isfinite(gap0):
            gap = gap0 + leader_speed * t - (s - path.ego_station)
            closing = v - leader_speed
            wanted = params.min_gap + np.maximum(
                0.0, v * params.time_headway + v * closing / (2.0 * np.sqrt(params.max_accel * params.comfort_decel))
            )
            interaction = (wanted / np.maximum(gap, 0.1)) ** 2
        else:
            interaction = 0.0
        accel = np.clip(params.max_accel * (free - interaction), -params.max_decel, params.max_accel)
        new_v = np.maximum(v + accel * dt, 0.0)
        s = s + 0.5 * (v + new_v) * dt
        v = new_v
        stations[:, step], speeds[:, step] = s, v
    return stations, speeds


def lateral_profile(offset0: float, rate0: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(offset, its rate) at times t: a cubic from the ego's lateral offset and lateral speed to the centreline.

    The settle time grows with the offset so that the peak lateral acceleration stays near
    LANE_CHANGE_LAT_ACCEL, and shrinks as the offset does: replanning every 0.5 s from the current state
    finishes a lane change in finite time instead of creeping across the lane line.
    """
    settle = max(MIN_SETTLE_S, float(np.sqrt(6.0 * abs(offset0) / LANE_CHANGE_LAT_ACCEL)))
    if rate0 * offset0 > 0.0:  # drifting away from the centre: turn back now rather than plan an overshoot
        rate0 = 0.0
    u = np.clip(t / settle, 0.0, 1.0)
    offset = offset0 * (2 * u**3 - 3 * u**2 + 1) + rate0 * settle * (u**3 - 2 * u**2 + u)
    rate = (offset0 * (6 * u**2 - 6 * u) + rate0 * settle * (3 * u**2 - 4 * u + 1)) / settle
    return offset, np.where(u < 1.0, rate, 0.0)


def poses_along(path: LanePath, stations: np.ndarray, lateral_rate: float, dt: float = 0.1) -> np.ndarray:
    """World poses [K, T, 3] at the given stations, the ego's lateral offset (moving at lateral_rate, m/s left)
    blended out smoothly."""
    k, n_steps = stations.shape
    t = (np.arange(n_steps) + 1) * dt
    offset, d_offset = lateral_profile(path.ego_offset, lateral_rate, t)
    centre, heading = interpolate_polyline(path.points, stations.reshape(-1))
    centre, heading = centre.reshape(k, n_steps, 2), heading.reshape(k, n_steps)
    normal = np.stack([-np.sin(heading), np.cos(heading)], -1)
    xy = centre + offset[None, :, None] * normal
    speed = np.maximum(np.gradient(stations, dt, axis=1), 0.5)
    heading = heading + np.arctan2(d_offset[None], speed)
    return np.concatenate([xy, heading[..., None]], -1)


def lateral_rate(world: World, path: LanePath) -> float:
    """The ego's speed across the path (m/s, left positive)."""
    _, heading = interpolate_polyline(path.points, np.array([path.ego_station]))
    return float(world.ego.speed * np.sin(wrap_angle(world.ego.heading - heading[0])))


def plan_from_world_poses(world: World, poses: np.ndarray, dt: float = 0.1) -> np.ndarray:
    """Sample world poses [T, 3] at the plan's 0.5 s steps and express them in the ego frame -> [8, 3]."""
    stride = int(round(PLAN_DT / dt))
    picked = poses[stride - 1 :: stride][:PLAN_STEPS]
    local = to_local(picked[:, :2], world.ego.xy, world.ego.heading)
    return np.concatenate([local, wrap_angle(picked[:, 2:] - world.ego.heading)], -1)


def neighbour_lanes(world: World, lane: int) -> list[int]:
    """Lanes one lane-width to either side of `lane`, heading the same way (not junction connectors, and no
    on-ramp unless the ego is on one: a ramp ends, so changing into it leads off the road)."""
    lanes = world.lanes
    ego = world.ego
    width = lanes.widths[lane]
    _, own_offset = project_on_polyline(ego.xy[None], lanes.centerlines[lane])
    excluded = {LaneType.JUNCTION} if lanes.types[lane] == LaneType.RAMP else {LaneType.JUNCTION, LaneType.RAMP}
    result = []
    for other in range(len(lanes)):
        if other == lane or lanes.types[other] in excluded or lanes.types[lane] == LaneType.JUNCTION:
            continue
        line = lanes.centerlines[other]
        station, offset = project_on_polyline(ego.xy[None], line)
        if not (0.0 < station[0] < polyline_arclength(line)[-1] - 10.0):
            continue
        _, heading = interpolate_polyline(line, station)
        if abs(float(wrap_angle(heading[0] - ego.heading))) > np.pi / 6:
            continue
        shift = abs(float(offset[0] - own_offset[0]))
        if 0.6 * width < shift < 1.4 * width:
            result.append(other)
    return result


def straight_plan(speed: float) -> Plan:
    """Constant speed straight ahead in the ego frame."""
    t = (np.arange(PLAN_STEPS) + 1) * PLAN_DT
    return Plan(np.stack([speed * t, np.zeros_like(t), np.zeros_like(t)], -1))
