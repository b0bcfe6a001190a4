"""Lane-following building blocks shared by the rule-based agents (IDM, PDM-Closed).

A :class:`LanePath` is a lane centreline continued through its successors, on which
an IDM longitudinal profile is rolled out; poses along it blend out the ego's
current lateral offset so a lane change is one path with a large offset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from simbench.control import PLAN_DT, PLAN_STEPS, Plan
from simbench.geometry import (
    PolylineProjector,
    clip_float,
    interp_float,
    maximum_float,
    minimum_float,
    polyline_arclength,
    resample_polyline,
    to_local,
    wrap_angle,
)
from simbench.world import STOP_SIGNALS, LaneMap, LaneType, Route, World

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
    # The path's points with their segments computed once (shared by every LanePath of the same lanes).
    shape: _PathShape | None = field(default=None, repr=False, compare=False)

    @cached_property
    def projector(self) -> PolylineProjector:
        return self.shape.projector if self.shape is not None else PolylineProjector(self.points)

    @cached_property
    def _unwrapped_headings(self) -> np.ndarray:
        return self.shape.unwrapped_headings if self.shape is not None else np.unwrap(self.headings)

    @cached_property
    def interp_lists(self) -> tuple[list[float], list[float]]:
        """stations and speed_envelope as lists of floats (for the float IDM rollout)."""
        return np.asarray(self.stations, dtype=float).tolist(), np.asarray(self.speed_envelope, dtype=float).tolist()

    @cached_property
    def _leaders(self) -> dict:
        return {}

    def leader(self, world: World, lateral_margin: float = 0.3, yield_to_merging: bool = False) -> tuple[float, float]:
        """Bumper-to-bumper gap and along-path speed of the nearest agent ahead on this path (inf, 0 if none);
        a red stop line counts as a stopped leader. With yield_to_merging, a vehicle ahead on an adjacent
        merging (ramp) lane counts as if already in this lane: it is about to cut in."""
        key = (lateral_margin, yield_to_merging)
        known = self._leaders.get(key)
        if known is not None and known[0] is world:  # asked again for the same world (a planner's own lane)
            return known[1]
        result = self._leader(world, lateral_margin, yield_to_merging)
        self._leaders[key] = (world, result)
        return result

    def _leader(self, world: World, lateral_margin: float, yield_to_merging: bool) -> tuple[float, float]:
        gap, speed = self.stop_station - self.ego_station - 0.5 * world.ego.length, 0.0
        agents = world.agents
        if len(agents):
            dx, dy = agents.xy[:, 0] - world.ego.x, agents.xy[:, 1] - world.ego.y
            near = np.sqrt(dx * dx + dy * dy) < 150.0  # np.linalg.norm(xy - ego, axis=-1): the same operations
            if near.any():
                station, lateral = self.projector.project(agents.xy[near])
                path_heading = np.interp(station, self.stations, self._unwrapped_headings)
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
    member = _lanes_under(world, float(world.ego.x), float(world.ego.y))
    route = set(world.route.lanes)
    on_route = np.array([lane in route for lane in member.tolist()], dtype=bool)  # np.isin, without its ~10 us
    if on_route.any():  # at a fork, a connector that leaves the route (a roundabout exit) is not our lane
        member = member[on_route | (lanes.types[member] != LaneType.JUNCTION)]
    candidates = member if len(member) else np.arange(len(lanes))
    best, best_cost = int(candidates[0]), np.inf
    x, y = float(world.ego.x), float(world.ego.y)
    for lane in candidates:
        projector = lanes.projector(lane)
        station, lateral = _project(projector, x, y)
        misalignment = abs(_wrap(projector.heading_at(station) - world.ego.heading))
        cost = abs(lateral) + 10.0 * misalignment
        if world.route.lanes and lane in world.route.lanes:
            cost -= 0.5  # on overlapping junction lanes, prefer the one the route takes
        if cost < best_cost:
            best, best_cost = int(lane), cost
    return best


def _lanes_under(world: World, x: float, y: float) -> np.ndarray:
    """``np.nonzero(world.lanes.lane_membership([[x, y]])[0])[0]``: LaneMap's tests (segment rectangles,
    vertex discs) on the segments of the lanes whose bounding box lies within half their width of the
    point (no other lane can contain it), element by element as lane_membership computes them."""
    memo, lanes = _memo(world), world.lanes
    below, above = memo.box_low - (x, y), (x, y) - memo.box_high
    box_distance = np.hypot(
        np.maximum(np.maximum(below[:, 0], above[:, 0]), 0.0), np.maximum(np.maximum(below[:, 1], above[:, 1]), 0.0)
    )
    near = np.flatnonzero(~(box_distance > 0.5 * lanes.widths + NEIGHBOUR_SLACK))
    if not len(near):
        return near.astype(np.int64)
    segments = np.concatenate([memo.lane_segments[lane] for lane in near])
    rel_x, rel_y = x - lanes.seg_start[segments, 0], y - lanes.seg_start[segments, 1]
    dir_x, dir_y = lanes.seg_dir[segments, 0], lanes.seg_dir[segments, 1]
    along = rel_x * dir_x + rel_y * dir_y
    across = rel_x * dir_y - rel_y * dir_x
    half_width = 0.5 * lanes.widths[lanes.seg_lane[segments]]
    inside = (along >= 0) & (along <= lanes.seg_len[segments]) & (np.abs(across) <= half_width)
    member = set(lanes.seg_lane[segments[inside]].tolist())
    vertices = np.concatenate([memo.lane_vertices[lane] for lane in near])
    if len(vertices):
        gap_x, gap_y = x - lanes.vertices[vertices, 0], y - lanes.vertices[vertices, 1]
        on_disc = np.sqrt(gap_x * gap_x + gap_y * gap_y) <= 0.5 * lanes.widths[lanes.vertex_lane[vertices]]
        member.update(lanes.vertex_lane[vertices[on_disc]].tolist())
    return np.array(sorted(member), dtype=np.int64)


def _wrap(angle: float) -> float:
    """``float(wrap_angle(angle))`` of a float (Python's % is numpy's fmod-based rule)."""
    return (float(angle) + math.pi) % (2.0 * math.pi) - math.pi


SHORT_POLYLINE = 32  # segments up to which one point is projected in Python rather than with numpy


def _project(projector: PolylineProjector, x: float, y: float) -> tuple[float, float]:
    """``project_on_polyline([[x, y]], polyline)`` as floats, the faster way for the polyline's length."""
    if len(projector) <= SHORT_POLYLINE + 1:
        return projector.project_point(x, y)
    return projector.project_near(x, y)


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


@dataclass(frozen=True)
class _PathShape:
    """What a LanePath of a given lane is, whatever the ego's pose: the chain of lanes and its resampled
    centreline, computed once per episode (the lane map and the route do not change)."""

    chain: tuple[int, ...]
    points: np.ndarray
    stations: np.ndarray
    headings: np.ndarray
    speed_envelope: np.ndarray
    projector: PolylineProjector
    unwrapped_headings: np.ndarray


class _EpisodeMemo:
    """Per-episode constants of the lane map and route the planners ask about at every plan."""

    def __init__(self, lanes: LaneMap, route: Route) -> None:
        self.lanes, self.route = lanes, route
        self.shapes: dict[tuple, _PathShape | None] = {}
        self.lengths = [float(polyline_arclength(line)[-1]) for line in lanes.centerlines]
        boxes = [(line.min(axis=0), line.max(axis=0)) for line in lanes.centerlines]
        self.box_low = np.array([low for low, _ in boxes], dtype=float).reshape(-1, 2)
        self.box_high = np.array([high for _, high in boxes], dtype=float).reshape(-1, 2)
        # each lane's rows in LaneMap's flattened segments and vertices
        self.lane_segments = [np.flatnonzero(lanes.seg_lane == lane) for lane in range(len(lanes))]
        self.lane_vertices = [np.flatnonzero(lanes.vertex_lane == lane) for lane in range(len(lanes))]


_MEMO: _EpisodeMemo | None = None


def _memo(world: World) -> _EpisodeMemo:
    """The memo of this world's lane map and route (one episode at a time: another map replaces it)."""
    global _MEMO
    memo = _MEMO
    if memo is None or memo.lanes is not world.lanes or memo.route is not world.route:
        memo = _MEMO = _EpisodeMemo(world.lanes, world.route)
    return memo


def _path_shape(world: World, lane: int, length_ahead: float) -> tuple[tuple[int, ...], np.ndarray, _PathShape | None]:
    """The chain and resampled centreline of lane_path(world, lane, length_ahead), and their shape (None for
    a degenerate path of under two points, whose second point depends on the ego's heading)."""
    memo = _memo(world)
    key = (lane, length_ahead, world.speed_range[1])
    known = memo.shapes.get(key)
    if known is not None:
        return known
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
    shape = None
    if len(points) >= 2:
        shape = _shape_of(tuple(chain), points, float(lanes.speed_limits[lane]), world.speed_range[1])
    known = memo.shapes[key] = (tuple(chain), points, shape)
    return known


def _shape_of(chain: tuple[int, ...], points: np.ndarray, speed_limit: float, max_speed: float) -> _PathShape:
    stations = polyline_arclength(points)
    delta = np.diff(points, axis=0)
    headings = np.arctan2(delta[:, 1], delta[:, 0])
    headings = np.append(headings, headings[-1])
    envelope = _speed_envelope(stations, headings, speed_limit, max_speed)
    shape = _PathShape(chain, points, stations, headings, envelope, PolylineProjector(points), np.unwrap(headings))
    for array in (points, stations, headings, envelope, shape.unwrapped_headings):
        array.flags.writeable = False  # shared by every LanePath of this lane in the episode
    return shape


def lane_path(world: World, lane: int, length_ahead: float = 160.0) -> LanePath:
    """The centreline of `lane` and its successors (route first, else straightest), from behind the ego to
    `length_ahead` metres past it."""
    lanes = world.lanes
    chain, points, shape = _path_shape(world, lane, length_ahead)
    if shape is None:  # under two points: a unit step along the ego's heading
        points = np.stack([points[0], points[0] + np.array([np.cos(world.ego.heading), np.sin(world.ego.heading)])])
        shape = _shape_of(chain, points, float(lanes.speed_limits[lane]), world.speed_range[1])
    station, offset = _project(shape.projector, float(world.ego.x), float(world.ego.y))
    stop_station = _stop_station(world, shape)
    return LanePath(
        lanes=shape.chain,
        points=shape.points,
        stations=shape.stations,
        headings=shape.headings,
        speed_envelope=shape.speed_envelope,
        ego_station=station,
        ego_offset=offset,
        width=float(lanes.widths[lane]),
        stop_station=stop_station if stop_station > station else np.inf,
        shape=shape,
    )


def _stop_station(world: World, shape: _PathShape) -> float:
    for lane in shape.chain:
        if world.signals[lane] in STOP_SIGNALS:
            end = world.lanes.centerlines[lane][-1]
            return _project(shape.projector, float(end[0]), float(end[1]))[0]
    return np.inf


def junction_entry(world: World, lane: int, path: LanePath) -> float:
    """Station on `path` (the LanePath of `lane`) where its first junction lane past `lane` begins: the line
    a car that must give way stops at (inf when `lane` is itself in a junction, or no junction lies ahead)."""
    lanes = world.lanes
    if lanes.types[lane] == LaneType.JUNCTION:
        return np.inf
    ahead = path.lanes[path.lanes.index(lane) + 1 :]
    for successor in ahead:
        if lanes.types[successor] == LaneType.JUNCTION:
            start = lanes.centerlines[successor][0]
            station = _project(path.projector, float(start[0]), float(start[1]))[0]
            return station if station > path.ego_station else np.inf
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
    if _float_rollout_applies(params, target_speeds, leader_gap, leader_speed):
        # Each target speed's rollout is independent of the others: the same operations on Python floats
        # (numpy's own power ufunc) give the same bits, several times faster for the few targets planners use.
        rows = [
            _rollout_floats(path, speed0, target, leader_gap, leader_speed, dt, n_steps, params)
            for target in target_speeds.tolist()
        ]
        return (
            np.array([r[0] for r in rows], dtype=float).reshape(-1, n_steps),
            np.array([r[1] for r in rows], dtype=float).reshape(-1, n_steps),
        )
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


# Exponents numpy's ``array ** exponent`` does not hand to its power ufunc (it squares, takes the root...).
_SPECIAL_POWERS = (-1.0, 0.0, 0.5, 1.0, 2.0)
FLOAT_ROLLOUT_MAX_TARGETS = 8  # more targets than this: the vectorised rollout is the faster


def _float_rollout_applies(params: IDMParams, target_speeds: np.ndarray, gap: float, leader_speed: float) -> bool:
    """Whether the float rollout reproduces the numpy one: numpy float64 targets and plain numbers (the
    power exponents the same ufunc on both)."""
    exponent = params.max_accel * params.delta / params.comfort_decel
    return (
        isinstance(target_speeds, np.ndarray)
        and target_speeds.dtype == np.float64
        and target_speeds.ndim == 1
        and len(target_speeds) <= FLOAT_ROLLOUT_MAX_TARGETS
        and all(type(x) in (float, int) for x in (gap, leader_speed, *vars(params).values()))
        and float(params.delta) not in _SPECIAL_POWERS
        and -float(exponent) not in _SPECIAL_POWERS
    )


def _rollout_floats(
    path: LanePath,
    speed0: float,
    target: float,
    gap0: float,
    leader_speed: float,
    dt: float,
    n_steps: int,
    params: IDMParams,
) -> tuple[list[float], list[float]]:
    """One target speed of :func:`idm_rollout`, on Python floats (numpy semantics of minimum, maximum and
    clip; numpy's power ufunc; ``x ** 2`` of an array is x * x)."""
    station_list, envelope_list = path.interp_lists
    ego_station = float(path.ego_station)
    s, v = ego_station, float(max(speed0, 0.0))
    max_accel, comfort_decel, max_decel = params.max_accel, params.comfort_decel, params.max_decel
    delta, exponent = params.delta, params.max_accel * params.delta / params.comfort_decel
    brake_scale = -(comfort_decel / max_accel)
    finite_gap = math.isfinite(gap0)
    sqrt_ab = 2.0 * float(np.sqrt(max_accel * comfort_decel))
    power = np.power
    stations, speeds = [], []
    for step in range(n_steps):
        t = step * dt
        desired = minimum_float(target, interp_float(s + v * CURVE_LOOKAHEAD_S, station_list, envelope_list))
        desired = maximum_float(desired, 0.1)
        ratio = v / desired
        if ratio <= 1.0:
            free = 1.0 - float(power(ratio, delta))
        else:
            free = brake_scale * (1.0 - float(power(maximum_float(ratio, 1.0), -exponent)))
        if finite_gap:
            gap = gap0 + leader_speed * t - (s - ego_station)
            closing = v - leader_speed
            wanted = params.min_gap + maximum_float(0.0, v * params.time_headway + v * closing / sqrt_ab)
            quotient = wanted / maximum_float(gap, 0.1)
            interaction = quotient * quotient
        else:
            interaction = 0.0
        accel = clip_float(max_accel * (free - interaction), -max_decel, max_accel)
        new_v = maximum_float(v + accel * dt, 0.0)
        s = s + 0.5 * (v + new_v) * dt
        v = new_v
        stations.append(s)
        speeds.append(v)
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
    centre, heading = path.projector.interpolate(stations.reshape(-1))  # interpolate_polyline(path.points, ...)
    centre, heading = centre.reshape(k, n_steps, 2), heading.reshape(k, n_steps)
    poses = np.empty((k, n_steps, 3))
    poses[..., 0] = centre[..., 0] + offset[None] * -np.sin(heading)  # centre + offset * the left normal
    poses[..., 1] = centre[..., 1] + offset[None] * np.cos(heading)
    speed = np.maximum(time_derivative(stations, dt), 0.5)
    poses[..., 2] = heading + np.arctan2(d_offset[None], speed)
    return poses


def time_derivative(values: np.ndarray, dt: float) -> np.ndarray:
    """``np.gradient(values, dt, axis=1)`` of [K, T >= 2] samples, its operations written out: central
    differences inside, one-sided at both ends (np.gradient's generality costs more than the sums here)."""
    rate = np.empty_like(values, dtype=float)
    rate[:, 1:-1] = (values[:, 2:] - values[:, :-2]) / (2.0 * dt)
    rate[:, 0] = (values[:, 1] - values[:, 0]) / dt
    rate[:, -1] = (values[:, -1] - values[:, -2]) / dt
    return rate


def lateral_rate(world: World, path: LanePath) -> float:
    """The ego's speed across the path (m/s, left positive)."""
    heading = path.projector.heading_at(path.ego_station)
    return float(world.ego.speed * np.sin(_wrap(world.ego.heading - heading)))


def plan_from_world_poses(world: World, poses: np.ndarray, dt: float = 0.1) -> np.ndarray:
    """Sample world poses [T, 3] at the plan's 0.5 s steps and express them in the ego frame -> [8, 3]."""
    stride = int(round(PLAN_DT / dt))
    picked = poses[stride - 1 :: stride][:PLAN_STEPS]
    local = to_local(picked[:, :2], world.ego.xy, world.ego.heading)
    return np.concatenate([local, wrap_angle(picked[:, 2:] - world.ego.heading)], -1)


NEIGHBOUR_SLACK = 1e-3  # metres: a lane is skipped only when its bounding box is farther than this beyond reach


def neighbour_lanes(world: World, lane: int) -> list[int]:
    """Lanes one lane-width to either side of `lane`, heading the same way (not junction connectors, and no
    on-ramp unless the ego is on one: a ramp ends, so changing into it leads off the road)."""
    lanes = world.lanes
    ego = world.ego
    if lanes.types[lane] == LaneType.JUNCTION:
        return []
    width = lanes.widths[lane]
    x, y = float(ego.x), float(ego.y)
    _, own_offset = _project(lanes.projector(lane), x, y)
    excluded = {LaneType.JUNCTION} if lanes.types[lane] == LaneType.RAMP else {LaneType.JUNCTION, LaneType.RAMP}
    memo = _memo(world)
    # A lane's |offset| is at least the distance to its bounding box, so a lane farther than the widest
    # accepted shift plus our own offset cannot pass the shift test below.
    below, above = memo.box_low - (x, y), (x, y) - memo.box_high
    box_distance = np.hypot(
        np.maximum(np.maximum(below[:, 0], above[:, 0]), 0.0), np.maximum(np.maximum(below[:, 1], above[:, 1]), 0.0)
    )
    reach = 1.4 * float(width) + abs(own_offset) + NEIGHBOUR_SLACK
    candidates = np.flatnonzero(~(box_distance > reach)).tolist()
    if 0.6 * width < abs(own_offset) < 1.4 * width:
        # a lane whose nearest point lies on the line through a segment (lateral 0, however far) would pass
        candidates = list(range(len(lanes)))
    result = []
    for other in candidates:
        if other == lane or lanes.types[other] in excluded:
            continue
        projector = lanes.projector(other)
        station, offset = _project(projector, x, y)
        if not (0.0 < station < memo.lengths[other] - 10.0):
            continue
        if abs(_wrap(projector.heading_at(station) - ego.heading)) > np.pi / 6:
            continue
        shift = abs(offset - own_offset)
        if 0.6 * width < shift < 1.4 * width:
            result.append(other)
    return result


def straight_plan(speed: float) -> Plan:
    """Constant speed straight ahead in the ego frame."""
    t = (np.arange(PLAN_STEPS) + 1) * PLAN_DT
    return Plan(np.stack([speed * t, np.zeros_like(t), np.zeros_like(t)], -1))
