"""highway-env backend: highway-env builds the road and drives the traffic; we drive the ego.

We never call ``env.step``: its observation (pandas) and rewards are slow and, for
merge/roundabout, broken with continuous actions.  Instead the env's ``road`` is
stepped directly after the ego's state is set by the harness's bicycle model.
"""

from __future__ import annotations

import itertools
import weakref
from typing import Any

import numpy as np
from highway_env.envs.highway_env import HighwayEnv
from highway_env.envs.intersection_env import IntersectionEnv
from highway_env.envs.merge_env import MergeGenericEnv
from highway_env.envs.roundabout_env import RoundaboutEnv
from highway_env.road.lane import AbstractLane, StraightLane
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.kinematics import Vehicle
from highway_env.vehicle.objects import Obstacle

from simbench.backends import snapshot
from simbench.backends.fast_road import FastIDMVehicle, IndexedLaneDistance, is_kind, use_fast_road
from simbench.control import Control, bicycle_step
from simbench.errors import UserError, is_number
from simbench.geometry import wrap_angle
from simbench.scenario import ScenarioSpec
from simbench.world import AgentKind, Agents, Command, EgoState, LaneMap, LaneType, Route, Signal, World

IDM_PATH = "highway_env.vehicle.behavior.IDMVehicle"
FAST_IDM_PATH = "simbench.backends.fast_road.FastIDMVehicle"


class _HarnessScene:
    """Mixin: skip highway-env's reward/info on reset (merge and roundabout crash there with
    continuous actions, and we score episodes ourselves), and drive the traffic on the fast road."""

    # simbench.backends.fast_road's exact, faster road; tests turn it off to compare with highway-env's own
    fast_road = True

    def _info(self, obs: Any, action: Any = None) -> dict:
        return {}

    def _reward(self, action: Any) -> float:
        return 0.0

    def _install_fast_road(self) -> None:
        """Called as soon as highway-env has built the road, before it places the vehicles: on the fast
        road, IDM traffic is made of FastIDMVehicle (a scenario asking for another vehicle type keeps it)."""
        if self.fast_road:
            use_fast_road(self.road)
        if self.config["other_vehicles_type"] in (IDM_PATH, FAST_IDM_PATH):
            self.config["other_vehicles_type"] = FAST_IDM_PATH if self.fast_road else IDM_PATH

    @property
    def idm_class(self) -> type[IDMVehicle]:
        """The class of the IDM vehicles this scene adds itself (FastIDMVehicle on the fast road)."""
        return FastIDMVehicle if self.fast_road else IDMVehicle


class HighwayScene(_HarnessScene, HighwayEnv):
    def _create_road(self) -> None:
        super()._create_road()
        self._install_fast_road()


class RoundaboutScene(_HarnessScene, RoundaboutEnv):
    def _make_road(self) -> None:
        super()._make_road()
        self._install_fast_road()


class IntersectionScene(_HarnessScene, IntersectionEnv):
    def _make_road(self) -> None:
        super()._make_road()
        self._install_fast_road()


class RampMergeEnv(_HarnessScene, MergeGenericEnv):
    """highway-env's merge with a stream of ramp vehicles merging around the ego, and main-road traffic
    at a configurable speed (highway-env's own is 30 m/s, faster than the ego, so nothing would interact)."""

    def _make_road(self) -> None:
        super()._make_road()
        self._install_fast_road()

    def _make_vehicles(self) -> None:
        super()._make_vehicles()
        ego = self.vehicle
        main_speed = float(self.config["main_speed"])
        for vehicle in self.road.vehicles:
            if vehicle is not ego and isinstance(vehicle, IDMVehicle) and vehicle.lane_index[0] == "a":
                vehicle.speed = main_speed + self.np_random.uniform(-2.0, 2.0)
                vehicle.target_speed = vehicle.speed
        self.road.vehicles = [v for v in self.road.vehicles if v is ego or v.lane_index[0] != "j"]  # re-spawn ramp
        ramp = self.road.network.get_lane(("j", "k", 0))
        for i in range(int(self.config["ramp_vehicles"])):
            longitudinal = ego.position[0] + float(self.config["ramp_offset"]) - i * float(self.config["ramp_spacing"])
            longitudinal += self.np_random.uniform(-4.0, 4.0)
            if not 0.0 <= longitudinal <= ramp.length:
                continue
            vehicle = self.idm_class(
                self.road, ramp.position(longitudinal, 0.0), speed=18.0 + self.np_random.uniform(-2, 2)
            )
            vehicle.target_speed = main_speed + self.np_random.uniform(-2, 2)
            self.road.vehicles.append(vehicle)


SCENES: dict[str, type] = {
    "highway": HighwayScene,
    "merge": RampMergeEnv,
    "roundabout": RoundaboutScene,
    "intersection": IntersectionScene,
}
# Ego enters from o0 heading -y; in our right-handed frame o3 is a left turn.
INTERSECTION_DESTINATIONS = {"left": "o3", "straight": "o2", "right": "o1"}
ROUNDABOUT_RING = {"se", "ex", "ee", "nx", "ne", "wx", "we", "sx"}
MAX_LANE_LENGTH = 3000.0  # long highway-env lanes (10 km) are cut to a window around the ego

# intersection-v0 overwrites these IDM class attributes of its traffic's class (IDMVehicle, or a subclass such
# as AggressiveVehicle) on reset; restore every IDM class's own values before every reset so an episode does
# not depend on which scenarios ran before it in the same process, and reinstall a backend's own values before
# it steps, so that two scenes stepped alternately in one process (an intersection and a motorway) each drive
# with their own.
_IDM_CLASS_ATTRIBUTES = ("DISTANCE_WANTED", "COMFORT_ACC_MAX", "COMFORT_ACC_MIN", "TIME_WANTED")
_idm_class_owner: list[weakref.ref | None] = [None]  # the backend whose IDM class values are installed
IdmClassValues = dict[type, dict[str, float]]


def _idm_classes() -> list[type]:
    """IDMVehicle and every subclass defined so far (highway-env's, ours, a user's)."""
    classes, todo = [], [IDMVehicle]
    while todo:
        cls = todo.pop()
        classes.append(cls)
        todo.extend(cls.__subclasses__())
    return classes


def _own_idm_values(cls: type) -> dict[str, float]:
    """A class's own (not inherited) values of the attributes intersection-v0 sets."""
    return {name: vars(cls)[name] for name in _IDM_CLASS_ATTRIBUTES if name in vars(cls)}


def _idm_class_values() -> IdmClassValues:
    return {cls: _own_idm_values(cls) for cls in _idm_classes()}


_PRISTINE_IDM_VALUES = _idm_class_values()  # as highway-env defines them, before any scene reset


def _install_idm_class_values(values: IdmClassValues) -> None:
    for cls in _idm_classes():
        if cls not in _PRISTINE_IDM_VALUES:  # defined after this module: as it was when first seen
            _PRISTINE_IDM_VALUES[cls] = _own_idm_values(cls)
        own = values.get(cls, _PRISTINE_IDM_VALUES[cls])
        for name in _IDM_CLASS_ATTRIBUTES:
            if name in own:
                setattr(cls, name, own[name])
            elif name in vars(cls):  # a subclass that inherits the value
                delattr(cls, name)


class HarnessEgo(IndexedLaneDistance, Vehicle):
    """A highway-env vehicle whose state the harness sets; it never moves by itself."""

    def step(self, dt: float) -> None:
        self.on_state_update()

    def act(self, action: Any = None) -> None:
        pass

    def predict_trajectory_constant_speed(self, times: np.ndarray) -> tuple[list[np.ndarray], list[float]]:
        """The current pose at every time: what highway-env's version returns for a vehicle whose step
        does not move it, without its deep copy of the whole road (the intersection asks once per pair)."""
        return [self.position.copy() for _ in times], [self.heading for _ in times]


def _lane_type(scene: str, index: tuple[str, str, int], lane: AbstractLane) -> LaneType:
    start, end, _ = index
    if scene == "intersection" and start.startswith("ir"):
        return LaneType.JUNCTION
    if scene == "roundabout" and start in ROUNDABOUT_RING and end in ROUNDABOUT_RING:
        return LaneType.JUNCTION
    if lane.forbidden:
        return LaneType.RAMP
    return LaneType.ROAD


def _sample_lane(lane: AbstractLane, s_min: float, s_max: float) -> np.ndarray:
    spacing = 20.0 if isinstance(lane, StraightLane) and type(lane) is StraightLane else 1.5
    stations = np.append(np.arange(s_min, s_max, spacing), s_max)
    return np.array([lane.position(s, 0.0) for s in stations])


def _heading(line: np.ndarray, at: int) -> float:
    delta = line[1] - line[0] if at == 0 else line[-1] - line[-2]
    return float(np.arctan2(delta[1], delta[0]))


def _ahead(line: np.ndarray, point: np.ndarray) -> bool:
    """Whether point lies ahead of the end of line (within 60 degrees of its end heading)."""
    delta = point - line[-1]
    return abs(float(wrap_angle(np.arctan2(delta[1], delta[0]) - _heading(line, -1)))) < np.pi / 3


def _bridge(line_from: np.ndarray, line_to: np.ndarray, n_points: int = 10) -> np.ndarray:
    """Cubic Hermite curve from the end of one lane to the start of the next, tangent to both."""
    p0, p1 = line_from[-1], line_to[0]
    scale = np.linalg.norm(p1 - p0)
    m0 = scale * np.array([np.cos(_heading(line_from, -1)), np.sin(_heading(line_from, -1))])
    m1 = scale * np.array([np.cos(_heading(line_to, 0)), np.sin(_heading(line_to, 0))])
    u = np.linspace(0.0, 1.0, n_points)[:, None]
    return (
        (2 * u**3 - 3 * u**2 + 1) * p0 + (u**3 - 2 * u**2 + u) * m0 + (-2 * u**3 + 3 * u**2) * p1 + (u**3 - u**2) * m1
    )


# highway-env config keys that the harness sets from the spec's own fields.
HARNESS_KEYS = {"simulation_frequency", "policy_frequency", "duration", "action", "observation", "offscreen_rendering"}
EXTRA_KEYS = {"merge": {"ramp_vehicles": 1, "ramp_spacing": 25.0, "ramp_offset": 30.0, "main_speed": 30.0}}
# (low, high, integer) for the parameters the shipped scenarios tune; others are type-checked only.
RANGES = {
    "lanes_count": (1, 8, True),
    "vehicles_count": (0, 200, True),
    "initial_vehicle_count": (0, 200, True),
    "ramp_vehicles": (0, 50, True),
    "vehicles_density": (0.01, 10.0, False),
    "spawn_probability": (0.0, 1.0, False),
    "ramp_spacing": (1.0, 500.0, False),
    "ramp_offset": (-300.0, 300.0, False),
    "main_speed": (0.0, 40.0, False),
    "ego_spacing": (0.1, 100.0, False),
}


def check_spec(spec: ScenarioSpec) -> None:
    """Validate the highway-specific parts of a spec (map, road, traffic) before any simulator is built."""
    source = spec.source or spec.name
    if spec.map not in SCENES:
        maps = ", ".join(SCENES)
        raise UserError(f"{source}: field 'map': highway backend has no map '{spec.map}'; choose from {maps}")
    defaults = dict(SCENES[spec.map].default_config(), **EXTRA_KEYS.get(spec.map, {}))
    for section, values in (("road", spec.road), ("traffic", spec.traffic)):
        for key, value in values.items():
            where = f"{source}: field '{section}.{key}'"
            if key in HARNESS_KEYS:
                raise UserError(f"{where}: set by simbench from the scenario's own fields (duration_s, physics_hz)")
            if key not in defaults:
                valid = ", ".join(sorted(set(defaults) - HARNESS_KEYS))
                raise UserError(f"{where}: unknown key for map '{spec.map}'; valid keys are: {valid}")
            default = defaults[key]
            if isinstance(default, bool):
                ok = isinstance(value, bool)
            elif isinstance(default, (int, float)):
                ok = is_number(value)
            else:
                ok = default is None or isinstance(value, type(default))
            if not ok:
                raise UserError(f"{where}: must be a {type(default).__name__}, got {value!r}")
            if key in RANGES:
                low, high, integer = RANGES[key]
                if integer and value != int(value):
                    raise UserError(f"{where}: must be a whole number, got {value}")
                if not low <= value <= high:
                    raise UserError(f"{where}: must be in [{low}, {high}], got {value}")


class HighwayBackend:
    def __init__(self, spec: ScenarioSpec) -> None:
        check_spec(spec)
        self.spec = spec
        config: dict[str, Any] = {
            "simulation_frequency": int(round(spec.physics_hz)),
            "policy_frequency": int(round(spec.physics_hz)),
            "duration": spec.duration_s,
            "action": {"type": "ContinuousAction"},
            "offscreen_rendering": True,
        }
        config.update(EXTRA_KEYS.get(spec.map, {}))
        config.update(spec.road)
        config.update(spec.traffic)
        self._base_config = config
        self.env = SCENES[spec.map](config=dict(config))
        self._ids: dict[object, int] = {}
        self._id_counter = itertools.count()

    # -- episode -----------------------------------------------------------------------------
    def reset(self, seed: int) -> World:
        _install_idm_class_values(_PRISTINE_IDM_VALUES)
        rng = np.random.default_rng(seed)
        command = self.spec.command
        if command == "random":
            command = ("left", "straight", "right")[int(rng.integers(3))]
        if self.spec.map == "intersection":
            self.env.configure({"destination": INTERSECTION_DESTINATIONS.get(command, "o2")})
        self.env.reset(seed=int(seed))
        self._idm_values = _idm_class_values()  # what this scene's reset set (the intersection's own IDM)
        _idm_class_owner[0] = weakref.ref(self)
        self.road = self.env.unwrapped.road
        self.t = 0.0
        self.step_index = 0
        self._ids = {}
        self._id_counter = itertools.count()
        self._install_ego()
        # An unchanged map or route (every seed of most scenes) stays the very object of the episode before,
        # so that what planners, observers and the scorer compute once per map carries over to this episode.
        lanes, self._lane_keys = self._build_lane_map()
        self.lanes = self.lanes if _same_lane_map(getattr(self, "lanes", None), lanes) else lanes
        route = self._build_route(command)
        self.route = self.route if _same_route(getattr(self, "route", None), route) else route
        self.signals = np.full(len(self.lanes), Signal.NONE, dtype=np.int8)
        return self._world()

    def _install_ego(self) -> None:
        old = self.env.unwrapped.vehicle
        speed = self.spec.ego_speed if self.spec.ego_speed is not None else old.speed
        ego = HarnessEgo(self.road, old.position.copy(), old.heading, speed)
        self.road.vehicles[self.road.vehicles.index(old)] = ego
        env = self.env.unwrapped
        env.vehicle = ego
        if getattr(env, "controlled_vehicles", None):
            env.controlled_vehicles = [ego]
        ego.on_state_update()
        self.ego_vehicle = ego
        self.ego = EgoState(
            float(ego.position[0]),
            float(ego.position[1]),
            float(ego.heading),
            float(speed),
            length=ego.LENGTH,
            width=ego.WIDTH,
        )

    def _build_lane_map(self) -> tuple[LaneMap, list[tuple[str, str, int]]]:
        keys, lines, widths, types, limits = [], [], [], [], []
        ego_s = self.ego.x
        window = (ego_s - 150.0, ego_s + self.spec.speed_range[1] * self.spec.duration_s + 200.0)
        for start, ends in self.road.network.graph.items():
            for end, lanes in ends.items():
                for index, lane in enumerate(lanes):
                    s_min, s_max = 0.0, lane.length
                    if lane.length > MAX_LANE_LENGTH:  # straight highway lanes: keep the part we can reach
                        s_min = max(0.0, window[0] - lane.position(0, 0)[0])
                        s_max = min(lane.length, window[1] - lane.position(0, 0)[0])
                    keys.append((start, end, index))
                    lines.append(_sample_lane(lane, s_min, s_max))
                    widths.append(lane.width_at(0.0))
                    types.append(_lane_type(self.spec.map, (start, end, index), lane))
                    limits.append(lane.speed_limit or self.spec.speed_range[1])
        successors: list[list[int]] = [[] for _ in lines]
        index_of = {key: i for i, key in enumerate(keys)}
        for i, (start, end, _) in enumerate(keys):
            for next_end, next_lanes in self.road.network.graph.get(end, {}).items():
                candidates = [index_of[(end, next_end, j)] for j in range(len(next_lanes))]
                gaps = [np.linalg.norm(lines[j][0] - lines[i][-1]) for j in candidates]
                nearest = candidates[int(np.argmin(gaps))]
                for j, gap in zip(candidates, gaps):
                    turn = abs(float(wrap_angle(_heading(lines[j], 0) - _heading(lines[i], -1))))
                    if gap < 1.0 and turn < np.pi / 3:
                        successors[i].append(j)
                    elif j == nearest and 1.0 <= gap < 10.0 and turn < np.pi / 2 and _ahead(lines[i], lines[j][0]):
                        # highway-env's roundabout entries and exits leave a gap at the joint: bridge it
                        successors[i].append(len(lines))
                        successors.append([j])
                        keys.append((f"{start}->{end}#{keys[i][2]}", f"{end}->{next_end}#{j - candidates[0]}", -1))
                        lines.append(_bridge(lines[i], lines[j]))
                        widths.append(widths[i])
                        types.append(LaneType.JUNCTION)
                        limits.append(limits[i])
        lane_map = LaneMap(
            ids=tuple(f"{a}->{b}#{k}" if k >= 0 else f"bridge({a} | {b})" for a, b, k in keys),
            centerlines=tuple(lines),
            widths=np.array(widths, dtype=float),
            types=np.array(types, dtype=np.int8),
            speed_limits=np.array(limits, dtype=float),
            successors=tuple(tuple(succ) for succ in successors),
        )
        return lane_map, keys

    def _build_route(self, command: str) -> Route:
        """The ego's lane and the chain of lanes it must follow to its destination."""
        network = self.road.network
        start_key = self.ego_vehicle.lane_index
        route_keys = [start_key]
        if self.spec.map == "intersection":
            nodes = network.shortest_path(start_key[1], INTERSECTION_DESTINATIONS.get(command, "o2"))
        elif self.spec.map == "roundabout":
            nodes = network.shortest_path(start_key[1], "nxs")
        else:
            nodes = []
        current = start_key
        for next_node in nodes[1:]:
            current = self._nearest_next_lane(current, (current[1], next_node))
            route_keys.append(current)
        lanes = []
        for key in route_keys:
            lane = self._lane_keys.index(key)
            if lanes and lane not in self.lanes.successors[lanes[-1]]:
                lanes.extend(b for b in self.lanes.successors[lanes[-1]] if lane in self.lanes.successors[b])
            lanes.append(lane)
        if not nodes:  # straight roads: follow lane successors to the end of the map
            while True:
                succ = [j for j in self.lanes.successors[lanes[-1]] if self.lanes.types[j] != LaneType.RAMP]
                if not succ or succ[0] in lanes:
                    break
                lanes.append(succ[0])
        route = Route.from_lanes(self.lanes, tuple(lanes), Command.STRAIGHT)
        turn = wrap_angle(np.arctan2(*np.diff(route.centerline[-2:], axis=0)[0][::-1]) - self.ego.heading)
        cmd = Command.LEFT if turn > np.pi / 4 else Command.RIGHT if turn < -np.pi / 4 else Command.STRAIGHT
        return Route(route.lanes, route.centerline, cmd)

    def _nearest_next_lane(self, current: tuple[str, str, int], road: tuple[str, str]) -> tuple[str, str, int]:
        network = self.road.network
        end_point = network.get_lane(current).position(network.get_lane(current).length, 0)
        candidates = network.graph[road[0]][road[1]]
        distances = [np.linalg.norm(lane.position(0, 0) - end_point) for lane in candidates]
        return (road[0], road[1], int(np.argmin(distances)))

    # -- stepping ----------------------------------------------------------------------------
    def step(self, control: Control) -> World:
        owner = _idm_class_owner[0]
        if owner is None or owner() is not self:  # another scene stepped in between
            _install_idm_class_values(self._idm_values)
            _idm_class_owner[0] = weakref.ref(self)
        dt = self.spec.dt
        self.ego = bicycle_step(self.ego, control, dt)
        ego = self.ego_vehicle
        ego.position = np.array([self.ego.x, self.ego.y])
        ego.heading = self.ego.heading
        ego.speed = self.ego.speed
        ego.action = {"steering": self.ego.steer, "acceleration": self.ego.accel}
        ego.crashed = False
        self.road.act()
        self.road.step(dt)
        ego.crashed = False  # collisions are the scorer's business, not highway-env's
        self.t += dt
        self.step_index += 1
        if self.spec.map == "intersection" and self.step_index % int(round(self.spec.physics_hz)) == 0:
            env = self.env.unwrapped
            env._clear_vehicles()
            env._spawn_vehicle(spawn_probability=env.config["spawn_probability"])
        return self._world()

    def _agent_id(self, obj: object) -> int:
        """A vehicle's or object's id for the episode: the next number when first seen, then kept.

        Keyed by the object itself, which the table keeps alive until the next reset: the intersection
        clears and spawns vehicles in the same step, and a key such as id(obj) would hand a cleared
        vehicle's id (and history) to the new one that Python puts at its freed address.
        """
        if obj not in self._ids:
            self._ids[obj] = next(self._id_counter)
        return self._ids[obj]

    def _world(self) -> World:
        others = [v for v in self.road.vehicles if v is not self.ego_vehicle] + list(self.road.objects)
        n = len(others)
        if n:
            xy = np.array([v.position for v in others], dtype=float)
            heading = np.array([v.heading for v in others], dtype=float)
            static = [is_kind(type(v), Obstacle) for v in others]
            speed = np.array([0.0 if s else v.speed for v, s in zip(others, static)], dtype=float)
            agents = Agents(
                ids=np.array([self._agent_id(v) for v in others], dtype=np.int64),
                xy=xy,
                heading=heading,
                velocity=np.stack([speed * np.cos(heading), speed * np.sin(heading)], axis=-1),
                length=np.array([v.LENGTH for v in others], dtype=float),
                width=np.array([v.WIDTH for v in others], dtype=float),
                kind=np.array([AgentKind.STATIC if s else AgentKind.VEHICLE for s in static], np.int8),
            )
        else:
            agents = Agents.empty()
        return snapshot(self, agents)

    def close(self) -> None:
        self.env.close()


def _same_arrays(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> bool:
    """Equal shapes, dtypes and bits (so -0.0 differs from 0.0, and NaN equals itself)."""
    return len(a) == len(b) and all(
        x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes() for x, y in zip(a, b)
    )


def _same_lane_map(old: LaneMap | None, new: LaneMap) -> bool:
    """Whether two lane maps hold the same lanes, bit for bit (all the rest of a LaneMap derives from these)."""
    return (
        old is not None
        and old.ids == new.ids
        and old.successors == new.successors
        and _same_arrays((old.widths, old.types, old.speed_limits), (new.widths, new.types, new.speed_limits))
        and _same_arrays(old.centerlines, new.centerlines)
    )


def _same_route(old: Route | None, new: Route) -> bool:
    return (
        old is not None
        and old.lanes == new.lanes
        and old.command == new.command
        and _same_arrays((old.centerline,), (new.centerline,))
    )
