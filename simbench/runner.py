"""Closed-loop episodes and the executors that run many of them.

A job is (agent, scenario, seed).  ``run_episode`` plays one in this process and
returns its result record (the scores plus bookkeeping); executors stream records
as episodes finish so the caller can append them to a JSONL file at once.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import traceback
from collections import deque
from collections.abc import Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from simbench import __version__
from simbench.agent import Agent, AgentInput, make_agent
from simbench.backends import Backend, make_backend
from simbench.control import Control, Plan, Tracker
from simbench.observe import BevRenderer, StructuredObserver, ego_status
from simbench.scenario import ScenarioSpec, load_scenario
from simbench.scoring import classify_collisions, score_trace
from simbench.trace import EGO_FIELDS, Trace
from simbench.world import World

REFERENCE_AGENT = "pdm-closed"
HISTORY_FRAMES = 32  # physics steps of World history kept for observations (3.1 s at 10 Hz)
ROUTE_END_MARGIN = 10.0  # metres before the end of the route at which the episode is complete


@dataclass(frozen=True)
class Job:
    agent: str
    scenario: str  # a shipped scenario name or a YAML path
    seed: int


def cache_dir() -> Path:
    return Path(os.environ.get("SIMBENCH_CACHE", Path.home() / ".cache" / "simbench"))


class InvalidAction(Exception):
    """The agent returned something the harness cannot execute."""


# One backend per scenario per worker process: highway-env scenes are slow to build and
# libsumo allows a single simulation per process.
_BACKENDS: dict[str, Backend] = {}


def _backend(spec: ScenarioSpec) -> Backend:
    key = json.dumps(spec.to_dict(), sort_keys=True)
    if key not in _BACKENDS:
        for other in list(_BACKENDS):  # keep one live simulation per process
            _BACKENDS.pop(other).close()
        _BACKENDS[key] = make_backend(spec)
    return _BACKENDS[key]


def _drop_backend(spec: ScenarioSpec) -> None:
    backend = _BACKENDS.pop(json.dumps(spec.to_dict(), sort_keys=True), None)
    if backend is not None:
        try:
            backend.close()
        except Exception:  # noqa: BLE001 - the simulator is already broken; a fresh one replaces it
            pass


def _validated(action: Any) -> Plan | Control:
    if isinstance(action, Plan):
        try:
            action.validate()
        except ValueError as error:
            raise InvalidAction(str(error)) from None
        return action
    if isinstance(action, Control):
        if not (np.isfinite(action.accel) and np.isfinite(action.steer)):
            raise InvalidAction("control contains NaN or inf")
        return action
    raise InvalidAction(f"act() must return a Plan or a Control, got {type(action).__name__}")


class EpisodeRunner:
    """Plays one agent on one scenario: observe -> act -> track -> step, recording a Trace."""

    def __init__(self, agent: Agent, spec: ScenarioSpec) -> None:
        self.agent = agent
        self.spec = spec
        inputs = agent.inputs
        self.structured = StructuredObserver() if "structured" in inputs else None
        self.bev = BevRenderer() if "bev" in inputs else None

    def observe(self, history: deque[World]) -> AgentInput:
        world = history[-1]
        inputs = self.agent.inputs
        frames = list(history)
        return AgentInput(
            t=world.t,
            command=world.route.command,
            status=ego_status(world),
            world=world if "world" in inputs else None,
            history=frames if "world" in inputs else None,
            structured=self.structured(frames, self.spec.physics_hz) if self.structured else None,
            bev=self.bev(frames, self.spec.physics_hz) if self.bev else None,
        )

    def run(self, seed: int, meta: dict[str, Any]) -> Trace:
        spec = self.spec
        backend = _backend(spec)
        self.agent.reset(spec, seed)
        tracker = Tracker(spec.dt)
        try:
            world = backend.reset(seed)
        except Exception as error:
            _drop_backend(spec)
            raise SimulatorError(f"{type(error).__name__}: {error}") from error
        history: deque[World] = deque([world], maxlen=HISTORY_FRAMES)
        worlds, plans = [world], []
        control, termination, failure = Control(0.0, 0.0), "time_limit", None
        route_length = float(world.route.arclength[-1])
        for step in range(spec.n_steps):
            if step % spec.replan_every == 0:
                started = time.perf_counter()
                try:
                    action = _validated(self.agent.act(self.observe(history)))
                except InvalidAction as error:
                    failure, termination = f"invalid_action: {error}", "failure"
                    break
                except Exception as error:  # noqa: BLE001 - a broken agent fails its episode only
                    failure, termination = f"agent_error: {type(error).__name__}: {error}", "failure"
                    meta["traceback"] = traceback.format_exc(limit=5)
                    break
                latency = 1000.0 * (time.perf_counter() - started)
                if isinstance(action, Plan):
                    tracker.set_plan(action, world.ego, world.t)
                    plans.append((step, action, latency))
                else:
                    control = action
            if plans and plans[-1][0] <= step and isinstance(action, Plan):
                control = tracker.control(world.ego, world.t)
            try:
                world = backend.step(control)
            except Exception as error:
                _drop_backend(spec)
                failure, termination = f"simulator_error: {type(error).__name__}: {error}", "failure"
                break
            history.append(world)
            worlds.append(world)
            if _at_fault_collision(world):
                termination = "at_fault_collision"
                break
            if world.route.station(world.ego.xy) >= route_length - ROUTE_END_MARGIN:
                termination = "route_completed"
                break
        meta = dict(meta, termination=termination, failure=failure, dt=spec.dt)
        return Trace.from_worlds(worlds, plans, meta)


class SimulatorError(Exception):
    pass


def _at_fault_collision(world: World) -> bool:
    """An at-fault vehicle collision ends the episode (DESIGN: scoring)."""
    agents = world.agents
    if not len(agents):
        return False
    ego = np.array([getattr(world.ego, f) for f in EGO_FIELDS])
    collisions = classify_collisions(
        world.step, ego, agents.ids, agents.xy, agents.heading, agents.speed, agents.length, agents.width,
        agents.kind, world.lanes,
    )
    return any(c.at_fault and not c.static_object for c in collisions)


def _reference_key(spec: ScenarioSpec, seed: int) -> Path:
    digest = hashlib.sha256(json.dumps([spec.to_dict(), __version__], sort_keys=True).encode()).hexdigest()[:16]
    return cache_dir() / "reference" / f"{spec.name}-{digest}" / f"{seed}.json"


def reference_progress(spec: ScenarioSpec, seed: int) -> float:
    """Progress (m) of the reference planner on this scenario and seed, computed once and cached on disk."""
    path = _reference_key(spec, seed)
    if path.exists():
        return float(json.loads(path.read_text())["progress_m"])
    trace = EpisodeRunner(make_agent(REFERENCE_AGENT), spec).run(seed, {"agent": REFERENCE_AGENT})
    progress = score_trace(trace, None).progress_m
    _store_reference(path, progress)
    return progress


def _store_reference(path: Path, progress: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps({"progress_m": progress}))
    tmp.replace(path)


def run_episode(job: Job, save_traces: str | None = None) -> dict[str, Any]:
    """Play and score one job; never raises for agent or simulator faults (they fail the episode)."""
    started = time.perf_counter()
    spec = load_scenario(job.scenario)
    meta = {"agent": job.agent, "scenario": spec.name, "seed": job.seed, "simbench_version": __version__}
    try:
        agent = make_agent(job.agent)
        trace = EpisodeRunner(agent, spec).run(job.seed, meta)
    except SimulatorError as error:
        trace = None
        failure = f"simulator_error: {error}"
    except Exception as error:  # noqa: BLE001 - e.g. an agent whose constructor raises
        trace = None
        failure = f"agent_error: {type(error).__name__}: {error}"
    if trace is None:
        record = dict(meta, termination="failure", steps=0)
        from simbench.scoring import EpisodeScore

        record.update(EpisodeScore(failure=failure).to_dict())
        record["wall_s"] = time.perf_counter() - started
        return record
    if job.agent == REFERENCE_AGENT and not trace.meta.get("failure"):
        progress = score_trace(trace, None).progress_m
        _store_reference(_reference_key(spec, job.seed), progress)
        reference = progress
    else:
        reference = reference_progress(spec, job.seed)
    score = score_trace(trace, reference)
    if save_traces:
        trace.save(Path(save_traces) / job.agent.replace(":", "_") / spec.name / f"seed{job.seed}.npz")
    record = dict(meta, termination=trace.meta["termination"], steps=len(trace) - 1)
    record.update(score.to_dict())
    record["wall_s"] = time.perf_counter() - started
    return record


def iter_results(jobs: Iterable[Job], workers: int = 1, executor: str = "process",
                 save_traces: str | None = None) -> Iterator[dict[str, Any]]:
    """Run jobs, yielding each result record as soon as its episode finishes (completion order)."""
    jobs = list(jobs)
    if executor == "serial" or workers <= 1:
        for job in jobs:
            yield run_episode(job, save_traces)
        return
    if executor != "process":
        raise ValueError(f"unknown executor {executor!r}")
    # spawn, not fork: each worker gets a clean interpreter (libsumo, highway-env class state).
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(run_episode, job, save_traces) for job in jobs]
        for future in as_completed(futures):
            yield future.result()


def job_key(record: dict[str, Any]) -> tuple[str, str, int]:
    return (record["agent"], record["scenario"], int(record["seed"]))



