"""Misbehaving agents used by the runner tests (loaded through 'module:Class' like a user's own)."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import numpy as np

from agents.planning import straight_plan
from simbench.agent import Agent, AgentInput
from simbench.control import Control, Plan
from simbench.observe.bev import CHANNELS
from simbench.observe.structured import STATUS_SPEED


class RaisingAgent(Agent):
    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        raise RuntimeError("boom")


class BrokenSetupAgent(Agent):
    inputs = frozenset({"status"})

    def __init__(self) -> None:
        raise RuntimeError("no weights here")

    def act(self, observation: AgentInput) -> Plan:
        raise AssertionError("never built")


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
        assert observation.bev.shape == (len(CHANNELS), 128, 128) and observation.bev.dtype == np.uint8
        assert observation.structured.agents.shape == (32, 4, 9)
        return _straight(observation)


class ActOnlyAgent:
    """Neither an Agent subclass nor a full agent: it has no reset()."""

    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        return _straight(observation)


class InfAgent(Agent):
    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        return Plan(np.full((8, 3), np.inf))


class NaNControlAgent(Agent):
    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Control:
        return Control(accel=float("nan"), steer=0.0)


class InfControlAgent(Agent):
    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Control:
        return Control(accel=0.0, steer=float("inf"))


def _straight(observation: AgentInput) -> Plan:
    return straight_plan(float(observation.status[STATUS_SPEED]))


class HangingAgent(Agent):
    """act() never returns (in Python code: the in-worker SIGALRM timeout interrupts it)."""

    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        while True:
            try:
                time.sleep(1.0)
            except Exception:  # noqa: BLE001 - a careless agent; the timeout must still get through
                pass


class StuckInCAgent(Agent):
    """act() hangs where no signal reaches it (SIGALRM blocked, as in a long C call): only a kill helps."""

    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGALRM})
        while True:
            time.sleep(1.0)


class SlowAgent(Agent):
    """Drives straight, 0.15 s per plan (for interrupting a run part-way)."""

    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        time.sleep(0.15)
        return _straight(observation)


class SelfKillingAgent(Agent):
    """Its worker process dies (SIGKILL) on the first act()."""

    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        os.kill(os.getpid(), signal.SIGKILL)
        raise AssertionError("unreachable")


class KilledOnceAgent(Agent):
    """SIGKILLs its worker on the first attempt of each seed (marker files under $SIMBENCH_TEST_MARKERS),
    then drives straight: a retried episode must give the same record as an undisturbed one."""

    inputs = frozenset({"status"})

    def reset(self, scenario, seed: int) -> None:
        self.marker = Path(os.environ["SIMBENCH_TEST_MARKERS"]) / f"seed{seed}"

    def act(self, observation: AgentInput) -> Plan:
        if not self.marker.exists():
            self.marker.touch()
            os.kill(os.getpid(), signal.SIGKILL)
        return _straight(observation)


class CrashesOnSeedZeroAgent(Agent):
    """SIGKILLs its worker in every attempt of seed 0, so that episode fails for good; drives straight on others."""

    inputs = frozenset({"status"})

    def reset(self, scenario, seed: int) -> None:
        self.seed = seed

    def act(self, observation: AgentInput) -> Plan:
        if self.seed == 0:
            os.kill(os.getpid(), signal.SIGKILL)
        return _straight(observation)


class StraightAgent(Agent):
    inputs = frozenset({"status"})

    def act(self, observation: AgentInput) -> Plan:
        return _straight(observation)
