"""Closed-loop episodes.

A job is (agent, scenario, seed).  ``run_episode`` plays one in this process and
returns its result record (the scores plus bookkeeping).  The executors that run
many of them (serial, a supervised process pool, Ray) live in :mod:`simbench.executors`.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import signal
import threading
import time
import traceback
import weakref
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from simbench import __version__
from simbench.agent import Agent, AgentInput, make_agent
from simbench.backends import ONE_PER_PROCESS, Backend, make_backend
from simbench.backends.replay import ReplayBackend
from simbench.control import Control, Plan, Tracker
from simbench.errors import UserError
from simbench.modes import CLOSED_LOOP, DEFAULT_SETTING, OPEN_LOOP, REACTIVE, REPLAY, resolve_setting, setting_of
from simbench.observe import BevConfig, BevRenderer, StructuredObserver, ego_status
from simbench.scenario import ScenarioSpec, load_scenario
from simbench.scoring import classify_collisions, score_trace
from simbench.scoring.open_loop import expert_plans, plan_score_table, score_open_loop, score_plans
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
    mode: str = CLOSED_LOOP  # simbench.modes: closed-loop | open-loop
    traffic: str = REACTIVE  # reactive | replay (the reference planner's log of this scenario and seed)

    def __post_init__(self) -> None:
        resolve_setting(self.mode, self.traffic)  # a setting that does not exist is the caller's mistake


def cache_dir() -> Path:
    return Path(os.environ.get("SIMBENCH_CACHE", Path.home() / ".cache" / "simbench"))


class InvalidAction(Exception):
    """The agent returned something the harness cannot execute."""


# Loops mid-episode on a backend that allows one live simulation per process (libsumo): a second is refused.
_EXCLUSIVE_LOOPS: weakref.WeakSet[ClosedLoop] = weakref.WeakSet()


def _claim_simulator(loop: ClosedLoop) -> None:
    if loop.spec.backend not in ONE_PER_PROCESS:
        return
    for other in list(_EXCLUSIVE_LOOPS):
        if other is not loop and other.backend is not None and not other.done:
            raise UserError(
                f"{loop.spec.name}: a {loop.spec.backend} simulation ({other.spec.name}) is already live in this "
                f"process, and {loop.spec.backend} runs one per process: close the other env first, or give each "
                "env its own process (stable_baselines3's SubprocVecEnv, or gymnasium's AsyncVectorEnv)"
            )
    _EXCLUSIVE_LOOPS.add(loop)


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


class SimulatorError(Exception):
    """The simulator failed (its episode fails; the worker starts a fresh simulation)."""


DEFAULT_PLAN_TIMEOUT = 10.0  # seconds one act() may take before its episode fails


class PlanTimeout(BaseException):
    """act() ran past the plan deadline. A BaseException so an agent's own ``except Exception`` cannot eat it."""


class PlanClock:
    """Deadline of one act() call.

    Soft: SIGALRM raises :class:`PlanTimeout` inside act() (main thread only; Python code only).
    Hard: ``on_deadline(deadline_or_0)`` publishes the absolute deadline (time.time()) so a supervising
    parent can kill this process when act() is stuck where a signal cannot reach it (C code).
    """

    def __init__(self, timeout: float | None, on_deadline: Callable[[float], None] | None = None) -> None:
        self.timeout = timeout if timeout and timeout > 0 else None
        self.on_deadline = on_deadline
        self._use_signal = self.timeout is not None and threading.current_thread() is threading.main_thread()

    @staticmethod
    def _raise(signum: int, frame: Any) -> None:
        raise PlanTimeout

    def __enter__(self) -> PlanClock:
        if self.timeout is None:
            return self
        if self.on_deadline is not None:
            self.on_deadline(time.time() + self.timeout)
        if self._use_signal:
            self._previous = signal.signal(signal.SIGALRM, self._raise)
            signal.setitimer(signal.ITIMER_REAL, self.timeout)
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.timeout is None:
            return
        if self._use_signal:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, self._previous)
        if self.on_deadline is not None:
            self.on_deadline(0.0)


def timeout_reason(timeout: float, killed: bool = False) -> str:
    how = "; the worker was killed and replaced" if killed else ""
    return f"timeout: act() took longer than the plan timeout of {timeout:g} s{how}"


class ClosedLoop:
    """The closed loop of one episode, one planning period at a time: observe -> act -> track -> step.

    Used by :class:`EpisodeRunner` with an agent and by the Gymnasium env with a policy's actions,
    so both run the same loop and record the same Trace. With ``replay`` the Worlds come from a recorded
    episode instead of the scenario's simulator (log-replay traffic, or open loop when the replay also moves
    the ego): the episode then also ends where the log does.
    """

    def __init__(
        self,
        spec: ScenarioSpec,
        inputs: frozenset[str],
        bev_config: BevConfig = BevConfig(),
        replay: ReplayBackend | None = None,
    ) -> None:
        self.spec = spec
        self.inputs = inputs  # may change between episodes (the runner's worker reuses one loop for every agent)
        self.structured, self.bev = StructuredObserver(), BevRenderer(bev_config)
        self.replay = replay
        self.backend: Backend | None = replay  # built at the first reset, rebuilt after a simulator fault
        # Data collection injects noise into the executed control to record recoveries (None: clean).
        self.control_noise: Callable[[Control], Control] | None = None

    def use_replay(self, replay: ReplayBackend) -> None:
        """Take the next episode's Worlds from ``replay``: a log is one seed's, so a loop that plays several
        seeds (the Gymnasium env) swaps it before each reset. A simulator the loop held is released."""
        if self.replay is None:
            self.close()
        self.replay = self.backend = replay

    def reset(self, seed: int) -> World:
        if self.replay is None:  # a replay holds no simulator
            _claim_simulator(self)
        if self.backend is None:
            self.backend = self.replay or make_backend(self.spec)
        self.tracker = Tracker(self.spec.dt)
        try:
            world = self.backend.reset(seed)
        except Exception as error:
            self.close()
            raise SimulatorError(f"{type(error).__name__}: {error}") from error
        self.history: deque[World] = deque([world], maxlen=HISTORY_FRAMES)
        self.worlds, self.plans = [world], []
        self.termination: str | None = None
        self.failure: str | None = None
        self.route_length = float(world.route.arclength[-1])
        self.contacts: set[int] = set()  # agents that have touched the ego: each is judged at first contact
        return world

    @property
    def world(self) -> World:
        return self.history[-1]

    @property
    def done(self) -> bool:
        return self.termination is not None

    def observe(self) -> AgentInput:
        world, inputs, frames = self.world, self.inputs, list(self.history)
        return AgentInput(
            t=world.t,
            command=world.route.command,
            status=ego_status(world),
            world=world if "world" in inputs else None,
            history=frames if "world" in inputs else None,
            structured=self.structured(frames, self.spec.physics_hz) if "structured" in inputs else None,
            bev=self.bev(frames, self.spec.physics_hz) if "bev" in inputs else None,
        )

    def fail(self, reason: str) -> None:
        self.failure, self.termination = reason, "failure"

    def close(self) -> None:
        """Release the simulator (a later reset builds a new one)."""
        backend, self.backend = self.backend, None
        if backend is not None:
            try:
                backend.close()
            except Exception:  # noqa: BLE001 - a broken simulator is dropped all the same
                pass

    def apply(self, action: Plan | Control, latency_ms: float = 0.0) -> None:
        """Execute an action for one replanning period (or until the episode ends)."""
        action = _validated(action)
        if isinstance(action, Control) and self.replay is not None and self.replay.ego_on_log:
            raise InvalidAction("open loop scores plans, and act() returned a Control")
        if isinstance(action, Plan):
            self.tracker.set_plan(action, self.world.ego, self.world.t)
            self.plans.append((len(self.worlds) - 1, action, latency_ms))
        for _ in range(self.spec.replan_every):
            world = self.world
            control = self.tracker.control(world.ego, world.t) if isinstance(action, Plan) else action
            if self.control_noise is not None:
                control = self.control_noise(control)
            try:
                world = self.backend.step(control)
            except Exception as error:  # noqa: BLE001 - any simulator fault fails only this episode
                self.close()
                self.fail(f"simulator_error: {type(error).__name__}: {error}")
                return
            self.history.append(world)
            self.worlds.append(world)
            if self._first_contact_at_fault(world):
                self.termination = "at_fault_collision"
            elif world.route.station(world.ego.xy) >= self.route_length - ROUTE_END_MARGIN:
                self.termination = "route_completed"
            elif len(self.worlds) > self.spec.n_steps:
                self.termination = "time_limit"
            elif self.replay is not None and self.replay.at_end:
                self.termination = "log_end"
            if self.done:
                return

    def _first_contact_at_fault(self, world: World) -> bool:
        """Whether an agent touches the ego for the first time, at the ego's fault, with a vehicle: the rule
        NC applies (nuPlan's: each agent judged at its first contact), so the episode ends where NC says 0."""
        agents = world.agents
        if not len(agents):
            return False
        # Boxes can only overlap when their centres are closer than the sum of their half-diagonals: most
        # steps touch nobody, and this test is ~20x cheaper than classifying (which then sees every agent).
        # Classifying an agent that touches nobody finds nothing, so the test may err only that way: its
        # margin (2e-6 m) covers any rounding difference between math.hypot and numpy's.
        ego = world.ego
        ego_x, ego_y, ego_reach = ego.x, ego.y, 0.5 * math.hypot(ego.length, ego.width) + 2e-6
        hypot = math.hypot
        for x, y, length, width in zip(
            agents.xy[:, 0].tolist(), agents.xy[:, 1].tolist(), agents.length.tolist(), agents.width.tolist()
        ):
            if not hypot(x - ego_x, y - ego_y) > ego_reach + 0.5 * hypot(length, width):  # (NaN is never ruled out)
                break
        else:
            return False
        ego = np.array([getattr(world.ego, f) for f in EGO_FIELDS])
        collisions = classify_collisions(
            world.step,
            ego,
            agents.ids,
            agents.xy,
            agents.heading,
            agents.speed,
            agents.length,
            agents.width,
            agents.kind,
            world.lanes,
        )
        new = [c for c in collisions if c.agent_id not in self.contacts]
        self.contacts.update(c.agent_id for c in new)
        return any(c.at_fault and not c.static_object for c in new)

    def trace(self, meta: dict[str, Any]) -> Trace:
        meta = dict(meta, termination=self.termination, failure=self.failure, dt=self.spec.dt)
        return Trace.from_worlds(self.worlds, self.plans, meta)


_WORKER_LOOP: ClosedLoop | None = None


def worker_loop(spec: ScenarioSpec, inputs: frozenset[str], bev_config: BevConfig = BevConfig()) -> ClosedLoop:
    """The runner's one loop per process, reused across its episodes: highway-env scenes are slow to build.
    A different scenario closes the previous simulation first; a different raster gets its own renderer."""
    global _WORKER_LOOP
    if _WORKER_LOOP is None or _WORKER_LOOP.spec.to_dict() != spec.to_dict():
        if _WORKER_LOOP is not None:
            _WORKER_LOOP.close()
        _WORKER_LOOP = ClosedLoop(spec, inputs, bev_config)
    if _WORKER_LOOP.bev.config != bev_config:
        _WORKER_LOOP.bev = BevRenderer(bev_config)
    _WORKER_LOOP.inputs, _WORKER_LOOP.control_noise = inputs, None
    return _WORKER_LOOP


class EpisodeRunner:
    """Plays one agent on one scenario and returns the recorded Trace: in the scenario's simulator (the
    process's reused loop), or in a ``replay`` of a recorded episode (a loop of its own: it is cheap)."""

    def __init__(
        self, agent: Agent, spec: ScenarioSpec, clock: PlanClock | None = None, replay: ReplayBackend | None = None
    ) -> None:
        self.agent = agent
        bev_config = getattr(agent, "bev_config", BevConfig())
        if replay is None:
            self.loop = worker_loop(spec, agent.inputs, bev_config)
        else:
            self.loop = ClosedLoop(spec, agent.inputs, bev_config, replay)
        self.clock = clock or PlanClock(None)

    def run(self, seed: int, meta: dict[str, Any]) -> Trace:
        loop = self.loop
        self.agent.reset(loop.spec, seed)
        loop.reset(seed)
        while not loop.done:
            started = time.perf_counter()
            observation = loop.observe()
            try:
                with self.clock:
                    action = self.agent.act(observation)
            except PlanTimeout:
                loop.fail(timeout_reason(self.clock.timeout or 0.0))
                break
            except Exception as error:  # noqa: BLE001 - a broken agent fails its episode only
                loop.fail(f"agent_error: {type(error).__name__}: {error}")
                meta["traceback"] = traceback.format_exc(limit=5)
                break
            try:
                loop.apply(action, 1000.0 * (time.perf_counter() - started))
            except InvalidAction as error:
                loop.fail(f"invalid_action: {error}")
        return loop.trace(meta)


# Sources a reference episode never runs (tests/test_runner.py checks both): the agents other than the expert, and
# the BEV raster (the expert reads the World). Editing them, as every student experiment does, keeps the references.
REFERENCE_INDEPENDENT = (
    "agents/bev_rules.py",
    "agents/constant_velocity.py",
    "agents/distilldrive/",
    "agents/idm.py",
    "agents/ppo.py",
    "simbench/observe/bev.py",
)


def source_digest(root: Path) -> str:
    """Digest of the simbench, agents and scenarios sources (.py, .yaml, .xml, .netccfg) under root that a
    reference episode depends on (all but REFERENCE_INDEPENDENT)."""
    digest = hashlib.sha256(__version__.encode())
    for package in ("simbench", "agents", "scenarios"):
        for path in sorted((root / package).rglob("*")):
            if path.suffix in (".py", ".yaml", ".xml", ".netccfg") and not (
                path.relative_to(root).as_posix().startswith(REFERENCE_INDEPENDENT)
            ):
                digest.update(str(path.relative_to(root)).encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()


@functools.cache
def code_digest() -> str:
    """This installation's source digest, once per process.

    The reference progress depends on the simulator, tracker and expert code, not only on
    the spec: a code change must not reuse references computed by older code.
    """
    return source_digest(Path(str(resources.files("simbench"))).parent)  # a checkout, or site-packages


def _reference_key(spec: ScenarioSpec, seed: int) -> Path:
    key = json.dumps([spec.to_dict(), code_digest()], sort_keys=True)
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    return cache_dir() / "reference" / f"{spec.name}-{digest}" / f"{seed}.json"


def _reference_log_path(spec: ScenarioSpec, seed: int) -> Path:
    return _reference_key(spec, seed).with_suffix(".npz")


def cached_reference_progress(scenario: str, seed: int) -> float | None:
    """The reference planner's progress (m) if already computed for this scenario and seed, else None."""
    try:
        path = _reference_key(load_scenario(scenario), seed)
    except UserError:
        return None
    return float(json.loads(path.read_text())["progress_m"]) if path.exists() else None


def reference_progress(spec: ScenarioSpec, seed: int) -> float:
    """Progress (m) of the reference planner on this scenario and seed, computed once and cached on disk."""
    path = _reference_key(spec, seed)
    if path.exists():
        return float(json.loads(path.read_text())["progress_m"])
    return _store_reference(spec, seed, _play_reference(spec, seed))


def reference_log(spec: ScenarioSpec, seed: int) -> Trace:
    """The reference planner's episode on this scenario and seed, with reactive traffic: the log that replayed
    traffic and open loop play back. Recorded once and cached beside its progress."""
    path = _reference_log_path(spec, seed)
    if path.exists():
        return Trace.load(path)
    trace = _play_reference(spec, seed)
    _store_reference(spec, seed, trace)
    return trace


def _play_reference(spec: ScenarioSpec, seed: int) -> Trace:
    meta = {"agent": REFERENCE_AGENT, "scenario": spec.name, "seed": seed, "simbench_version": __version__}
    return EpisodeRunner(make_agent(REFERENCE_AGENT), spec).run(seed, meta)


def _store_reference(spec: ScenarioSpec, seed: int, trace: Trace) -> float:
    """Cache the reference's progress and, for a complete episode, its log; returns the progress."""
    progress = score_trace(trace, None).progress_m
    path = _reference_key(spec, seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps({"progress_m": progress}))
    tmp.replace(path)
    if not trace.meta.get("failure"):
        log = _reference_log_path(spec, seed)
        tmp = log.with_suffix(f".{os.getpid()}.npz")
        trace.save(tmp)
        tmp.replace(log)
    return progress


def trace_path(
    root: str | Path, agent: str, scenario: str, seed: int, mode: str = CLOSED_LOOP, traffic: str = REACTIVE
) -> Path:
    """Where ``run_episode(..., save_traces=root)`` keeps a trace (the setting in the name, unless the default)."""
    setting = "" if (mode, traffic) == DEFAULT_SETTING else f"-{mode}-{traffic}"
    return Path(root) / agent.replace(":", "_") / scenario / f"seed{seed}{setting}.npz"


def failure_record(job: Job, failure: str, wall_s: float = 0.0, scenario_name: str | None = None) -> dict[str, Any]:
    """The record of an episode that produced no trace (it scores 0 and is listed as failed)."""
    from simbench.scoring import EpisodeScore

    if scenario_name is None:
        scenario_name = load_scenario(job.scenario).name
    record: dict[str, Any] = {
        "agent": job.agent,
        "scenario": scenario_name,
        "seed": job.seed,
        "mode": job.mode,
        "traffic": job.traffic,
        "simbench_version": __version__,
        "termination": "failure",
        "steps": 0,
    }
    record.update(EpisodeScore(failure=failure).to_dict())
    record["wall_s"] = wall_s
    return record


def run_episode(
    job: Job,
    save_traces: str | None = None,
    plan_timeout: float | None = None,
    on_deadline: Callable[[float], None] | None = None,
) -> dict[str, Any]:
    """Play and score one job; never raises for agent or simulator faults (they fail the episode).

    ``plan_timeout`` (s) limits each act(); ``on_deadline`` receives each plan's absolute deadline
    (0 when act() returns) for a supervisor that enforces it from outside (see simbench.executors).
    """
    started = time.perf_counter()
    spec = load_scenario(job.scenario)
    meta = {
        "agent": job.agent,
        "scenario": spec.name,
        "seed": job.seed,
        "mode": job.mode,
        "traffic": job.traffic,
        "simbench_version": __version__,
    }
    try:
        agent = make_agent(job.agent)
        log = reference_log(spec, job.seed) if job.traffic == REPLAY else None
        replay = None if log is None else ReplayBackend(spec, log, ego_on_log=job.mode == OPEN_LOOP)
        trace = EpisodeRunner(agent, spec, PlanClock(plan_timeout, on_deadline), replay).run(job.seed, meta)
    except SimulatorError as error:
        trace = None
        failure = f"simulator_error: {error}"
    except Exception as error:  # noqa: BLE001 - e.g. an agent whose constructor raises
        trace = None
        failure = f"agent_error: {type(error).__name__}: {error}"
    if trace is None:
        return failure_record(job, failure, time.perf_counter() - started, spec.name)
    if job.mode == OPEN_LOOP:
        plans = None if trace.meta.get("failure") else score_plans(trace, log)
        score = score_open_loop(trace, log, plans)
        if plans is not None and save_traces:  # for the renderer: the expert's plans beside the agent's, and scores
            trace.plan_expert_poses = expert_plans(trace, log)
            trace.meta["plan_scores"] = plan_score_table(plans)
    else:
        if job.agent == REFERENCE_AGENT and job.traffic == REACTIVE and not trace.meta.get("failure"):
            _store_reference(spec, job.seed, trace)
        score = score_trace(trace, reference_progress(spec, job.seed))
    if save_traces:
        trace.meta["score"] = score.to_dict()  # so a renderer shows the scores without rerunning the reference
        trace.save(trace_path(save_traces, job.agent, spec.name, job.seed, job.mode, job.traffic))
    record = dict(meta, termination=trace.meta["termination"], steps=len(trace) - 1)
    record.update(score.to_dict())
    record["wall_s"] = time.perf_counter() - started
    return record


def job_key(record: dict[str, Any]) -> tuple[str, str, int, str, str]:
    """(agent, scenario name, seed, mode, traffic): what identifies an episode in a results file."""
    return (record["agent"], record["scenario"], int(record["seed"]), *setting_of(record))
