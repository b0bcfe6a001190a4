"""IDM lane follower with MOBIL lane changes: the classic rule-based traffic model as an ego planner."""

from __future__ import annotations

import numpy as np

from agents.planning import (
    IDMParams,
    LanePath,
    current_lane,
    idm_rollout,
    lane_path,
    lateral_rate,
    neighbour_lanes,
    plan_from_world_poses,
    poses_along,
)
from simbench.agent import Agent, AgentInput
from simbench.control import Plan
from simbench.world import World


def idm_accel(path: LanePath, world: World, params: IDMParams = IDMParams(), free_road: bool = False) -> float:
    """The IDM acceleration the ego would have now on this path; with ``free_road``, as if nothing were ahead.

    The free-road value bounds the other from above, bit for bit: a leader only subtracts its interaction
    term (a square) before a clip, a sum and a maximum, all non-decreasing in it.
    """
    gap, leader_speed = (np.inf, 0.0) if free_road else path.leader(world)
    stations, speeds = idm_rollout(
        path, world.ego.speed, np.array([np.inf]), gap, leader_speed, horizon_s=0.1, params=params
    )
    return float((speeds[0, 0] - world.ego.speed) / 0.1)


class IDMAgent(Agent):
    """Follows its lane at the speed limit with IDM; MOBIL (politeness 0) picks lane changes:
    change when the acceleration gain beats a threshold and the new follower need not brake hard."""

    name = "idm"
    inputs = frozenset({"world", "status"})
    gain_threshold = 0.3  # m/s^2
    safe_decel = 3.0  # m/s^2 the new follower may be made to brake
    params = IDMParams()

    def reset(self, scenario, seed: int) -> None:
        self._target_lane: int | None = None

    def act(self, observation: AgentInput) -> Plan:
        world = observation.world
        lane = current_lane(world)
        path = lane_path(world, lane)
        if self._target_lane not in (None, lane) and abs(path.ego_offset) > 0.3 * path.width:
            path = lane_path(world, self._target_lane)  # finish the lane change under way
        else:
            self._target_lane = lane
            own = idm_accel(path, world, self.params)
            for other in neighbour_lanes(world, lane):
                candidate = lane_path(world, other)
                if self._gains(candidate, world, own) and self._safe(candidate, world):
                    path, self._target_lane = candidate, other
                    break
        gap, leader_speed = path.leader(world)
        stations, _ = idm_rollout(path, world.ego.speed, np.array([np.inf]), gap, leader_speed, params=self.params)
        return Plan(plan_from_world_poses(world, poses_along(path, stations, lateral_rate(world, path))[0]))

    def _gains(self, candidate: LanePath, world: World, own: float) -> bool:
        """MOBIL's incentive: the candidate lane's acceleration beats ours by the threshold. Its leader search
        is skipped where even a free road there would not (the answer is the same: the free road bounds it)."""
        if not idm_accel(candidate, world, self.params, free_road=True) - own > self.gain_threshold:
            return False
        return idm_accel(candidate, world, self.params) - own > self.gain_threshold

    def _safe(self, path: LanePath, world: World) -> bool:
        """MOBIL's safety criterion: the vehicle behind in the target lane can keep its gap."""
        agents = world.agents
        if not len(agents):
            return True
        station, lateral = path.projector.project(agents.xy)  # project_on_polyline, segments cached
        behind = (station < path.ego_station) & (np.abs(lateral) < 0.5 * path.width) & (station > path.ego_station - 80)
        for index in np.nonzero(behind)[0]:
            gap = path.ego_station - station[index] - 0.5 * (world.ego.length + agents.length[index])
            follower_speed = float(agents.speed[index])
            closing = follower_speed - world.ego.speed
            p = self.params
            wanted = p.min_gap + max(
                0.0,
                follower_speed * p.time_headway
                + follower_speed * closing / (2 * np.sqrt(p.max_accel * p.comfort_decel)),
            )
            if gap <= 0 or p.max_accel * (1 - (wanted / gap) ** 2) < -self.safe_decel:
                return False
        return True
