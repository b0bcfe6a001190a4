"""bev-rules: a page of rules on the student's own inputs, the BEV raster and the ego status.

Follow the route band; drive IDM toward the lane's speed limit (read from the raster, and lower in the
band's bends) behind the nearest occupied pixel ahead in the band (other agents and red / yellow stop
lines), whose speed is read from how far it moved since the previous agent frame, braking no harder than
comfortable unless stopping behind it needs more. It sees the student's raster and is the reference a
learned BEV student must beat: what the student learns beyond these rules is what distillation and data add.
"""

from __future__ import annotations

import numpy as np

from agents.distilldrive.agent import student_raster
from simbench.agent import Agent, AgentInput
from simbench.control import PLAN_DT, PLAN_STEPS, Plan
from simbench.geometry import interpolate_polyline, polyline_arclength
from simbench.observe.bev import CHANNELS, SPEED_LIMIT_SCALE, BevConfig
from simbench.observe.structured import STATUS_SPEED

CORRIDOR_M = 1.3  # half-width of the band searched for obstacles
EGO_FRONT_M = 2.5  # from the ego's centre to its front bumper
MAX_LAT_ACCEL = 2.0  # m/s^2 in the band's bends
BAND_SMOOTHING = 3  # rows (odd) averaged along the route band
# IDM (Treiber et al. 2000)
MAX_ACCEL, COMFORT_DECEL = 1.5, 2.0  # m/s^2
TIME_HEADWAY_S, MIN_GAP_M, DELTA = 1.5, 4.0, 4.0
MAX_DECEL = 8.0  # m/s^2
SIM_DT = 0.1  # s: the plan's speed profile is integrated at the physics rate


class BevRulesAgent(Agent):
    name = "bev-rules"
    inputs = frozenset({"bev", "status"})

    def __init__(self, config: BevConfig | None = None) -> None:
        config = config or student_raster()  # the shipped student's raster
        self.bev_config = config
        self.centre = np.array([config.size / 2.0, config.size / 2.0 + config.ego_offset * config.size])

    def reset(self, scenario, seed: int) -> None:
        self._top_speed = float(scenario.speed_range[1])

    def act(self, observation: AgentInput) -> Plan:
        bev, status = observation.bev, observation.status
        path = self._route_band(bev[CHANNELS.index("route")] > 0)
        agent = self._free_distance(path, bev[CHANNELS.index("agents_t0")] > 0)
        obstacle = min(agent, self._free_distance(path, bev[CHANNELS.index("stop_signals")] > 0))
        speed = float(status[STATUS_SPEED])
        leader_speed = 0.0  # a stop line
        if np.isfinite(agent) and agent == obstacle:
            before = self._free_distance(path, bev[CHANNELS.index("agents_t-1")] > 0)
            # An agent not in the band a frame ago (it came into view or cut in) is taken to drive at our
            # speed until the next plan measures it.
            leader_speed = (obstacle - before) / self.bev_config.history_stride_s if before <= obstacle else speed
        target = min(self._top_speed, self._speed_limit(bev), self._bend_speed(path))
        stations = self._speed_profile(speed, target, obstacle - EGO_FRONT_M, leader_speed)
        xy, heading = interpolate_polyline(path, stations)
        return Plan(np.column_stack([xy, heading]))

    @staticmethod
    def _speed_profile(speed: float, target: float, gap: float, leader_speed: float) -> np.ndarray:
        """Stations [PLAN_STEPS] of the ego every PLAN_DT, driving IDM behind a leader gap metres ahead that
        keeps leader_speed (no leader: gap = inf)."""
        station, stations, steps_per_pose = 0.0, [], round(PLAN_DT / SIM_DT)
        for step in range(1, PLAN_STEPS * steps_per_pose + 1):
            new_speed = max(0.0, speed + idm_acceleration(speed, target, gap, leader_speed) * SIM_DT)
            advance = 0.5 * (speed + new_speed) * SIM_DT
            station, speed, gap = station + advance, new_speed, gap + leader_speed * SIM_DT - advance
            if step % steps_per_pose == 0:
                stations.append(station)
        return np.array(stations)

    def _speed_limit(self, bev: np.ndarray) -> float:
        """The speed limit drawn under the ego (the raster's speed_limit channel); none off the lanes."""
        u, v = int(self.centre[0]), int(self.centre[1])
        code = int(bev[CHANNELS.index("speed_limit"), min(v, bev.shape[1] - 1), u])
        return code / 255.0 * SPEED_LIMIT_SCALE if code else np.inf

    def _route_band(self, route: np.ndarray) -> np.ndarray:
        """Ego-frame points [N, 2] along the middle of the route band, row by row from the ego forward (each
        row's run of route pixels taken nearest the previous point), smoothed; straight on where it ends."""
        res, (u0, v0) = self.bev_config.resolution, self.centre
        points, u = [np.zeros(2)], u0
        for row in range(int(v0) - 1, max(-1, int(v0 - self.bev_config.metres_ahead / res)), -1):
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
        else:  # a moving average of the rows' middles: pixel steps would read as sharp bends
            lateral = np.pad(points[1:, 1], BAND_SMOOTHING // 2, mode="edge")
            points[1:, 1] = np.convolve(lateral, np.ones(BAND_SMOOTHING) / BAND_SMOOTHING, mode="valid")
        direction = points[-1] - points[max(0, len(points) - 5)]
        direction /= max(np.linalg.norm(direction), 1e-6)
        return np.vstack([points, points[-1] + 200.0 * direction])

    def _free_distance(self, path: np.ndarray, occupied: np.ndarray) -> float:
        """Metres along the path to the first occupied pixel within the corridor (past the ego's own box)."""
        res, (u0, v0) = self.bev_config.resolution, self.centre
        half = int(np.ceil(CORRIDOR_M / res))
        stations = np.arange(EGO_FRONT_M, self.bev_config.metres_ahead, res)
        xy, _ = interpolate_polyline(path, stations)
        columns, rows = np.round(u0 - xy[:, 1] / res).astype(int), np.round(v0 - xy[:, 0] / res).astype(int)
        for station, u, v in zip(stations, columns, rows):
            if 0 <= v < occupied.shape[0] and occupied[v, max(0, u - half) : u + half + 1].any():
                return float(station)
        return np.inf

    def _bend_speed(self, path: np.ndarray) -> float:
        """The highest speed from which every bend ahead is reached, braking at COMFORT_DECEL, slowly enough
        to take it at MAX_LAT_ACCEL."""
        stations = polyline_arclength(path)
        # From 3 m on: the first metres join the ego to the band's middle, a shift, not a bend.
        ahead = np.arange(3.0, min(self.bev_config.metres_ahead, stations[-1]), 2.0)
        _, heading = interpolate_polyline(path, ahead)
        curvature = np.abs(np.diff(np.unwrap(heading))) / 2.0
        if not len(curvature):
            return np.inf
        in_bend = MAX_LAT_ACCEL / np.maximum(curvature, 1e-6)  # squared speeds
        return float(np.sqrt(np.min(in_bend + 2.0 * COMFORT_DECEL * ahead[:-1])))


def idm_acceleration(speed: float, target: float, gap: float, leader_speed: float) -> float:
    """IDM's acceleration (Treiber et al. 2000; above the target speed, the improved IDM's free term), with its
    braking capped at COMFORT_DECEL unless stopping behind the leader kinematically needs more: plain IDM
    brakes hard for a slower leader that comes into view inside its desired gap (the constant-acceleration
    heuristic of Kesting et al. 2010 rests on the same observation)."""
    ratio = speed / max(target, 0.1)
    if ratio <= 1.0:
        free = 1.0 - ratio**DELTA
    else:
        free = -(COMFORT_DECEL / MAX_ACCEL) * (1.0 - ratio ** (-MAX_ACCEL * DELTA / COMFORT_DECEL))
    if not np.isfinite(gap):
        return float(np.clip(MAX_ACCEL * free, -MAX_DECEL, MAX_ACCEL))
    closing = speed - leader_speed
    desired = MIN_GAP_M + max(
        0.0, speed * TIME_HEADWAY_S + speed * closing / (2.0 * np.sqrt(MAX_ACCEL * COMFORT_DECEL))
    )
    accel = float(np.clip(MAX_ACCEL * (free - (desired / max(gap, 0.1)) ** 2), -MAX_DECEL, MAX_ACCEL))
    needed = closing**2 / (2.0 * max(gap - MIN_GAP_M, 0.1)) if closing > 0 else 0.0
    return max(accel, -max(COMFORT_DECEL, 1.5 * needed))
