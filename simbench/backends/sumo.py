"""SUMO backend (libsumo): SUMO builds the road and drives the traffic; the harness drives the ego.

Networks are plain XML under ``scenarios/sumo/<map>/`` (one ``.netccfg`` plus the files it names), shipped
compiled beside them; an edited source is recompiled with netconvert on first use and cached outside the
package.  Traffic is planned in Python from a numpy generator seeded by the episode seed and SUMO runs with
``--seed``, so an episode is a pure function of (spec, seed).  The ego is a SUMO vehicle that SUMO never
moves: every step the harness advances its bicycle model and places it with ``moveToXY``, so SUMO traffic
reacts to it.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import math
import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import libsumo
import numpy as np
import sumolib
from libsumo import constants as tc

from simbench.backends import snapshot
from simbench.control import Control, bicycle_step
from simbench.errors import UserError, is_number
from simbench.geometry import interpolate_polyline, wrap_angle
from simbench.scenario import SCENARIO_DIR, ScenarioSpec
from simbench.world import AgentKind, Agents, Command, EgoState, LaneMap, LaneType, Route, Signal, World

NETWORK_DIR = SCENARIO_DIR / "sumo"
EGO_ID = "ego"
EGO_TYPE = "simbench_ego"
EGO_LENGTH, EGO_WIDTH = 5.0, 2.0
SUMO_ERRORS = (libsumo.TraCIException, libsumo.FatalTraCIError)
_VEHICLE_VARS = (tc.VAR_POSITION, tc.VAR_ANGLE, tc.VAR_SPEED, tc.VAR_LENGTH, tc.VAR_WIDTH)
_ROAD_KEYS = {"ego_route", "ego_depart_pos"}
_TRAFFIC_KEYS = {"vehicles_per_hour_per_lane", "lane_vehicles_per_hour", "turn_weights"}
# Pre-placed traffic keeps this clear of the ego's start (metres behind / ahead of its front bumper).
EGO_CLEAR_BEHIND, EGO_CLEAR_AHEAD = 50.0, 30.0

# SUMO link state character -> Signal; 'u' (red-yellow) and 's' (stop first) still mean stop.
_SIGNAL_LUT = np.full(256, Signal.NONE, dtype=np.int8)
for _chars, _signal in (("Gg", Signal.GREEN), ("yY", Signal.YELLOW), ("rRus", Signal.RED)):
    for _char in _chars:
        _SIGNAL_LUT[ord(_char)] = _signal

_active: SumoBackend | None = None  # libsumo runs one simulation per process


def cache_dir() -> Path:
    return Path(os.environ.get("SIMBENCH_CACHE", Path.home() / ".cache" / "simbench")).expanduser() / "sumo"


def _sources(map_name: str) -> tuple[Path, str]:
    """The map's netconvert configuration and a digest of its plain-XML sources (not of compiled networks)."""
    source_dir = NETWORK_DIR / map_name
    configs = sorted(source_dir.glob("*.netccfg"))
    if len(configs) != 1:
        available = sorted(p.name for p in NETWORK_DIR.iterdir() if p.is_dir()) if NETWORK_DIR.exists() else []
        raise UserError(f"sumo backend has no map {map_name!r}; choose from {', '.join(available)}")
    digest = hashlib.sha256(importlib.metadata.version("libsumo").encode())
    for path in sorted(source_dir.iterdir()):
        if path.is_file() and not path.name.endswith(".net.xml"):
            digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return configs[0], digest.hexdigest()[:16]


def _stamp(digest: str) -> str:
    return f"<!-- simbench: built by netconvert from the sources with digest {digest} -->"


def network_file(map_name: str) -> Path:
    """The compiled network of a map: the one shipped beside its sources (``<map>.net.xml``) while those are
    what it was built from, so an installation needs no netconvert; otherwise (an edited source, another
    SUMO) built with netconvert on first use and cached, keyed by the sources' digest."""
    config, digest = _sources(map_name)
    shipped = config.parent / f"{map_name}.net.xml"
    if shipped.exists():
        with open(shipped) as handle:
            if _stamp(digest) in handle.read(400):
                return shipped
    target = cache_dir() / f"{map_name}-{digest}.net.xml"
    if not target.exists():
        build_network(map_name, target)
    return target


def build_network(map_name: str, target: Path) -> None:
    """netconvert the map's sources into target, atomically (concurrent workers never see half a file), with
    netconvert's header (a date, this machine's paths) replaced by the sources' digest.

    After editing a map's sources, refresh the shipped network with
    ``python -c "from simbench.backends.sumo import *; build_network('MAP', NETWORK_DIR / 'MAP' / 'MAP.net.xml')"``.
    """
    config, digest = _sources(map_name)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{map_name}-", suffix=".net.xml")
    os.close(handle)
    try:
        subprocess.run(
            [sumolib.checkBinary("netconvert"), "-c", str(config), "-o", tmp],
            check=True,
            capture_output=True,
            text=True,
        )
        text = Path(tmp).read_text()
        header_end = text.index("-->") + len("-->")
        Path(tmp).write_text(text[: text.index("<!--")] + _stamp(digest) + text[header_end:])
        Path(tmp).chmod(0o644)  # mkstemp's 0600 would keep a shipped network from other users
        os.replace(tmp, target)
    except FileNotFoundError:
        raise UserError(
            f"the SUMO network of {map_name!r} must be rebuilt (its sources changed) and that needs netconvert: "
            "pip install 'simbench[sumo-build]'"
        ) from None
    except subprocess.CalledProcessError as error:
        raise RuntimeError(f"netconvert failed for {map_name}: {error.stderr.strip()}") from error
    finally:
        Path(tmp).unlink(missing_ok=True)


@dataclass(frozen=True)
class Network:
    """A compiled map: the sumolib view for routing and the LaneMap shared by all its episodes."""

    path: Path
    net: sumolib.net.Net
    lanes: LaneMap
    lane_index: dict[str, int]


_networks: dict[Path, Network] = {}


def load_network(map_name: str) -> Network:
    """The map's Network, parsed once per process (sumolib parsing dominates a reset otherwise)."""
    path = network_file(map_name)
    if path not in _networks:
        net = sumolib.net.readNet(str(path), withInternal=True)
        lanes = [
            lane
            for edge in net.getEdges(withInternal=True)
            if edge.getFunction() in ("", "internal")
            for lane in edge.getLanes()
        ]
        lane_index = {lane.getID(): i for i, lane in enumerate(lanes)}
        successors = []
        for lane in lanes:
            # A connection through a junction leads into its internal (via) lane, not past it.
            targets = (conn.getViaLaneID() or conn.getToLane().getID() for conn in lane.getOutgoing())
            successors.append(tuple(dict.fromkeys(lane_index[t] for t in targets if t in lane_index)))
        types = [
            LaneType.JUNCTION
            if lane.getEdge().getFunction() == "internal"
            else LaneType.RAMP
            if lane.getParam("simbench.type") == "ramp"
            else LaneType.ROAD
            for lane in lanes
        ]
        lane_map = LaneMap(
            ids=tuple(lane_index),
            centerlines=tuple(np.array(lane.getShape(), dtype=float) for lane in lanes),
            widths=np.array([lane.getWidth() for lane in lanes], dtype=float),
            types=np.array(types, dtype=np.int8),
            speed_limits=np.array([lane.getSpeed() for lane in lanes], dtype=float),
            successors=tuple(successors),
        )
        _networks[path] = Network(path, net, lane_map, lane_index)
    return _networks[path]


@dataclass(frozen=True)
class Departure:
    """One planned traffic vehicle; pos None means it enters at the start of its first edge."""

    vehicle: str
    edges: tuple[str, ...]
    depart: float
    lane: int
    pos: float | None


def _random_route(net: Any, lane: Any, rng: np.random.Generator, turn_weights: dict[str, float]) -> tuple[str, ...]:
    """Edges of a random walk that starts with one of the lane's own connections (no lane change needed)."""
    edges = [lane.getEdge().getID()]
    options = lane.getOutgoing()
    while options:
        by_edge = {conn.getTo().getID(): conn.getDirection() for conn in options}
        names = [name for name in by_edge if name not in edges]
        if not names:
            break
        weights = np.array([turn_weights.get(by_edge[name], 1.0) for name in names], dtype=float)
        name = names[int(rng.choice(len(names), p=weights / weights.sum()))]
        edges.append(name)
        options = [conn for next_lane in net.getEdge(name).getLanes() for conn in next_lane.getOutgoing()]
    return tuple(edges)


def _edge_depths(net: Any) -> dict[str, int]:
    """Edges' distance (in edges) from the network's entries, to insert downstream traffic first."""
    depth = {edge.getID(): 0 for edge in net.getEdges(withInternal=False) if not edge.getIncoming()}
    frontier = list(depth)
    while frontier:
        edge = frontier.pop(0)
        for succ in net.getEdge(edge).getOutgoing():
            if succ.getID() not in depth:
                depth[succ.getID()] = depth[edge] + 1
                frontier.append(succ.getID())
    return depth


def plan_traffic(
    network: Network, traffic: dict[str, Any], duration: float, rng: np.random.Generator, ego_lane: str, ego_pos: float
) -> list[Departure]:
    """Vehicles spread along every lane at t=0 (so traffic is present from the start) plus Poisson
    arrivals at the network's entry lanes for the rest of the episode.

    Pre-placed vehicles are listed downstream first: SUMO then inserts each behind its leader at a
    safe speed instead of refusing it for lack of room to a follower already there.
    """
    net = network.net
    default_rate = float(traffic.get("vehicles_per_hour_per_lane", 900.0))
    lane_rates = {str(k): float(v) for k, v in traffic.get("lane_vehicles_per_hour", {}).items()}
    turn_weights = {str(k): float(v) for k, v in traffic.get("turn_weights", {}).items()}
    depths = _edge_depths(net)
    placed: list[tuple[int, float, Any]] = []
    arrivals: list[tuple[float, Any]] = []
    for edge in net.getEdges(withInternal=False):
        for lane in edge.getLanes():
            rate = lane_rates.get(lane.getID(), default_rate)
            if rate <= 0:
                continue
            speed, length = lane.getSpeed(), lane.getLength()
            mean_gap, min_gap = speed * 3600.0 / rate, 7.5 + speed  # front to front: car + minGap + 1 s
            pos = 10.0 + rng.exponential(mean_gap)
            while pos < length - 5.0:
                if not (lane.getID() == ego_lane and ego_pos - EGO_CLEAR_BEHIND < pos < ego_pos + EGO_CLEAR_AHEAD):
                    placed.append((depths.get(edge.getID(), 0), pos, lane))
                pos += max(min_gap, rng.exponential(mean_gap))
            if not edge.getIncoming():
                depart = rng.exponential(3600.0 / rate)
                while depart < duration:
                    arrivals.append((depart, lane))
                    depart += max(1.0, rng.exponential(3600.0 / rate))
    placed.sort(key=lambda item: (-item[0], -item[1]))
    departures = [(0.0, lane, round(pos, 2)) for _, pos, lane in placed]
    departures += [(round(depart, 1), lane, None) for depart, lane in arrivals]
    return [
        Departure(f"v{i}", _random_route(net, lane, rng, turn_weights), depart, lane.getIndex(), pos)
        for i, (depart, lane, pos) in enumerate(departures)
    ]


def _route_lanes(network: Network, edges: tuple[str, ...], command: str) -> list[str]:
    """The ego's lane chain along its edges, through the junctions' internal lanes; left turns start
    in the leftmost lane that can make the turn, everything else in the rightmost."""
    net = network.net
    first = net.getEdge(edges[0])
    lanes = [
        lane
        for lane in first.getLanes()
        if len(edges) == 1 or any(conn.getTo().getID() == edges[1] for conn in lane.getOutgoing())
    ]
    if not lanes:
        raise UserError(f"sumo ego_route {list(edges)}: edge {edges[0]} has no connection to {edges[1]}")
    lane = lanes[-1] if command == "left" else lanes[0]
    chain = [lane.getID()]
    for next_edge in edges[1:]:
        conns = [conn for conn in lane.getOutgoing() if conn.getTo().getID() == next_edge]
        if not conns:
            raise UserError(f"sumo ego_route {list(edges)}: lane {lane.getID()} does not lead to {next_edge}")
        target, via = conns[0].getToLane(), conns[0].getViaLaneID()
        while via:
            chain.append(via)
            via = next(c.getViaLaneID() for c in net.getLane(via).getOutgoing() if c.getToLane() is target)
        chain.append(target.getID())
        lane = target
    return chain


def _check_keys(spec: ScenarioSpec, name: str, given: dict[str, Any], known: set[str]) -> None:
    unknown = sorted(set(given) - known)
    if unknown:
        raise UserError(
            f"{spec.source or spec.name}: field '{name}': unknown key(s) {', '.join(unknown)}; "
            f"valid keys are: {', '.join(sorted(known))}"
        )


def _is_number(value: Any, low: float = 0.0) -> bool:
    return is_number(value) and value >= low


def check_spec(spec: ScenarioSpec) -> None:
    """Validate the SUMO-specific parts of a spec (map, road, traffic) before any simulation starts."""
    source = spec.source or spec.name

    def fail(field: str, message: str) -> None:
        raise UserError(f"{source}: field '{field}': {message}")

    if not (NETWORK_DIR / spec.map).is_dir():
        available = sorted(p.name for p in NETWORK_DIR.iterdir() if p.is_dir()) if NETWORK_DIR.exists() else []
        fail("map", f"sumo backend has no map '{spec.map}'; choose from {', '.join(available)}")
    _check_keys(spec, "road", spec.road, _ROAD_KEYS)
    _check_keys(spec, "traffic", spec.traffic, _TRAFFIC_KEYS)
    routes = spec.road.get("ego_route")
    if routes is None:
        fail("road.ego_route", "required: a mapping of command (left / straight / right) to a list of edge ids")
    if not (isinstance(routes, dict) and routes):
        fail("road.ego_route", "must be a non-empty mapping of command to a list of edge ids")
    for command, edges in routes.items():
        if command not in ("left", "straight", "right"):
            fail("road.ego_route", f"unknown command '{command}'; use left, straight or right")
        if not (isinstance(edges, list) and edges and all(isinstance(e, str) and e for e in edges)):
            fail(f"road.ego_route.{command}", "must be a non-empty list of edge ids")
    if "ego_depart_pos" in spec.road and not _is_number(spec.road["ego_depart_pos"]):
        fail("road.ego_depart_pos", f"must be a number >= 0 (metres), got {spec.road['ego_depart_pos']!r}")
    traffic = spec.traffic
    rate = traffic.get("vehicles_per_hour_per_lane", 0.0)
    if not _is_number(rate):
        fail("traffic.vehicles_per_hour_per_lane", f"must be a number >= 0, got {rate!r}")
    for name in ("lane_vehicles_per_hour", "turn_weights"):
        value = traffic.get(name, {})
        if not (isinstance(value, dict) and all(_is_number(v) for v in value.values())):
            fail(f"traffic.{name}", f"must be a mapping of id to a number >= 0, got {value!r}")


class SumoBackend:
    def __init__(self, spec: ScenarioSpec) -> None:
        check_spec(spec)
        self.spec = spec
        self.network = load_network(spec.map)
        self.lanes = self.network.lanes
        self._running = False

    # -- episode -----------------------------------------------------------------------------
    def reset(self, seed: int) -> World:
        rng = np.random.default_rng(seed)
        command = self.spec.command
        if command == "random":
            command = ("left", "straight", "right")[int(rng.integers(3))]
        routes = {str(k): tuple(v) for k, v in self.spec.road["ego_route"].items()}
        edges = routes.get(command, next(iter(routes.values())))
        route_lane_ids = _route_lanes(self.network, edges, command)
        self.route = self._build_route(route_lane_ids)
        start_lane = self.network.lane_index[route_lane_ids[0]]
        depart_pos = float(self.spec.road.get("ego_depart_pos", 20.0))  # of the front bumper, as SUMO counts
        (center,), (heading,) = interpolate_polyline(
            self.lanes.centerlines[start_lane], np.array([depart_pos - 0.5 * EGO_LENGTH])
        )
        speed = self.spec.ego_speed if self.spec.ego_speed is not None else float(self.lanes.speed_limits[start_lane])
        self.ego = EgoState(
            float(center[0]), float(center[1]), float(heading), float(speed), length=EGO_LENGTH, width=EGO_WIDTH
        )
        departures = plan_traffic(
            self.network, self.spec.traffic, self.spec.duration_s + 1.0, rng, route_lane_ids[0], depart_pos
        )
        # A vehicle's id is its departure's index: each is added once, under its own name, into a fresh
        # simulation, so no id is reused within an episode.
        self._agent_ids = {departure.vehicle: i for i, departure in enumerate(departures)}
        try:
            self._start(seed)
            self._add_ego(edges, route_lane_ids[0], depart_pos)
            for departure in departures:
                libsumo.route.add(departure.vehicle, list(departure.edges))
                libsumo.vehicle.add(
                    departure.vehicle,
                    departure.vehicle,
                    depart=str(departure.depart),
                    departLane=str(departure.lane),
                    departPos="base" if departure.pos is None else str(departure.pos),
                    departSpeed="max",
                )
            placed = {departure.vehicle for departure in departures if departure.pos is not None}
            self._setup_signals(rng)
            libsumo.simulation.subscribe([tc.VAR_DEPARTED_VEHICLES_IDS])
            libsumo.simulationStep()
            for vehicle in libsumo.simulation.getPendingVehicles():
                if vehicle in placed:  # no room after all: drop it rather than let it pop up later
                    libsumo.vehicle.remove(vehicle)
            self._subscribe_departed()
            self.signals = self._read_signals()
        except SUMO_ERRORS:
            self._shutdown()
            raise
        self.t = 0.0
        self.step_index = 0
        return self._world()

    def _start(self, seed: int) -> None:
        global _active
        if _active is not None:
            _active._shutdown()
        elif libsumo.isLoaded():  # left open by someone else in this process
            libsumo.close()
        libsumo.start(
            [
                "sumo",
                "-n",
                str(self.network.path),
                "--seed",
                str(int(seed)),
                "--step-length",
                str(self.spec.dt),
                "--collision.action",
                "none",
                "--collision.check-junctions",
                "true",
                "--time-to-teleport",
                "-1",
                "--no-step-log",
                "true",
                "--no-warnings",
                "true",
            ]
        )
        _active = self
        self._running = True

    def _add_ego(self, edges: tuple[str, ...], lane_id: str, depart_pos: float) -> None:
        """Insert the ego where the harness put it; SUMO must neither drive nor lane-change it."""
        libsumo.vehicletype.copy("DEFAULT_VEHTYPE", EGO_TYPE)
        libsumo.vehicletype.setLength(EGO_TYPE, self.ego.length)
        libsumo.vehicletype.setWidth(EGO_TYPE, self.ego.width)
        libsumo.route.add(EGO_ID, list(edges))
        lane = self.network.net.getLane(lane_id)
        libsumo.vehicle.add(
            EGO_ID,
            EGO_ID,
            typeID=EGO_TYPE,
            depart="now",
            departLane=str(lane.getIndex()),
            departPos=str(depart_pos),
            departSpeed=str(self.ego.speed),
        )
        libsumo.vehicle.setSpeedMode(EGO_ID, 0)
        libsumo.vehicle.setLaneChangeMode(EGO_ID, 0)
        self._place_ego(self.ego)

    def _setup_signals(self, rng: np.random.Generator) -> None:
        """Per traffic light, the LaneMap index of the incoming lane of each of its links; each light starts
        at a seed-dependent point of its cycle, so the ego meets every phase across seeds."""
        self._tls_links: dict[str, np.ndarray] = {}
        self.signals = np.full(len(self.lanes), Signal.NONE, dtype=np.int8)
        for tls in libsumo.trafficlight.getIDList():
            durations = [phase.duration for phase in libsumo.trafficlight.getAllProgramLogics(tls)[0].phases]
            offset = float(rng.uniform(0.0, sum(durations)))
            phase = int(np.searchsorted(np.cumsum(durations), offset, side="right"))
            libsumo.trafficlight.setPhase(tls, phase)
            libsumo.trafficlight.setPhaseDuration(tls, float(np.cumsum(durations)[phase] - offset))
            links = libsumo.trafficlight.getControlledLinks(tls)
            self._tls_links[tls] = np.array([self.network.lane_index[link[0][0]] if link else -1 for link in links])
            libsumo.trafficlight.subscribe(tls, [tc.TL_RED_YELLOW_GREEN_STATE])
        self._tls_states: dict[str, str] = {}

    def _read_signals(self) -> np.ndarray:
        """Signal per lane: the most permissive state among the links leaving its stop line.

        A new array only when a light changed, so earlier Worlds keep their own signals.
        """
        states = {
            tls: values[tc.TL_RED_YELLOW_GREEN_STATE]
            for tls, values in libsumo.trafficlight.getAllSubscriptionResults().items()
        }
        if states == self._tls_states:
            return self.signals
        self._tls_states = states
        best = np.full(len(self.lanes), 127, dtype=np.int8)
        for tls, state in states.items():
            codes = _SIGNAL_LUT[np.frombuffer(state.encode(), dtype=np.uint8)]
            lanes = self._tls_links[tls]
            valid = (lanes >= 0) & (codes >= 0)
            np.minimum.at(best, lanes[valid], codes[valid])
        return np.where(best == 127, Signal.NONE, best).astype(np.int8)

    def _build_route(self, lane_ids: list[str]) -> Route:
        route = Route.from_lanes(self.lanes, tuple(self.network.lane_index[i] for i in lane_ids), Command.STRAIGHT)
        start, end = np.diff(route.centerline[:2], axis=0)[0], np.diff(route.centerline[-2:], axis=0)[0]
        turn = wrap_angle(np.arctan2(end[1], end[0]) - np.arctan2(start[1], start[0]))
        cmd = Command.LEFT if turn > np.pi / 4 else Command.RIGHT if turn < -np.pi / 4 else Command.STRAIGHT
        return Route(route.lanes, route.centerline, cmd)

    # -- stepping ----------------------------------------------------------------------------
    def step(self, control: Control) -> World:
        if not self._running:
            raise RuntimeError("SumoBackend.step before reset, after close, or after another SumoBackend took over")
        ego = bicycle_step(self.ego, control, self.spec.dt)
        try:
            self._place_ego(ego)
            libsumo.simulationStep()
            self._subscribe_departed()
            self.signals = self._read_signals()
        except SUMO_ERRORS:
            self._shutdown()  # a failed simulation is not reusable; reset() starts a fresh one
            raise
        self.ego = ego
        self.t += self.spec.dt
        self.step_index += 1
        return self._world()

    def _place_ego(self, ego: EgoState) -> None:
        """moveToXY takes the front bumper and a navigational angle (degrees, 0 = north, clockwise)."""
        half = 0.5 * ego.length
        angle = (90.0 - math.degrees(ego.heading)) % 360.0
        libsumo.vehicle.moveToXY(
            EGO_ID,
            "",
            -1,
            ego.x + half * math.cos(ego.heading),
            ego.y + half * math.sin(ego.heading),
            angle,
            keepRoute=2,
        )
        libsumo.vehicle.setSpeed(EGO_ID, ego.speed)

    def _subscribe_departed(self) -> None:
        for vehicle in libsumo.simulation.getSubscriptionResults()[tc.VAR_DEPARTED_VEHICLES_IDS]:
            if vehicle != EGO_ID:
                libsumo.vehicle.subscribe(vehicle, _VEHICLE_VARS)

    def _world(self) -> World:
        results = libsumo.vehicle.getAllSubscriptionResults()  # traffic only: the ego is not subscribed
        if results:
            rows = np.array(
                [
                    (*r[tc.VAR_POSITION], r[tc.VAR_ANGLE], r[tc.VAR_SPEED], r[tc.VAR_LENGTH], r[tc.VAR_WIDTH])
                    for r in results.values()
                ]
            )
            heading = np.radians(90.0 - rows[:, 2])
            direction = np.stack([np.cos(heading), np.sin(heading)], axis=-1)
            agents = Agents(
                ids=np.array([self._agent_ids[vehicle] for vehicle in results], dtype=np.int64),
                xy=rows[:, :2] - 0.5 * rows[:, 4:5] * direction,  # SUMO reports the front bumper
                heading=wrap_angle(heading),
                velocity=rows[:, 3:4] * direction,
                length=rows[:, 4].copy(),
                width=rows[:, 5].copy(),
                kind=np.full(len(rows), AgentKind.VEHICLE, dtype=np.int8),
            )
        else:
            agents = Agents.empty()
        return snapshot(self, agents)

    def _shutdown(self) -> None:
        global _active
        self._running = False
        if _active is self:
            _active = None
            if libsumo.isLoaded():
                libsumo.close()

    def close(self) -> None:
        self._shutdown()
