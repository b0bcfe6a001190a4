"""The agent interface (after NAVSIM's AbstractAgent) and the registry that finds agents by name.

An agent declares which inputs it needs; the runner builds only those and calls
``act`` at the scenario's replanning period.  It returns a :class:`Plan` (8 poses
over 4 s in the ego frame) that the harness's tracker follows, or a direct
:class:`Control` (RL policies).
"""

from __future__ import annotations

import importlib
import inspect
import os
import sys
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import ClassVar

import numpy as np

from simbench.control import Control, Plan
from simbench.errors import UserError
from simbench.modes import CLOSED_LOOP, OPEN_LOOP
from simbench.observe.bev import BevConfig
from simbench.observe.structured import StructuredObservation
from simbench.scenario import ScenarioSpec
from simbench.world import Command, World

INPUTS = frozenset({"world", "structured", "bev", "status"})
ENTRY_POINT_GROUP = "simbench.agents"


@dataclass(frozen=True)
class AgentInput:
    """What an agent sees at a planning step; fields it did not declare are None."""

    t: float
    command: Command
    status: np.ndarray  # [10] ego status, always given (as on a real car)
    world: World | None = None  # privileged: the full snapshot
    history: Sequence[World] | None = None  # privileged: past snapshots at the physics rate, oldest first
    structured: StructuredObservation | None = None
    bev: np.ndarray | None = None  # uint8 [C, H, W]


class Agent(ABC):
    """Base class for every policy simbench can evaluate."""

    name: ClassVar[str] = ""
    inputs: ClassVar[frozenset[str]] = frozenset({"status"})
    # What act() returns: "plan", or "control" for a policy that steers directly (open loop scores plans only).
    action: ClassVar[str] = "plan"
    bev_config: BevConfig = BevConfig()  # the raster the runner draws for an agent with the "bev" input

    def reset(self, scenario: ScenarioSpec, seed: int) -> None:
        """Called before each episode; stateful agents clear their memory here."""

    @abstractmethod
    def act(self, observation: AgentInput) -> Plan | Control:
        """Plan from the observation."""


def registered_agents() -> dict[str, str]:
    """Agent names from installed entry points (group ``simbench.agents``) -> 'module:Class'."""
    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}


def _import(target: str) -> type:
    module_name, _, class_name = target.partition(":")
    if "" not in sys.path and os.getcwd() not in sys.path:
        sys.path.append(os.getcwd())  # `--agent my_agent:MyAgent` finds my_agent.py here, as `python -m` would
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise UserError(f"cannot import module '{module_name}' for agent '{target}': {error}") from None
    cls = getattr(module, class_name, None)
    if cls is None:
        raise UserError(f"module '{module_name}' has no class '{class_name}'")
    return cls


def load_agent_class(name: str) -> type[Agent]:
    """An agent class by registered name, or by an explicit 'module:Class' the user passes."""
    registry = registered_agents()
    if name in registry:
        cls = _import(registry[name])
    elif ":" in name:
        cls = _import(name)
    else:
        raise UserError(f"unknown agent '{name}'. Valid names: {', '.join(sorted(registry))}; or pass 'module:Class'.")
    if not inspect.isclass(cls):
        raise UserError(f"'{name}' is not an agent class but a {type(cls).__name__} (see simbench.agent.Agent)")
    missing = [method for method in ("reset", "act") if not callable(getattr(cls, method, None))]
    if not issubclass(cls, Agent) and missing:
        raise UserError(
            f"'{name}' is not an agent class: it neither subclasses simbench.agent.Agent nor has "
            f"{' and '.join(f'{m}()' for m in missing)}; an agent needs reset(scenario, seed) and act(observation)"
        )
    inputs = set(getattr(cls, "inputs", {"status"}))
    if not inputs <= INPUTS:
        raise UserError(f"agent '{name}' declares unknown inputs {sorted(inputs - INPUTS)}; valid: {sorted(INPUTS)}")
    return cls


def make_agent(name: str) -> Agent:
    return load_agent_class(name)()


def check_agent(name: str, mode: str = CLOSED_LOOP) -> None:
    """Build the agent once before any worker starts, so that a mistake in its own set-up (a weights file
    that is missing, say) stops the command with its message instead of failing every episode; and refuse
    a mode the agent cannot be evaluated in."""
    try:
        agent = make_agent(name)
    except UserError:
        raise
    except Exception as error:  # noqa: BLE001 - a user's agent may raise anything; report it, not a traceback
        raise UserError(f"agent '{name}' could not be set up: {type(error).__name__}: {error}") from None
    if mode == OPEN_LOOP and getattr(agent, "action", "plan") != "plan":
        raise UserError(f"agent '{name}' returns controls, not plans, and open loop scores plans: run it closed loop")
