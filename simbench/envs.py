"""Gymnasium environments: one per shipped scenario (``simbench/Merge-v0`` ...), running the harness's loop.

Observation ``structured`` (a Dict of the teacher's tensors), ``bev`` (the student's
uint8 raster), ``bev+status`` (what the student sees: a Dict of the raster, the 10-value ego
status and the command) or ``dict`` (all of it).  Action ``trajectory`` (8 poses x (x, y, heading)
in the ego frame, followed by the tracker) or ``control`` (acceleration, steering,
held for one replanning period).  One env step is one replanning period.
``traffic="replay"`` replaces the simulator's traffic with the reference planner's log of the seed
(simbench.modes); open loop is refused (OPEN_LOOP_REFUSAL says why).

Reward (dense, from the scorer's terms, per step):
    r = NC * DAC * (5 * progress + 5 * ttc_ok + 2 * comfortable) / 12
with progress = metres along the route / (max speed * period), ttc_ok from a
constant-velocity projection at 0.3 / 0.6 / 0.9 s, comfortable = the step's
longitudinal acceleration inside the comfort bounds.  An at-fault collision or
leaving the road ends the episode with reward 0 for that step.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from simbench.backends.replay import ReplayBackend
from simbench.control import PLAN_STEPS, Control, Plan
from simbench.errors import UserError
from simbench.geometry import box_corners
from simbench.modes import CLOSED_LOOP, OPEN_LOOP, REACTIVE, REPLAY, resolve_setting
from simbench.observe.bev import CHANNELS, BevConfig
from simbench.observe.structured import (
    AGENT_FEATURES,
    LANE_FEATURES,
    STATUS_DIM,
    StructuredConfig,
    StructuredObservation,
)
from simbench.runner import ClosedLoop, reference_log, reference_progress
from simbench.scenario import builtin_scenarios, load_scenario
from simbench.scoring.collisions import bearing_from_ego
from simbench.scoring.pdms import (
    COMFORT_BOUNDS,
    TTC_AHEAD_ANGLE,
    TTC_HORIZONS_S,
    TTC_MIN_SPEED,
    WEIGHTS,
    score_trace,
    ttc_overlap,
)
from simbench.world import World

OBSERVATIONS = ("structured", "bev", "bev+status", "dict")
_INPUTS = {  # what the loop builds for each observation mode
    "structured": frozenset({"structured", "status"}),
    "bev": frozenset({"bev", "status"}),
    "bev+status": frozenset({"bev", "status"}),
    "dict": frozenset({"structured", "bev", "status"}),
}
ACTIONS = ("trajectory", "control")
OPEN_LOOP_REFUSAL = (
    "open loop does not fit a Gymnasium env: it moves the ego along the recorded episode whatever the action, "
    "so no action changes the next observation and a policy never meets the states its own actions lead to. "
    "Score a policy's plans in open loop with `simbench run --mode open-loop` (an agent that returns plans); "
    "here, use closed loop with traffic='reactive' or traffic='replay'"
)


def structured_space(config: StructuredConfig = StructuredConfig()) -> spaces.Dict:
    """The 'structured' observation space (also what a learned agent rebuilds its policy from)."""
    big = np.float32(1e4)
    return spaces.Dict(
        {
            "agents": spaces.Box(-big, big, (config.max_agents, config.history, AGENT_FEATURES), np.float32),
            "agent_mask": spaces.MultiBinary(config.max_agents),
            "lanes": spaces.Box(-big, big, (config.max_lanes, config.lane_points, LANE_FEATURES), np.float32),
            "lane_mask": spaces.MultiBinary((config.max_lanes, config.lane_points)),
            "status": spaces.Box(-big, big, (STATUS_DIM,), np.float32),
            "command": spaces.Discrete(3),
        }
    )


def structured_dict(s: StructuredObservation) -> dict[str, Any]:
    """A StructuredObservation as a sample of :func:`structured_space` (the env's and a policy's input)."""
    return {
        "agents": s.agents,
        "agent_mask": s.agent_mask.astype(np.int8),
        "lanes": s.lanes,
        "lane_mask": s.lane_mask.astype(np.int8),
        "status": s.status,
        "command": int(s.command),
    }


class SimbenchEnv(gym.Env):
    """A simbench scenario as a Gymnasium environment."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: str = "merge",
        observation: str = "structured",
        action: str = "trajectory",
        score: bool = True,
        bev: BevConfig = BevConfig(),
        traffic: str = REACTIVE,
        mode: str = CLOSED_LOOP,
    ) -> None:
        """score: put the episode's score (the leaderboard's dict: PDMS and its terms) into the last step's
        info["score"]; EP needs the reference planner's run on the seed, played once per seed and cached.
        bev: the raster's size and resolution (the shipped student's: ``StudentAgent().bev_config``).
        traffic: "reactive" (the simulator's) or "replay" (the reference planner's log of each seed, played
        once per seed and cached: the other agents and signals follow it whatever the ego does).
        mode: "closed-loop" only; open loop is refused (OPEN_LOOP_REFUSAL)."""
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation must be one of {OBSERVATIONS}, got {observation!r}")
        if action not in ACTIONS:
            raise ValueError(f"action must be one of {ACTIONS}, got {action!r}")
        if mode == OPEN_LOOP:
            raise ValueError(OPEN_LOOP_REFUSAL)
        try:
            self.mode, self.traffic = resolve_setting(mode, traffic)
        except UserError as error:
            raise ValueError(str(error)) from None
        self.scenario = load_scenario(scenario)
        self.observation_mode, self.action_mode, self.score = observation, action, score
        self.loop = ClosedLoop(self.scenario, _INPUTS[observation], bev)
        bev_space = spaces.Box(0, 255, (len(CHANNELS), bev.size, bev.size), np.uint8)
        structured = structured_space()
        if observation == "structured":
            self.observation_space = structured
        elif observation == "bev":
            self.observation_space = bev_space
        elif observation == "bev+status":
            self.observation_space = spaces.Dict(
                {"bev": bev_space, "status": structured["status"], "command": structured["command"]}
            )
        else:
            self.observation_space = spaces.Dict({**structured.spaces, "bev": bev_space})
        if action == "trajectory":
            low = np.tile(np.array([-10.0, -30.0, -np.pi], np.float32), (PLAN_STEPS, 1))
            high = np.tile(np.array([120.0, 30.0, np.pi], np.float32), (PLAN_STEPS, 1))
            self.action_space = spaces.Box(low, high, dtype=np.float32)
        else:
            self.action_space = spaces.Box(np.array([-8.0, -0.6], np.float32), np.array([3.0, 0.6], np.float32))
        self._seed = 0

    def _observation(self) -> Any:
        obs = self.loop.observe()
        result: dict[str, Any] = {}
        if obs.structured is not None:
            result = structured_dict(obs.structured)
        if self.observation_mode == "bev":
            return obs.bev
        if self.observation_mode == "bev+status":
            return {"bev": obs.bev, "status": obs.status.astype(np.float32), "command": int(obs.command)}
        if obs.bev is not None:
            result["bev"] = obs.bev
        return result

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31 - 1))
        self._seed = seed
        if self.traffic == REPLAY:
            self.loop.use_replay(ReplayBackend(self.scenario, reference_log(self.scenario, seed)))
        world = self.loop.reset(seed)
        self._station = world.route.station(world.ego.xy)
        return self._observation(), {"seed": seed}

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict]:
        action = np.asarray(action, dtype=np.float64)
        if self.action_mode == "trajectory":
            command: Plan | Control = Plan(action.reshape(PLAN_STEPS, 3))
        else:
            command = Control(float(action[0]), float(action[1]))
        self.loop.apply(command)
        world = self.loop.world
        reward, off_road = self._reward(world)
        if off_road and not self.loop.done:
            self.loop.termination = "off_road"  # the env ends the episode there; so does its trace
        terminated = self.loop.termination in ("at_fault_collision", "route_completed", "failure", "off_road")
        truncated = self.loop.termination in ("time_limit", "log_end")  # replay: the log ran out first
        info: dict[str, Any] = {"termination": self.loop.termination}
        if self.score and (terminated or truncated):
            info["score"] = self._episode_score()
        return self._observation(), reward, bool(terminated), bool(truncated and not terminated), info

    def _episode_score(self) -> dict[str, Any]:
        trace = self.loop.trace({"scenario": self.scenario.name, "seed": self._seed})
        return score_trace(trace, reference_progress(self.scenario, self._seed)).to_dict()

    def close(self) -> None:
        """Release the simulator (SUMO allows one live simulation per process)."""
        self.loop.close()
        super().close()

    def _reward(self, world: World) -> tuple[float, bool]:
        ego = world.ego
        off_road = not world.lanes.on_drivable_area(ego.corners()).all()
        if off_road or self.loop.termination == "at_fault_collision":
            return 0.0, off_road
        station = world.route.station(ego.xy)
        period = self.scenario.replan_every * self.scenario.dt
        progress = float(np.clip((station - self._station) / (world.speed_range[1] * period), 0.0, 1.0))
        self._station = station
        comfortable = COMFORT_BOUNDS["min_lon_accel"] < ego.accel < COMFORT_BOUNDS["max_lon_accel"]
        weighted = WEIGHTS["ep"] * progress + WEIGHTS["ttc"] * self._ttc_ok(world) + WEIGHTS["comfort"] * comfortable
        return float(weighted / sum(WEIGHTS.values())), off_road

    @staticmethod
    def _ttc_ok(world: World) -> float:
        """1 unless the ego, pushed ahead at its speed by the scorer's horizons after 0 s, hits an agent ahead
        moving at constant velocity."""
        ego, agents = world.ego, world.agents
        if not len(agents) or ego.speed < TTC_MIN_SPEED:
            return 1.0
        ahead = bearing_from_ego(ego.xy, ego.heading, agents.xy) < TTC_AHEAD_ANGLE
        for horizon in TTC_HORIZONS_S[1:]:
            xy = agents.xy + agents.velocity * horizon
            theirs = box_corners(xy[:, 0], xy[:, 1], agents.heading, agents.length, agents.width)
            hit = ttc_overlap(ego.x, ego.y, ego.heading, ego.speed * horizon, ego.length, ego.width, theirs)
            if (hit & ahead).any():
                return 0.0
        return 1.0


def env_id(scenario: str) -> str:
    """'sumo-merge' -> 'simbench/SumoMerge-v0'."""
    return "simbench/" + "".join(part.capitalize() for part in scenario.split("-")) + "-v0"


def register_envs() -> list[str]:
    """Register one env per shipped scenario (idempotent); returns their ids."""
    ids = []
    for name in builtin_scenarios():
        identifier = env_id(name)
        if identifier not in gym.registry:
            gym.register(identifier, entry_point="simbench.envs:SimbenchEnv", kwargs={"scenario": name})
        ids.append(identifier)
    return ids


register_envs()
