"""Misbehaving agents used by the runner tests (loaded through 'module:Class' like a user's own)."""

from __future__ import annotations

import numpy as np

from simbench.agent import Agent, AgentInput
from simbench.control import Plan


class RaisingAgent(Agent):
    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        raise RuntimeError("boom")


class NaNAgent(Agent):
    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        return Plan(np.full((8, 3), np.nan))


class WrongShapeAgent(Agent):
    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        return Plan(np.zeros((5, 2)))


class DuckTypedAgent:
    """Implements only the documented interface (inputs + act), without subclassing Agent."""

    inputs = frozenset({"bev", "structured", "status"})

    def reset(self, scenario, seed: int) -> None:
        self.seen_bev_shape = None

    def act(self, observation: AgentInput) -> Plan:
        assert observation.world is None, "undeclared privileged input leaked"
        assert observation.bev.shape == (9, 128, 128) and observation.bev.dtype == np.uint8
        assert observation.structured.agents.shape == (32, 4, 9)
        speed = float(observation.status[6])
        t = (np.arange(8) + 1) * 0.5
        return Plan(np.stack([speed * t, np.zeros(8), np.zeros(8)], -1))
