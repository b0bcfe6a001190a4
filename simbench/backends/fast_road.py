"""Exact, faster stand-ins for highway-env's Road, RegulatedRoad, RoadNetwork and IDMVehicle.

highway-env's traffic loop is O(N^2) in Python: every IDM vehicle scans every other vehicle to find
its neighbours (several times per step), every pair of vehicles is tested for collision, every vehicle
measures its distance to every lane of the map to find its own, and the intersection's right-of-way
rules re-predict both vehicles of every pair.  The subclasses here do the same computations on fewer
candidates: an index per lane for the neighbour search, a vectorised broad phase before the pairwise
tests, lower bounds before the lane distances, lane coordinates computed once per vehicle and lane per
step.  Every value that decides anything is still computed by highway-env's own code
(``lane.local_coordinates``, ``handle_collisions``, ``distance_with_heading``; FastIDMVehicle's methods
are highway-env's with the same operations), and candidates are visited in highway-env's order, so
episodes are unchanged bit for bit (tests/test_fast_road.py compares every vehicle's state at every step).

Install them with :func:`use_fast_road` right after highway-env builds a road (before its vehicles).
"""

from __future__ import annotations

import bisect
import math
import weakref
from typing import Any

import numpy as np
from highway_env import utils
from highway_env.road.lane import AbstractLane, CircularLane, SineLane, StraightLane
from highway_env.road.regulation import RegulatedRoad
from highway_env.road.road import LaneIndex, Road, RoadNetwork
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.kinematics import Vehicle
from highway_env.vehicle.objects import Landmark, RoadObject

from simbench.geometry import clip_float

# Skipping a candidate needs its bound to exceed the threshold by more than this (m): far more than
# the rounding difference between a vectorised and a scalar computation of the same distance.
SLACK = 1e-3
# The closest-lane grid: square cells (m), the distance to a vehicle's previous lane up to which the grid
# answers (m), and the most cells one lane may cover before it is listed everywhere.
GRID_CELL = 8.0
GRID_MARGIN = 6.0
GRID_MAX_CELLS = 20000


class FastRoadNetwork(RoadNetwork):
    """RoadNetwork whose closest-lane search skips lanes that are provably farther than the best one."""

    def add_lane(self, _from: str, _to: str, lane: AbstractLane) -> None:
        super().add_lane(_from, _to, lane)
        self.__dict__.pop("_lane_table", None)
        self.__dict__.pop("_lane_grid", None)
        self.__dict__.pop("_lane_by_index", None)

    def get_lane(self, index: LaneIndex) -> AbstractLane:
        """highway-env's lookup from a table of every (from, to, id) (the traffic asks several times per
        vehicle and step); other forms of index (an id of None, a negative id) go to highway-env."""
        table = self.__dict__.get("_lane_by_index")
        if table is None:
            indexes, lanes, _ = self.__dict__.get("_lane_table") or self._build_lane_table()
            table = self._lane_by_index = dict(zip(indexes, lanes))
        try:
            return table[index]
        except (KeyError, TypeError):
            return super().get_lane(index)

    def get_closest_lane_index(self, position: np.ndarray, heading: float | None = None) -> LaneIndex:
        """Same result as highway-env's scan of every lane (first lane of least distance in graph order).

        A lane's distance (|lateral| + distance past its ends + heading error) is never less than the
        Euclidean distance from the position to the lane's bounding box, so lanes are evaluated in order
        of that bound and the search stops once the bound exceeds the best distance found.
        """
        x, y = float(position[0]), float(position[1])
        if not (math.isfinite(x) and math.isfinite(y) and (heading is None or math.isfinite(heading))):
            return super().get_closest_lane_index(position, heading)  # NaN ordering: highway-env's argmin
        indexes, lanes, boxes = self.__dict__.get("_lane_table") or self._build_lane_table()
        bounds = sorted(
            (math.hypot(max(x0 - x, x - x1, 0.0), max(y0 - y, y - y1, 0.0)) - SLACK, i)
            for i, (x0, y0, x1, y1) in enumerate(boxes)
        )
        best, best_distance = -1, math.inf
        for bound, i in bounds:
            if bound > best_distance:
                break
            distance = lanes[i].distance_with_heading(position, heading)
            if distance != distance:  # a degenerate lane: highway-env's argmin picks the first NaN
                return super().get_closest_lane_index(position, heading)
            if distance < best_distance or (distance == best_distance and i < best):
                best, best_distance = i, distance
        if best < 0:  # no finite distance at all: let highway-env decide
            return super().get_closest_lane_index(position, heading)
        return indexes[best]

    def _build_lane_table(self) -> tuple[list[LaneIndex], list[AbstractLane], list[tuple[float, ...]]]:
        indexes, lanes, boxes = [], [], []
        for _from, to_dict in self.graph.items():
            for _to, road_lanes in to_dict.items():
                for _id, lane in enumerate(road_lanes):
                    indexes.append((_from, _to, _id))
                    lanes.append(lane)
                    boxes.append(_bounding_box(lane))
        table = (indexes, lanes, boxes)
        self._lane_table = table
        self.__dict__.pop("_lane_grid", None)
        self.__dict__.pop("_lane_by_index", None)
        return table

    def closest_lane_index(
        self, position: np.ndarray, heading: float | None, hint: Any, seen: dict[int, Any] | None = None
    ) -> LaneIndex:
        """``get_closest_lane_index(position, heading)`` for a vehicle that was on lane ``hint`` a step ago.

        The hint's distance d bounds the answer's; every lane within d of the position has its bounding
        box within d, so (for d under GRID_MARGIN) it is listed in the grid cell of the position. Only those
        lanes are measured (those whose box is farther than the best distance so far are skipped), in index
        order, keeping highway-env's first-of-equals; farther from the hint (a vehicle past the end of the
        road) every lane's box is tried against the best so far.  ``seen`` receives the lane coordinates of
        the position on every lane measured (by ``id(lane)``), for the next step's decisions.
        """
        indexes, lanes, boxes = self.__dict__.get("_lane_table") or self._build_lane_table()
        grid = self.__dict__.get("_lane_grid") or self._build_lane_grid(indexes, boxes)
        positions, cells, everywhere = grid
        h = positions.get(hint) if isinstance(hint, tuple) else None
        x, y = float(position[0]), float(position[1])
        if h is None or not (math.isfinite(x) and math.isfinite(y) and (heading is None or math.isfinite(heading))):
            return self.get_closest_lane_index(position, heading)
        best_distance = _distance_with_heading(lanes[h], position, heading, seen)
        if best_distance <= GRID_MARGIN - SLACK:
            candidates = cells.get((math.floor(x / GRID_CELL), math.floor(y / GRID_CELL)), everywhere)
        elif best_distance == best_distance:  # far from its lane: every lane (a NaN: highway-env decides)
            candidates = range(len(lanes))
        else:
            return self.get_closest_lane_index(position, heading)
        best = h
        limit = best_distance + SLACK  # a box farther than this along x or y is farther in distance too
        for i in candidates:
            if i == h:
                continue
            x0, y0, x1, y1 = boxes[i]
            if x0 - x > limit or x - x1 > limit or y0 - y > limit or y - y1 > limit:
                continue
            if math.hypot(max(x0 - x, x - x1, 0.0), max(y0 - y, y - y1, 0.0)) - SLACK > best_distance:
                continue
            distance = _distance_with_heading(lanes[i], position, heading, seen)
            if distance != distance:  # a degenerate lane: highway-env's argmin picks the first NaN
                return self.get_closest_lane_index(position, heading)
            if distance < best_distance or (distance == best_distance and i < best):
                best, best_distance = i, distance
                limit = best_distance + SLACK
        return indexes[best]

    def _build_lane_grid(
        self, indexes: list[LaneIndex], boxes: list[tuple[float, ...]]
    ) -> tuple[dict[LaneIndex, int], dict[tuple[int, int], list[int]], list[int]]:
        """Per GRID_CELL square, the lanes whose bounding box grown by GRID_MARGIN overlaps it (in index
        order; lanes with an unbounded or huge box are in every cell, and are all a cell outside the grid has)."""
        everywhere, spans = [], []
        for i, (x0, y0, x1, y1) in enumerate(boxes):
            if not all(math.isfinite(v) for v in (x0, y0, x1, y1)):
                everywhere.append(i)
                continue
            span = [
                math.floor(v / GRID_CELL)
                for v in (x0 - GRID_MARGIN, y0 - GRID_MARGIN, x1 + GRID_MARGIN, y1 + GRID_MARGIN)
            ]
            if (span[2] - span[0] + 1) * (span[3] - span[1] + 1) > GRID_MAX_CELLS:
                everywhere.append(i)
            else:
                spans.append((i, span))
        cells: dict[tuple[int, int], list[int]] = {}
        for i, (cx0, cy0, cx1, cy1) in spans:
            for cx in range(cx0, cx1 + 1):
                for cy in range(cy0, cy1 + 1):
                    cells.setdefault((cx, cy), list(everywhere)).append(i)
        for members in cells.values():
            members.sort()
        grid = ({index: i for i, index in enumerate(indexes)}, cells, everywhere)
        self._lane_grid = grid
        return grid


def _distance_with_heading(
    lane: AbstractLane, position: np.ndarray, heading: float | None, seen: dict[int, Any] | None
) -> float:
    """``lane.distance_with_heading(position, heading)``, AbstractLane's operations in its order, with the
    lane coordinates it computes on the way kept in ``seen`` (when given and the lane's method is that one)."""
    if seen is None or heading is None or type(lane).distance_with_heading is not _ABSTRACT_DISTANCE:
        return lane.distance_with_heading(position, heading)
    s, r = seen[id(lane)] = lane.local_coordinates(position)
    if type(lane).local_angle is _ABSTRACT_ANGLE:  # local_angle and utils.wrap_to_pi, inlined
        x = heading - lane.heading_at(s)
        angle = abs(((x + np.pi) % (2 * np.pi)) - np.pi)  # abs is np.abs on a scalar: the same bits
    else:
        angle = np.abs(lane.local_angle(heading, s))
    return abs(r) + max(s - lane.length, 0) + max(0 - s, 0) + 1.0 * angle  # heading_weight = 1.0


_ABSTRACT_DISTANCE = AbstractLane.distance_with_heading
_ABSTRACT_ANGLE = AbstractLane.local_angle
_ABSTRACT_ON_LANE = AbstractLane.on_lane

_BOXES: weakref.WeakKeyDictionary[AbstractLane, tuple[float, float, float, float]] = weakref.WeakKeyDictionary()


def _bounding_box(lane: AbstractLane) -> tuple[float, float, float, float]:
    """The lane's :func:`_centre_line_box`, computed once per lane."""
    box = _BOXES.get(lane)
    if box is None:
        box = _BOXES[lane] = _centre_line_box(lane)
    return box


def _centre_line_box(lane: AbstractLane) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) containing every point of the lane's centre line (s in [0, length]).

    For these lane types |lateral| + distance past the ends is at least the Euclidean distance to the
    centre line (sine lanes: to the band of +-amplitude around their base line), so the distance to this
    box bounds ``distance_with_heading`` from below.  Unknown lane types get an unbounded box (bound 0).
    """
    if type(lane) is SineLane:
        offset = abs(lane.amplitude) * lane.direction_lateral
        points = np.array([lane.start + offset, lane.start - offset, lane.end + offset, lane.end - offset])
        margin = 0.0
    elif type(lane) is StraightLane:
        points, margin = np.array([lane.start, lane.end]), 0.0
    elif type(lane) is CircularLane and lane.length >= 0:
        n = 64
        points = np.array([lane.position(s, 0.0) for s in np.linspace(0.0, lane.length, n + 1)])
        # the arc between two samples bulges out of their chord by at most the sagitta
        margin = lane.radius * (1.0 - np.cos(0.5 * lane.length / lane.radius / n))
    else:
        return (-np.inf, -np.inf, np.inf, np.inf)
    low, high = points.min(axis=0) - margin, points.max(axis=0) + margin
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):  # degenerate lane: always evaluated
        return (-np.inf, -np.inf, np.inf, np.inf)
    return (float(low[0]), float(low[1]), float(high[0]), float(high[1]))


class _NeighbourIndex:
    """Lane-local coordinates of the road's vehicles and objects, and per lane asked about, those on it
    sorted by their longitudinal coordinate.

    Valid while no position changes: highway-env's ``Road.act`` only decides actions, so one index
    (built lazily) serves every vehicle of a step and is dropped before the vehicles move.  Only
    objects that a vectorised test cannot rule out go through the lane's own ``on_lane`` test.
    """

    def __init__(self, objects: list[RoadObject]) -> None:
        self.objects = [o for o in objects if not is_kind(type(o), Landmark)]
        self.xy = [(float(o.position[0]), float(o.position[1])) for o in self.objects]
        # values keep the lane and object alive, so that their ids stay theirs while the index lives
        self._coordinates: dict[tuple[int, int], tuple[tuple[float, float], AbstractLane, RoadObject]] = {}
        self._lanes: dict[int, tuple[list[tuple[float, int]], list[RoadObject]]] = {}
        self._motion: dict[int, tuple[np.ndarray, np.ndarray, RoadObject]] = {}

    def coordinates(self, lane: AbstractLane, obj: RoadObject) -> tuple[float, float]:
        """``lane.local_coordinates(obj.position)``, computed once per step, or taken from the vehicle's
        closest-lane search after its last move if its position is still the one measured there."""
        key = (id(lane), id(obj))
        entry = self._coordinates.get(key)
        if entry is None:
            known = getattr(obj, "_lane_coordinates", None)
            coordinates = None
            if known is not None and known[0] == obj.position.tobytes():  # the same bits, signed zeros too
                coordinates = known[1].get(key[0])
            if coordinates is None:
                coordinates = lane.local_coordinates(obj.position)
            entry = self._coordinates[key] = (coordinates, lane, obj)
        return entry[0]

    def motion(self, obj: RoadObject) -> tuple[np.ndarray, np.ndarray]:
        """``(obj.velocity, obj.direction)``, computed once per step (speeds and headings do not change either)."""
        entry = self._motion.get(id(obj))
        if entry is None:
            cls = type(obj)
            if cls.velocity in _PLAIN_VELOCITIES and cls.direction is _PLAIN_DIRECTION:
                direction = obj.direction
                entry = (obj.speed * direction, direction, obj)  # velocity is speed * direction: one direction
            else:
                entry = (obj.velocity, obj.direction, obj)
            self._motion[id(obj)] = entry
        return entry[0], entry[1]

    def lane(self, lane: AbstractLane) -> tuple[list[tuple[float, int]], list[RoadObject]]:
        """Sorted (s, road order) of the objects on the lane (highway-env's margin of 1 m), and those objects."""
        entry = self._lanes.get(id(lane))
        if entry is None:
            rows = []
            plain_on_lane = type(lane).on_lane is _ABSTRACT_ON_LANE and type(lane).width_at in _FIXED_WIDTHS
            width = lane.width if plain_on_lane else None
            for order in _maybe_on_lane(lane, self.xy):
                obj = self.objects[order]
                s, lateral = self.coordinates(lane, obj)
                if plain_on_lane:  # AbstractLane.on_lane, inlined (abs for np.abs on a scalar: the same test)
                    on = abs(lateral) <= width / 2 + 1 and -lane.VEHICLE_LENGTH <= s < lane.length + lane.VEHICLE_LENGTH
                else:
                    on = lane.on_lane(obj.position, s, lateral, margin=1)
                if on:
                    rows.append((s, order))
            rows.sort()
            entry = self._lanes[id(lane)] = (rows, [self.objects[order] for _, order in rows])
        return entry

    def neighbours(self, lane: AbstractLane, vehicle: RoadObject) -> tuple[RoadObject | None, RoadObject | None]:
        """highway-env's choice: the nearest ahead (s_v >= s; ties: the last in road order) and the
        nearest behind (s_v < s; ties: the first in road order), never the vehicle itself."""
        rows, members = self.lane(lane)
        s = self.coordinates(lane, vehicle)[0]
        if s != s:  # NaN compares false with everything: highway-env finds nobody
            return None, None
        start = bisect.bisect_left(rows, (s, -1))
        front = None
        front_s = None
        for k in range(start, len(rows)):
            if members[k] is vehicle:
                continue
            if front_s is not None and rows[k][0] != front_s:
                break
            front, front_s = members[k], rows[k][0]
        rear = None
        rear_s = None
        for k in range(start - 1, -1, -1):
            if members[k] is vehicle:
                continue
            if rear_s is not None and rows[k][0] != rear_s:
                break
            rear, rear_s = members[k], rows[k][0]
        return front, rear


def _maybe_on_lane(lane: AbstractLane, xy: list[tuple[float, float]]) -> list[int]:
    """The indexes of ``xy`` where ``lane.on_lane(position, margin=1)`` may be true (with SLACK to spare).

    On the lane means |lateral| <= width / 2 + 1 and -VEHICLE_LENGTH <= s < length + VEHICLE_LENGTH:
    for a straight lane test that directly; otherwise the position is within width / 2 + 1 +
    VEHICLE_LENGTH of the centre line, hence of its bounding box.  On Python floats: a filter only
    (the exact test is the lane's own), and a dozen points cost less than numpy's per-call overhead.
    """
    if type(lane) is StraightLane:
        (x0, y0), (ux, uy) = lane.start.tolist(), lane.direction.tolist()
        half = lane.width / 2 + 1 + SLACK
        low, high = -lane.VEHICLE_LENGTH - SLACK, lane.length + lane.VEHICLE_LENGTH + SLACK
        rows = []
        for k, (x, y) in enumerate(xy):
            dx, dy = x - x0, y - y0
            s = dx * ux + dy * uy
            if low <= s < high and abs(dy * ux - dx * uy) <= half:
                rows.append(k)
        return rows
    if type(lane) not in (SineLane, CircularLane):
        return list(range(len(xy)))
    x0, y0, x1, y1 = _bounding_box(lane)
    reach = lane.width / 2 + 1 + lane.VEHICLE_LENGTH + SLACK
    return [
        k for k, (x, y) in enumerate(xy) if not math.hypot(max(x0 - x, x - x1, 0.0), max(y0 - y, y - y1, 0.0)) > reach
    ]


_FIXED_WIDTHS = (StraightLane.width_at, CircularLane.width_at)  # both return self.width


class FastRoad(Road):
    """highway-env's Road with an indexed neighbour search and a broad phase before collision tests."""

    _neighbour_index: _NeighbourIndex | None = None

    def act(self) -> None:
        """Decide every vehicle's action; positions do not move meanwhile, so one index serves them all."""
        self._neighbour_index = _NeighbourIndex(self.vehicles + self.objects)
        try:
            super().act()
        finally:
            self._neighbour_index = None

    def neighbour_vehicles(
        self, vehicle: Vehicle, lane_index: LaneIndex | None = None
    ) -> tuple[RoadObject | None, RoadObject | None]:
        index = self._neighbour_index
        if index is None or self.neighbour_vehicles_connected_lanes:
            return super().neighbour_vehicles(vehicle, lane_index)
        lane_index = lane_index or vehicle.lane_index
        if not lane_index:
            return None, None
        return index.neighbours(self.network.get_lane(lane_index), vehicle)

    def step(self, dt: float) -> None:
        """Move every vehicle, then test for collision only the pairs whose bounding circles can touch.

        highway-env's ``_is_colliding`` returns "no collision" without side effect when the centres are
        farther apart than (diagonal_1 + diagonal_2) / 2 + speed_1 * dt, or when its polygon test finds
        a separating axis (:func:`_surely_apart` finds one first, on floats); the other pairs go through
        ``handle_collisions`` in highway-env's order (each vehicle with the later vehicles, then objects).
        """
        for vehicle in self.vehicles:
            vehicle.step(dt)
        for i, j in _collision_candidates(self.vehicles, self.objects, dt):
            other = self.vehicles[j] if j < len(self.vehicles) else self.objects[j - len(self.vehicles)]
            vehicle = self.vehicles[i]
            if _surely_apart(vehicle, other, dt):
                continue
            vehicle.handle_collisions(other, dt)


class IndexedLaneDistance:
    """Vehicle mixin: ``lane_distance_to`` from the fast road's per-step coordinates while it decides
    actions (IDM asks it for every leader, MOBIL for every candidate), highway-env's otherwise; and the
    lane after each move found from the previous one (FastRoadNetwork.closest_lane_index)."""

    def on_state_update(self) -> None:
        road = self.road
        if not road:
            return
        network = road.network
        if isinstance(network, FastRoadNetwork):
            seen: dict[int, Any] = {}
            self.lane_index = network.closest_lane_index(self.position, self.heading, self.lane_index, seen)
            self._lane_coordinates = (self.position.tobytes(), seen)
        else:
            self.lane_index = network.get_closest_lane_index(self.position, self.heading)
        self.lane = network.get_lane(self.lane_index)
        if road.record_history:
            self.history.appendleft(self.create_from(self))

    def lane_distance_to(self, other: RoadObject, lane: AbstractLane | None = None) -> float:
        index = getattr(self.road, "_neighbour_index", None)
        lane = lane or self.lane
        if index is None or not other or lane is None:
            return super().lane_distance_to(other, lane)
        return index.coordinates(lane, other)[0] - index.coordinates(lane, self)[0]


class FastIDMVehicle(IndexedLaneDistance, IDMVehicle):
    """highway-env's IDM/MOBIL vehicle, minus its overheads: lane coordinates come from the fast road's
    per-step index (and so do velocities and directions), scalar clips and squares are computed on
    floats with numpy's rules (``np.clip`` on a scalar spends ~3 us dispatching), and the step moves the
    position one coordinate at a time.  The methods below are highway-env 1.12.1's with only those
    substitutions; tests/test_fast_road.py checks that episodes stay bit-identical."""

    def act(self, action: dict | str | None = None) -> None:
        if self.crashed:
            return
        action = {}
        self.follow_road()
        if self.enable_lane_change:
            self.change_lane_policy()
        action["steering"] = self.steering_control(self.target_lane_index)
        action["steering"] = _clip(action["steering"], -self.MAX_STEERING_ANGLE, self.MAX_STEERING_ANGLE)
        front_vehicle, rear_vehicle = self.road.neighbour_vehicles(self, self.lane_index)
        action["acceleration"] = self.acceleration(
            ego_vehicle=self, front_vehicle=front_vehicle, rear_vehicle=rear_vehicle
        )
        if self.lane_index != self.target_lane_index:
            front_vehicle, rear_vehicle = self.road.neighbour_vehicles(self, self.target_lane_index)
            target_idm_acceleration = self.acceleration(
                ego_vehicle=self, front_vehicle=front_vehicle, rear_vehicle=rear_vehicle
            )
            action["acceleration"] = min(action["acceleration"], target_idm_acceleration)
        action["acceleration"] = _clip(action["acceleration"], -self.ACC_MAX, self.ACC_MAX)
        Vehicle.act(self, action)

    def step(self, dt: float) -> None:
        """IDMVehicle.step and Vehicle.step (highway-env 1.12.1) in one, the velocity vector's two components
        computed as the scalars they are (the same operations on the same values: the same bits)."""
        self.timer += dt
        self.clip_actions()
        beta = np.arctan(1 / 2 * np.tan(self.action["steering"]))
        angle = self.heading + beta
        position = self.position
        position[0] += self.speed * np.cos(angle) * dt
        position[1] += self.speed * np.sin(angle) * dt
        if self.impact is not None:
            self.position += self.impact
            self.crashed = True
            self.impact = None
        self.heading += self.speed * np.sin(beta) / (self.LENGTH / 2) * dt
        self.speed += self.action["acceleration"] * dt
        self.on_state_update()

    def _coordinates(self, lane: AbstractLane) -> tuple[float, float]:
        index = getattr(self.road, "_neighbour_index", None)
        return lane.local_coordinates(self.position) if index is None else index.coordinates(lane, self)

    def follow_road(self) -> None:
        lane = self.road.network.get_lane(self.target_lane_index)
        if type(lane).after_end is AbstractLane.after_end:  # after_end(position, s) with s already known
            after_end = lane.after_end(self.position, self._coordinates(lane)[0])
        else:
            after_end = lane.after_end(self.position)
        if after_end:
            network = self.road.network
            if not self.route and self.target_lane_index[1] not in network.graph:
                return  # the road ends here: next_lane's KeyError path returns the same lane, touching nothing
            self.target_lane_index = network.next_lane(
                self.target_lane_index, route=self.route, position=self.position, np_random=self.road.np_random
            )

    def steering_control(self, target_lane_index: LaneIndex) -> float:
        target_lane = self.road.network.get_lane(target_lane_index)
        lane_coords = self._coordinates(target_lane)
        lane_next_coords = lane_coords[0] + self.speed * self.TAU_PURSUIT
        lane_future_heading = target_lane.heading_at(lane_next_coords)
        lateral_speed_command = -self.KP_LATERAL * lane_coords[1]
        heading_command = np.arcsin(_clip(lateral_speed_command / utils.not_zero(self.speed), -1, 1))
        heading_ref = lane_future_heading + _clip(heading_command, -np.pi / 4, np.pi / 4)
        heading_rate_command = self.KP_HEADING * utils.wrap_to_pi(heading_ref - self.heading)
        slip_angle = np.arcsin(_clip(self.LENGTH / 2 / utils.not_zero(self.speed) * heading_rate_command, -1, 1))
        steering_angle = np.arctan(2 * np.tan(slip_angle))
        steering_angle = _clip(steering_angle, -self.MAX_STEERING_ANGLE, self.MAX_STEERING_ANGLE)
        return float(steering_angle)

    def acceleration(
        self, ego_vehicle: Vehicle, front_vehicle: Vehicle | None = None, rear_vehicle: Vehicle | None = None
    ) -> float:
        if not ego_vehicle or not is_kind(type(ego_vehicle), Vehicle):
            return 0
        ego_target_speed = getattr(ego_vehicle, "target_speed", 0)
        if ego_vehicle.lane and ego_vehicle.lane.speed_limit is not None:
            ego_target_speed = _clip(ego_target_speed, 0, ego_vehicle.lane.speed_limit)
        acceleration = self.COMFORT_ACC_MAX * (
            1 - np.power(max(ego_vehicle.speed, 0) / abs(utils.not_zero(ego_target_speed)), self.DELTA)
        )
        if front_vehicle:
            d = ego_vehicle.lane_distance_to(front_vehicle)
            ratio = self.desired_gap(ego_vehicle, front_vehicle) / utils.not_zero(d)
            acceleration -= self.COMFORT_ACC_MAX * (ratio * ratio)  # np.power(ratio, 2) is ratio * ratio
        return acceleration

    def desired_gap(self, ego_vehicle: Vehicle, front_vehicle: Vehicle | None = None, projected: bool = True) -> float:
        index = getattr(self.road, "_neighbour_index", None)
        if index is None or not projected:
            return super().desired_gap(ego_vehicle, front_vehicle, projected)
        ego_velocity, ego_direction = index.motion(ego_vehicle)
        front_velocity, _ = index.motion(front_vehicle)
        d0 = self.DISTANCE_WANTED
        tau = self.TIME_WANTED
        ab = -self.COMFORT_ACC_MAX * self.COMFORT_ACC_MIN
        dv = np.dot(ego_velocity - front_velocity, ego_direction)
        root = math.sqrt(ab) if ab >= 0 else np.sqrt(ab)  # both correctly rounded
        return d0 + ego_vehicle.speed * tau + ego_vehicle.speed * dv / (2 * root)


_KINDS: dict[tuple[type, type], bool] = {}


def is_kind(cls: type, kind: type) -> bool:
    """``issubclass(cls, kind)``, remembered per pair: highway-env's objects are ABCs, whose isinstance
    costs ~1 us a call, and the traffic asks it of every vehicle at every step."""
    known = _KINDS.get((cls, kind))
    if known is None:
        known = _KINDS[cls, kind] = issubclass(cls, kind)
    return known


def _clip(value: Any, low: float, high: float) -> Any:
    """``np.clip`` of a scalar: for floats, numpy's clip rule on Python floats (simbench.geometry.clip_float:
    a value equal to a bound stays itself, NaN stays NaN), returned as the np.float64 np.clip returns."""
    if isinstance(value, float) and type(low) in (float, int) and type(high) in (float, int):
        return _float64(clip_float(value, low, high))
    return np.clip(value, low, high)


_float64 = np.float64


_TRIANGLES: dict[int, np.ndarray] = {}


def _upper_triangle(n: int) -> np.ndarray:
    """The (n, n) mask of pairs i < j, built once per n (np.triu costs more than the broad phase itself)."""
    mask = _TRIANGLES.get(n)
    if mask is None:
        mask = _TRIANGLES[n] = np.triu(np.ones((n, n), dtype=bool), k=1)
        mask.flags.writeable = False
    return mask


def _collision_candidates(vehicles: list[Vehicle], objects: list[RoadObject], dt: float) -> list[tuple[int, int]]:
    """(vehicle, other) index pairs, row-major, that the bounding-circle test cannot rule out;
    other indexes past the vehicles are objects.

    Sweep and prune along x: sorted by x, a pair farther apart in x than any reach cannot touch, so each
    object is paired only with the next ones within that reach (a dozen vehicles spread along a road
    leave a few pairs, where the all-pairs numpy test paid its overhead on every pair).
    """
    n = len(vehicles)
    if n == 0:
        return []
    everything = vehicles + objects
    rows = [(float(o.position[0]), float(o.position[1]), float(o.diagonal), k) for k, o in enumerate(everything)]
    reach = [float(v.speed) * dt for v in vehicles]
    zero = sum(0.0 * x + 0.0 * y + 0.0 * d for x, y, d, _ in rows) + sum(0.0 * r for r in reach)
    if zero != 0.0:  # a NaN or an infinity somewhere: the vectorised test's rules
        return _all_pairs_candidates(vehicles, objects, dt)
    limit = max(row[2] for row in rows) + max(max(reach), 0.0) + SLACK
    rows.sort()
    pairs = []
    for a, (xa, ya, da, ka) in enumerate(rows):
        for b in range(a + 1, len(rows)):
            xb, yb, db, kb = rows[b]
            if xb - xa > limit:
                break
            i, j = (ka, kb) if ka < kb else (kb, ka)
            if i >= n:  # two objects: never tested
                continue
            dx, dy = xb - xa, yb - ya
            if not math.sqrt(dx * dx + dy * dy) > 0.5 * (da + db) + reach[i] + SLACK:
                pairs.append((i, j))
    pairs.sort()
    return pairs


def _all_pairs_candidates(vehicles: list[Vehicle], objects: list[RoadObject], dt: float) -> list[tuple[int, int]]:
    """:func:`_collision_candidates` on every pair at once (numpy), NaN pairs kept as candidates."""
    n = len(vehicles)
    everything = vehicles + objects
    xy = np.array([o.position for o in everything], dtype=float).reshape(-1, 2)
    diagonal = np.array([o.diagonal for o in everything], dtype=float)
    speed = np.array([v.speed for v in vehicles], dtype=float)
    distance = np.sqrt(((xy[:n, None, :] - xy[None, :, :]) ** 2).sum(axis=-1))
    reach = 0.5 * (diagonal[:n, None] + diagonal[None, :]) + speed[:, None] * dt
    candidate = ~(distance > reach + SLACK)  # NaN stays a candidate, as in highway-env
    candidate[:, :n] &= _upper_triangle(n)
    return list(zip(*(index.tolist() for index in np.nonzero(candidate))))


_PLAIN_COLLISIONS = (RoadObject.handle_collisions, RoadObject._is_colliding, RoadObject.polygon)
_PLAIN_VELOCITIES = (RoadObject.velocity, Vehicle.velocity)
_PLAIN_DIRECTION = RoadObject.direction


def _surely_apart(a: RoadObject, b: RoadObject, dt: float) -> bool:
    """True only where highway-env's ``a.handle_collisions(b, dt)`` surely does nothing.

    Its polygon test (``utils.are_polygons_intersecting``) reports neither an overlap nor a future one
    as soon as, on one of the 4 edge normals of the two rectangles, a's interval swept by the relative
    displacement ``(v_a - v_b) * dt`` misses b's: that returns (False, False, None), which changes
    nothing.  The same gaps on floats here (rectangles from centre, heading, LENGTH and WIDTH, as
    ``polygon`` builds them), with SLACK to spare; anything else (NaN, other classes) goes to highway-env.
    """
    for obj in (a, b):
        cls = type(obj)
        if (cls.handle_collisions, cls._is_colliding, cls.polygon) != _PLAIN_COLLISIONS or (
            cls.velocity not in _PLAIN_VELOCITIES
        ):
            return False
    ca, sa, cb, sb = math.cos(a.heading), math.sin(a.heading), math.cos(b.heading), math.sin(b.heading)
    ax, ay = float(a.position[0]), float(a.position[1])
    bx, by = float(b.position[0]), float(b.position[1])
    ua, wa, ub, wb = a.LENGTH / 2, a.WIDTH / 2, b.LENGTH / 2, b.WIDTH / 2
    dx = (a.speed * ca - b.speed * cb) * dt
    dy = (a.speed * sa - b.speed * sb) * dt
    for nx, ny in ((ca, sa), (-sa, ca), (cb, sb), (-sb, cb)):
        centre_a, centre_b = ax * nx + ay * ny, bx * nx + by * ny
        half_a = ua * abs(ca * nx + sa * ny) + wa * abs(ca * ny - sa * nx)
        half_b = ub * abs(cb * nx + sb * ny) + wb * abs(cb * ny - sb * nx)
        low_a, high_a = centre_a - half_a, centre_a + half_a
        sweep = nx * dx + ny * dy
        if sweep < 0:
            low_a += sweep
        else:
            high_a += sweep
        if centre_b - half_b - high_a > SLACK or low_a - (centre_b + half_b) > SLACK:
            return True
    return False


class FastRegulatedRoad(RegulatedRoad, FastRoad):
    """The intersection's RegulatedRoad on FastRoad, with each vehicle's predicted trajectory computed
    once per round of right-of-way rules instead of once per pair of vehicles."""

    _predictions: dict[int, tuple[Any, Any, np.ndarray]] | None = None

    def enforce_road_rules(self) -> None:
        self._predictions = {}
        try:
            super().enforce_road_rules()
        finally:
            self._predictions = None

    def is_conflict_possible(self, v1: Vehicle, v2: Vehicle, horizon: int = 3, step: float = 0.25) -> bool:
        """highway-env's test on cached predictions; a pair never within v1.LENGTH is ruled out at once."""
        if self._predictions is None:
            return RegulatedRoad.is_conflict_possible(v1, v2, horizon, step)
        positions_1, headings_1, xy_1 = self._predicted(v1, horizon, step)
        positions_2, headings_2, xy_2 = self._predicted(v2, horizon, step)
        if len(xy_1) == len(xy_2) and bool(np.all(np.hypot(*(xy_2 - xy_1).T) > v1.LENGTH + SLACK)):
            return False
        for position_1, heading_1, position_2, heading_2 in zip(positions_1, headings_1, positions_2, headings_2):
            if np.linalg.norm(position_2 - position_1) > v1.LENGTH:
                continue
            if utils.rotated_rectangles_intersect(
                (position_1, 1.5 * v1.LENGTH, 0.9 * v1.WIDTH, heading_1),
                (position_2, 1.5 * v2.LENGTH, 0.9 * v2.WIDTH, heading_2),
            ):
                return True
        return False

    def _predicted(self, vehicle: Vehicle, horizon: int, step: float) -> tuple[Any, Any, np.ndarray]:
        key = id(vehicle)
        if key not in self._predictions:
            positions, headings = vehicle.predict_trajectory_constant_speed(np.arange(step, horizon, step))
            xy = np.array(positions, dtype=float).reshape(-1, 2)
            self._predictions[key] = (positions, headings, xy)
        return self._predictions[key]


def use_fast_road(road: Road) -> Road:
    """Turn highway-env's freshly built road (and its network) into the fast equivalents, in place."""
    if type(road) is Road:
        road.__class__ = FastRoad
    elif type(road) is RegulatedRoad:
        road.__class__ = FastRegulatedRoad
    else:
        raise TypeError(f"no fast road for {type(road).__name__}")
    if type(road.network) is RoadNetwork:
        road.network.__class__ = FastRoadNetwork
    return road
