"""bev-rules: a page of rules on the student's own inputs, the BEV raster and the ego status.

Follow the route band; keep a time gap to the nearest occupied pixel ahead in the band (other agents and
red / yellow stop lines); slow for the band's bends. It is the reference a learned BEV student must beat:
what the student learns beyond these rules is what distillation and data add.
"""

from __future__ import annotations

import numpy as np

from simbench.agent import Agent, AgentInput
from simbench.control import PLAN_DT, PLAN_STEPS, Plan
from simbench.geometry import interpolate_polyline, polyline_arclength
from simbench.observe.bev import CHANNELS, BevConfig
from simbench.observe.structured import STATUS_SPEED

LOOK_AHEAD_M = 30.0  # the raster shows 32 m ahead
CORRIDOR_M = 1.3  # half-width of the band searched for obstacles
TIME_GAP_S = 1.5
STANDSTILL_GAP_M = 4.0  # from the ego's front bumper
MAX_LAT_ACCEL = 2.0  # m/s^2 in the band's bends
ACCEL_RANGE = (-4.0, 1.5)  # m/s^2


class BevRulesAgent(Agent):
    name = "bev-rules"
    inputs = frozenset({"bev", "status"})

    def __init__(self, config: BevConfig = BevConfig()) -> None:
        self.config = config
        self.centre = np.array([config.size / 2.0, config.size / 2.0 + config.ego_offset * config.size])

    def reset(self, scenario, seed: int) -> None:
        self._cruise = float(scenario.speed_range[1])

    def act(self, observation: AgentInput) -> Plan:
        bev, speed = observation.bev, float(observation.status[STATUS_SPEED])
        path = self._route_band(bev[CHANNELS.index("route")] > 0)
        occupied = (bev[CHANNELS.index("agents_t0")] > 0) | (bev[CHANNELS.index("stop_signals")] > 0)
        gap = self._free_distance(path, occupied) - STANDSTILL_GAP_M
        target = min(self._cruise, max(0.0, gap) / TIME_GAP_S, self._bend_speed(path))
        accel = float(np.clip(target - speed, *ACCEL_RANGE))
        t = np.arange(1, PLAN_STEPS + 1) * PLAN_DT
        stop = speed / -accel if accel < 0 else np.inf
        t = np.minimum(t, stop)
        stations = speed * t + 0.5 * accel * t**2
        xy, heading = interpolate_polyline(path, stations)
        return Plan(np.column_stack([xy, heading]))

    def _route_band(self, route: np.ndarray) -> np.ndarray:
        """Ego-frame points [N, 2] along the middle of the route band, row by row from the ego forward,
        each row's run of route pixels taken nearest the previous point; straight on where the band ends."""
        res, (u0, v0) = self.config.resolution, self.centre
        points, u = [np.zeros(2)], u0
        for row in range(int(v0) - 1, max(-1, int(v0 - LOOK_AHEAD_M / res)), -1):
            columns = np.flatnonzero(route[row])
            if not len(columns):
                break
            runs = np.split(columns, np.flatnonzero(np.diff(columns) > 1) + 1)
            run = min(runs, key=lambda r: abs(r.mean() - u))
            u = float(run.mean())
            points.append(np.array([(v0 - row) * res, (u0 - u) * res]))
        points = np.array(points)
        if len(points) < 3:
            points = np.array([[0.0, 0.0], [1.0, 0.0]])
        direction = points[-1] - points[max(0, len(points) - 5)]
        direction /= max(np.linalg.norm(direction), 1e-6)
        return np.vstack([points, points[-1] + 200.0 * direction])

    def _free_distance(self, path: np.ndarray, occupied: np.ndarray) -> float:
        """Metres along the path to the first occupied pixel within the corridor (past the ego's own box)."""
        res, (u0, v0) = self.config.resolution, self.centre
        half = int(np.ceil(CORRIDOR_M / res))
        stations = np.arange(2.5, LOOK_AHEAD_M, res)
        xy, _ = interpolate_polyline(path, stations)
        columns, rows = np.round(u0 - xy[:, 1] / res).astype(int), np.round(v0 - xy[:, 0] / res).astype(int)
        for station, u, v in zip(stations, columns, rows):
            if 0 <= v < occupied.shape[0] and occupied[v, max(0, u - half) : u + half + 1].any():
                return float(station)
        return np.inf

    @staticmethod
    def _bend_speed(path: np.ndarray) -> float:
        """The highest speed that takes the band's sharpest bend ahead at MAX_LAT_ACCEL."""
        stations = polyline_arclength(path)
        # From 3 m on: the first metres join the ego to the band's middle, a shift, not a bend.
        _, heading = interpolate_polyline(path, np.arange(3.0, min(LOOK_AHEAD_M, stations[-1]), 2.0))
        curvature = np.abs(np.diff(np.unwrap(heading))).max(initial=0.0) / 2.0
        return float(np.sqrt(MAX_LAT_ACCEL / max(curvature, 1e-6)))
