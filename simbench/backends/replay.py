"""A backend that plays a recorded episode back: Worlds from a Trace, no simulator at run time.

The other agents and the signals follow the log step for step, whatever the ego does (log-replay traffic,
nuPlan's non-reactive closed loop). The ego is either driven by the harness's bicycle model, as in every
backend (closed loop), or moved along the log's own ego (open loop: the agent plans from the states the
logged driver went through). Because a Trace holds backend-neutral Worlds, this works for highway-env and
SUMO scenes alike. A log of the scene replayed with the controls that made it reproduces it exactly.
"""

from __future__ import annotations

from simbench.backends import snapshot
from simbench.control import Control, bicycle_step
from simbench.scenario import ScenarioSpec
from simbench.trace import EGO_FIELDS, Trace
from simbench.world import Agents, EgoState, World


class ReplayBackend:
    """Worlds of ``log`` (one scenario and seed); ``ego_on_log`` moves the ego along the log too."""

    def __init__(self, spec: ScenarioSpec, log: Trace, ego_on_log: bool = False) -> None:
        self.spec, self.log, self.ego_on_log = spec, log, ego_on_log
        self.lanes, self.route = log.lanes, log.route

    @property
    def at_end(self) -> bool:
        """Whether the log has no later frame: the episode cannot go on."""
        return self.step_index >= len(self.log) - 1

    def reset(self, seed: int) -> World:
        meta = self.log.meta
        if meta.get("seed") is not None and int(meta["seed"]) != seed:
            raise ValueError(f"the log is of seed {meta['seed']}, not {seed}")
        if meta.get("failure") or len(self.log) < 2:
            raise RuntimeError(f"the log of seed {seed} is no complete episode: {meta.get('failure') or 'too short'}")
        self.step_index = 0
        self.ego = self._logged_ego()
        return self._world()

    def step(self, control: Control) -> World:
        if self.at_end:
            raise RuntimeError(f"stepped past the end of the log ({len(self.log)} frames)")
        self.step_index += 1
        self.ego = self._logged_ego() if self.ego_on_log else bicycle_step(self.ego, control, self.spec.dt)
        return self._world()

    def close(self) -> None:
        """Nothing to release: there is no simulator."""

    def _logged_ego(self) -> EgoState:
        row = self.log.ego[self.step_index]
        return EgoState(**{name: float(value) for name, value in zip(EGO_FIELDS, row)})

    def _world(self) -> World:
        log, k = self.log, self.step_index
        self.t, self.signals = float(log.t[k]), log.signals[k]
        here = log.agent_valid[k]  # a prefix of the slots: Trace.from_worlds fills them in the World's order
        agents = Agents(
            ids=log.agent_ids[k, here],
            xy=log.agent_xy[k, here],
            heading=log.agent_heading[k, here],
            velocity=log.agent_velocity[k, here],
            length=log.agent_length[k, here],
            width=log.agent_width[k, here],
            kind=log.agent_kind[k, here],
        )
        return snapshot(self, agents)
