"""Simulator backends. Each one turns a ScenarioSpec + seed into a stream of World snapshots."""

from __future__ import annotations

from typing import Protocol

from simbench.control import Control
from simbench.scenario import ScenarioSpec
from simbench.world import World

ONE_PER_PROCESS = frozenset({"sumo"})  # libsumo runs a single simulation per process


class Backend(Protocol):
    """A simulator wrapped to produce Worlds. The ego is moved by the harness's bicycle model."""

    def reset(self, seed: int) -> World: ...

    def step(self, control: Control) -> World: ...

    def close(self) -> None: ...


def snapshot(backend, agents) -> World:
    """The World of a backend's current state (both backends keep t, step_index, ego, lanes, route, signals)."""
    return World(
        t=backend.t,
        step=backend.step_index,
        ego=backend.ego,
        agents=agents,
        lanes=backend.lanes,
        route=backend.route,
        signals=backend.signals,
        speed_range=backend.spec.speed_range,
    )


def make_backend(spec: ScenarioSpec) -> Backend:
    """The backend named by the spec; imported lazily so SUMO is only loaded when used."""
    if spec.backend == "highway":
        from simbench.backends.highway import HighwayBackend

        return HighwayBackend(spec)
    if spec.backend == "sumo":
        from simbench.backends.sumo import SumoBackend

        return SumoBackend(spec)
    raise ValueError(f"unknown backend {spec.backend!r}")


def check_spec(spec: ScenarioSpec) -> None:
    """Validate the backend-specific fields of a spec (map, road, traffic); raises UserError naming the file."""
    if spec.backend == "highway":
        from simbench.backends.highway import check_spec as check
    else:
        from simbench.backends.sumo import check_spec as check
    check(spec)
