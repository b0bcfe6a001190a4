"""Constant-velocity baseline: keep the current speed and heading for the whole horizon."""

from __future__ import annotations

from agents.planning import straight_plan
from simbench.agent import Agent, AgentInput
from simbench.control import Plan
from simbench.observe.structured import STATUS_SPEED


class ConstantVelocityAgent(Agent):
    name = "constant-velocity"
    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        return straight_plan(float(observation.status[STATUS_SPEED]))
