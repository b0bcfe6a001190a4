"""PDM-Closed (Dauner et al., 2023) on simbench: IDM proposals scored by forward simulation.

Proposals: IDM at several target speeds on the current lane and each neighbour lane, each once with its
braking held to the comfort bound and once with the emergency limit, and the own lane's once more stopping
at the junction ahead (giving way). Each is rolled out for 4 s at 10 Hz against predictions of the other
agents (constant velocity; near a junction, along each lane sequence they may take: agents.prediction)
and scored with the PDMS terms (no collision, drivable area, TTC, progress and, as NAVSIM's PDM-Closed
does, comfort), so hard braking is chosen only when gentler braking would collide. The chosen lane is kept
(hysteresis) unless another lane scores clearly better. The best proposal becomes the plan. It is the
expert that teaches the learned planners and the reference planner whose progress normalises EP.
"""

from __future__ import annotations

import numpy as np

from agents.planning import (
    IDMParams,
    LanePath,
    current_lane,
    idm_rollout,
    junction_entry,
    lane_path,
    lateral_rate,
    neighbour_lanes,
    plan_from_world_poses,
    poses_along,
)
from agents.prediction import junction_hypotheses
from simbench.agent import Agent, AgentInput
from simbench.control import Plan
from simbench.geometry import box_corners, boxes_overlap, project_on_polyline
from simbench.scoring.collisions import REAR_ANGLE, bearing_from_ego
from simbench.scoring.pdms import COMFORT_BOUNDS, TTC_AHEAD_ANGLE, combine, ttc_overlap
from simbench.world import World

SPEED_FRACTIONS = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
SIM_DT = 0.1
TTC_HORIZONS = (3, 6, 9)  # steps of 0.1 s
LANE_CHANGE_PENALTY = 0.02
KEEP_TARGET_BONUS = 0.03
SWITCH_MARGIN = 0.1  # another lane must beat the chosen lane's best proposal by this much to take over
AGENT_RANGE = 100.0
COMFORT_BRAKING = IDMParams(max_decel=3.5)  # inside the -4.05 m/s^2 comfort bound, with room for the tracker
EMERGENCY_BRAKING = IDMParams()


class PDMClosedAgent(Agent):
    name = "pdm-closed"
    inputs = frozenset({"world", "status"})

    def reset(self, scenario, seed: int) -> None:
        self._target_lane: int | None = None

    def act(self, observation: AgentInput) -> Plan:
        world = observation.world
        lane = current_lane(world)
        lanes = [lane] + neighbour_lanes(world, lane)
        paths = [lane_path(world, candidate) for candidate in lanes]
        max_speed = min(world.speed_range[1], float(world.lanes.speed_limits[lane]))
        targets = SPEED_FRACTIONS * max_speed
        leaders = [path.leader(world, yield_to_merging=True) for path in paths]
        lane_of_path = list(range(len(lanes)))  # index into lanes
        # Giving way: the own lane's proposals once more, stopping at the junction ahead as at a red light.
        # They make less progress, so they win only where going on would meet someone.
        give_way = junction_entry(world, lane, paths[0]) - paths[0].ego_station - 0.5 * world.ego.length
        if give_way < leaders[0][0]:
            paths, leaders, lane_of_path = paths + [paths[0]], leaders + [(give_way, 0.0)], lane_of_path + [0]
        candidates, known_road, owners = [], [], []
        for path, (gap, leader_speed), index in zip(paths, leaders, lane_of_path):
            for braking in (COMFORT_BRAKING, EMERGENCY_BRAKING):
                stations, _ = idm_rollout(path, world.ego.speed, targets, gap, leader_speed, SIM_DT, params=braking)
                candidates.append(poses_along(path, stations, lateral_rate(world, path), SIM_DT))
                known_road.append(stations < path.stations[-1] - 1.0)  # past the map's end the road is unknown
                owners.extend([index] * len(targets))
        poses = np.concatenate(candidates)  # [K, T, 3]
        owners = np.array(owners)
        scores = self._score(world, poses, np.concatenate(known_road), owners, paths)
        bonus = np.where(owners == 0, 0.0, -LANE_CHANGE_PENALTY)
        on_target = np.array([lanes[o] for o in owners]) == self._target_lane
        bonus += np.where(on_target, KEEP_TARGET_BONUS, 0.0)
        total = scores + bonus
        best = int(np.argmax(total))
        if on_target.any() and not on_target[best] and total[best] < total[on_target].max() + SWITCH_MARGIN:
            best = int(np.flatnonzero(on_target)[np.argmax(total[on_target])])  # no flip without a clear cause
        self._target_lane = lanes[owners[best]]
        modes = np.stack([plan_from_world_poses(world, p, SIM_DT) for p in poses])
        return Plan(modes[best], modes=modes, mode_scores=scores)

    def _score(
        self, world: World, poses: np.ndarray, known_road: np.ndarray, owners: np.ndarray, paths: list[LanePath]
    ) -> np.ndarray:
        """PDMS of each proposal on the predicted future, plus a small preference for safer time margins."""
        ego = world.ego
        k, n_steps, _ = poses.shape
        ego_corners = box_corners(poses[..., 0], poses[..., 1], poses[..., 2], ego.length, ego.width)  # [K,T,4,2]
        agents = world.agents
        nc = np.ones(k)
        ttc = np.ones(k)
        first_hit = np.full(k, n_steps, dtype=float)
        if len(agents):
            near = np.linalg.norm(agents.xy - ego.xy, axis=-1) < AGENT_RANGE
            t = (np.arange(n_steps) + 1) * SIM_DT
            xy = agents.xy[near][:, None] + agents.velocity[near][:, None] * t[None, :, None]  # [N, T, 2]
            heading = np.broadcast_to(agents.heading[near][:, None], xy.shape[:2])
            # Near a junction, an agent is predicted along every lane sequence it may take instead (a row each).
            turns = junction_hypotheses(world, np.flatnonzero(near), t)
            straight_on = np.setdiff1d(np.arange(int(near.sum())), turns.owner)
            rows = np.concatenate([straight_on, turns.owner])
            xy = np.concatenate([xy[straight_on], turns.xy])
            heading = np.concatenate([heading[straight_on], turns.heading])
            corners = box_corners(
                xy[..., 0], xy[..., 1], heading, agents.length[near][rows, None], agents.width[near][rows, None]
            )  # [R, T, 4, 2], one row per prediction
            bearing = bearing_from_ego(ego.xy, ego.heading, agents.xy[near])
            # A car closing in from behind in our own lane is its problem, not ours, while we keep the lane.
            behind_same_lane = ((bearing > REAR_ANGLE) & self._in_lane(paths[0], agents.xy[near]))[rows]
            overlap = boxes_overlap(ego_corners[:, :, None], corners.transpose(1, 0, 2, 3)[None])  # [K, T, R]
            counts = overlap & ~(behind_same_lane[None, None] & (owners == 0)[:, None, None])
            collided = counts.any(axis=2)
            nc = np.where(collided.any(axis=1), 0.0, 1.0)
            first_hit = np.where(collided.any(axis=1), collided.argmax(axis=1), n_steps).astype(float)
            ttc = self._ttc(poses, ego, corners, xy, owners)
        on_road = world.lanes.on_drivable_area(ego_corners[:, 4::5].reshape(-1, 2)).reshape(k, -1, 4).all(-1)
        dac = np.where((on_road | ~known_road[:, 4::5]).all(axis=1), 1.0, 0.0)
        # Progress along the route, as EP measures it: a path that leaves the route (a neighbour lane going
        # straight where the route turns) earns what it makes along the route, not its own length.
        end_station, _ = project_on_polyline(poses[:, -1, :2], world.route.centerline)
        progress = np.maximum(end_station - world.route.station(ego.xy), 0.0)
        feasible = (nc * dac) > 0
        best_progress = progress[feasible].max() if feasible.any() else progress.max()
        ep = np.where(best_progress < 1.0, 1.0, np.clip(progress / max(best_progress, 1e-6), 0.0, 1.0))
        comfortable = self._comfortable(poses, ego.speed)
        score = np.array([combine(nc[i], dac[i], ttc[i], ep[i], comfortable[i]) for i in range(k)])
        return score + 1e-3 * first_hit / n_steps

    @staticmethod
    def _comfortable(poses: np.ndarray, speed0: float) -> np.ndarray:
        """[K]: 1 where a proposal's longitudinal and lateral acceleration stay inside the comfort bounds."""
        speed = np.linalg.norm(np.gradient(poses[..., :2], SIM_DT, axis=1), axis=-1)
        speed = np.concatenate([np.full((len(poses), 1), speed0), speed], axis=1)
        lon = np.diff(speed, axis=1) / SIM_DT
        yaw_rate = np.gradient(np.unwrap(poses[..., 2], axis=1), SIM_DT, axis=1)
        lat = speed[:, 1:] * yaw_rate
        b = COMFORT_BOUNDS
        ok = (lon > b["min_lon_accel"]) & (lon < b["max_lon_accel"]) & (np.abs(lat) < b["max_abs_lat_accel"])
        return ok.all(axis=1).astype(float)

    @staticmethod
    def _in_lane(path: LanePath, xy: np.ndarray) -> np.ndarray:
        _, lateral = project_on_polyline(xy, path.points)
        return np.abs(lateral) < 0.5 * path.width

    @staticmethod
    def _ttc(poses: np.ndarray, ego, agent_corners: np.ndarray, agent_xy: np.ndarray, owners: np.ndarray) -> np.ndarray:
        """TTC on the rollout: each pose pushed ahead at its own speed must not hit an agent in front."""
        k, n_steps, _ = poses.shape
        speed = np.linalg.norm(np.gradient(poses[..., :2], SIM_DT, axis=1), axis=-1)
        violated = np.zeros(k, dtype=bool)
        steps = np.arange(0, n_steps - max(TTC_HORIZONS), 2)
        for horizon in TTC_HORIZONS:
            travel = speed[:, steps] * horizon * SIM_DT
            x, y, h = poses[:, steps, 0], poses[:, steps, 1], poses[:, steps, 2]
            later = agent_corners[:, steps + horizon].transpose(1, 0, 2, 3)[None]  # [1, S, N, 4, 2]
            hit = ttc_overlap(x, y, h, travel, ego.length, ego.width, later)  # [K, S, N]
            later_xy = agent_xy[:, steps + horizon].transpose(1, 0, 2)[None]  # [1, S, N, 2]
            bearing = bearing_from_ego(poses[:, steps, None, :2], h[..., None], later_xy)
            violated |= (hit & (bearing < TTC_AHEAD_ANGLE)).any(axis=(1, 2))
        return np.where(violated, 0.0, 1.0)
