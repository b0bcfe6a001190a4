"""Expert data collection for the learned planners (``simbench collect``).

Rolls out an expert (default ``pdm-closed``) and stores, at 2 Hz, everything the
teacher and the student train on: structured inputs, the BEV raster, the expert's
plan (the label), the executed future, the agents' recorded futures, ego status,
command and decision label.  One compressed shard per episode plus a manifest;
an existing shard is skipped, so an interrupted collection resumes where it stopped.

Recovery data: with ``noise_fraction`` > 0 that share of episodes gets bursts of
noise in the executed control while the expert's clean plan is still the label,
so a learner sees how to come back from states the expert never visits.

Episodes run in the supervised worker pool of ``simbench run`` (simbench.executors): a worker that dies is
replaced and its episode retried once; an episode that still fails is reported (CollectionError) after the
others have been collected, and their shards are kept.

DAgger (Ross et al., 2011): with a ``driver`` the driver's plans are executed and
the expert's plans are only recorded, so the labels cover the states that the
learner itself drives into, mistakes included.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import subprocess
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from simbench import __version__
from simbench.agent import make_agent
from simbench.control import PLAN_DT, PLAN_STEPS, Control, Plan
from simbench.executors import SupervisedPool
from simbench.geometry import to_local, wrap_angle
from simbench.observe.bev import BevConfig
from simbench.runner import worker_loop
from simbench.scenario import ScenarioSpec, load_scenario
from simbench.world import Command, World

DECISION_OFFSET = 2.0  # metres of lateral offset at the horizon that make a left / right decision
FUTURE_FEATURES = 5  # x, y, heading, length, width in the current ego frame


@dataclass(frozen=True)
class NoiseConfig:
    burst_every_s: float = 5.0
    burst_length_s: float = 1.5
    steer_std: float = 0.06  # rad
    accel_std: float = 1.5  # m/s^2


class ControlNoise:
    """Bursts of constant random offsets on the executed control (seeded per episode)."""

    def __init__(self, seed: int, dt: float, config: NoiseConfig = NoiseConfig()) -> None:
        self.rng = np.random.default_rng(seed + 7_919)
        self.dt, self.config = dt, config
        self.step = 0
        self.offset = (0.0, 0.0)

    def __call__(self, control: Control) -> Control:
        cfg = self.config
        period, burst = int(cfg.burst_every_s / self.dt), int(cfg.burst_length_s / self.dt)
        phase = self.step % period
        if phase == period - burst:
            self.offset = (self.rng.normal(0, cfg.accel_std), self.rng.normal(0, cfg.steer_std))
        self.step += 1
        if phase < period - burst:
            return control
        return Control(control.accel + self.offset[0], control.steer + self.offset[1])


def decision_label(plan: np.ndarray) -> int:
    """Left / straight / right (Command values) from the plan's lateral offset at the horizon."""
    lateral = float(plan[-1, 1])
    if lateral >= DECISION_OFFSET:
        return int(Command.LEFT)
    if lateral <= -DECISION_OFFSET:
        return int(Command.RIGHT)
    return int(Command.STRAIGHT)


def _future(worlds: list[World], step: int, stride: int, ids: np.ndarray) -> tuple[np.ndarray, ...]:
    """Executed ego future [8, 3] and the future boxes [N_A, 8, 5] of the agents in the structured slots."""
    now = worlds[step].ego
    ego = np.zeros((PLAN_STEPS, 3), np.float32)
    ego_valid = np.zeros(PLAN_STEPS, bool)
    agents = np.zeros((len(ids), PLAN_STEPS, FUTURE_FEATURES), np.float32)
    agents_valid = np.zeros((len(ids), PLAN_STEPS), bool)
    for k in range(PLAN_STEPS):
        index = step + (k + 1) * stride
        if index >= len(worlds):
            break
        world = worlds[index]
        ego[k, :2] = to_local(world.ego.xy, now.xy, now.heading)
        ego[k, 2] = wrap_angle(world.ego.heading - now.heading)
        ego_valid[k] = True
        present = {int(agent_id): row for row, agent_id in enumerate(world.agents.ids)}
        for slot, agent_id in enumerate(ids):
            row = present.get(int(agent_id)) if agent_id >= 0 else None
            if row is None:
                continue
            a = world.agents
            agents[slot, k, :2] = to_local(a.xy[row], now.xy, now.heading)
            agents[slot, k, 2:] = (wrap_angle(a.heading[row] - now.heading), a.length[row], a.width[row])
            agents_valid[slot, k] = True
    return ego, ego_valid, agents, agents_valid


def collect_episode(
    spec: ScenarioSpec,
    seed: int,
    expert: str,
    noisy: bool,
    driver: str | None = None,
    bev_config: BevConfig = BevConfig(),
) -> dict[str, np.ndarray]:
    """Roll out one episode and return the frame arrays of one shard; the expert's plans are the labels,
    the driver's (default: the expert's) are executed. The stored raster is drawn with bev_config, which
    must be the driver's own if it reads the raster."""
    agent = make_agent(expert)
    driving = make_agent(driver) if driver and driver != expert else agent
    if "bev" in driving.inputs and driving.bev_config != bev_config:
        raise ValueError(f"driver '{driver}' reads a {driving.bev_config} raster, the data asks for {bev_config}")
    loop = worker_loop(spec, frozenset(agent.inputs | driving.inputs | {"structured", "bev"}), bev_config)
    agent.reset(spec, seed)
    if driving is not agent:
        driving.reset(spec, seed)
    loop.reset(seed)
    if noisy:
        loop.control_noise = ControlNoise(seed, spec.dt)
    frames: list[dict[str, Any]] = []
    stride = int(round(PLAN_DT / spec.dt))
    while not loop.done:
        observation = loop.observe()
        plan = agent.act(observation)
        if not isinstance(plan, Plan):
            raise ValueError(f"expert '{expert}' must return a Plan")
        if (len(loop.worlds) - 1) % stride == 0:
            s = observation.structured
            frames.append(
                dict(
                    step=len(loop.worlds) - 1,
                    agents=s.agents,
                    agent_mask=s.agent_mask,
                    agent_ids=s.agent_ids,
                    lanes=s.lanes,
                    lane_mask=s.lane_mask,
                    lane_types=s.lane_types,
                    command=s.command,
                    status=s.status,
                    ego_history=s.ego_history,
                    bev=observation.bev,
                    expert_plan=np.asarray(plan.poses, np.float32),
                    decision=decision_label(plan.poses),
                )
            )
        loop.apply(plan if driving is agent else driving.act(observation))
    shard: dict[str, np.ndarray] = {}
    for key in frames[0]:
        shard[key] = np.stack([np.asarray(frame[key]) for frame in frames])
    futures = [_future(loop.worlds, int(f["step"]), stride, f["agent_ids"]) for f in frames]
    for i, key in enumerate(("ego_future", "ego_future_valid", "agent_future", "agent_future_valid")):
        shard[key] = np.stack([future[i] for future in futures])
    shard["noisy"] = np.full(len(frames), noisy)
    return shard


def _code_version() -> str:
    """simbench's version, plus the git commit when it runs from a checkout (an installed copy has none, even in a
    virtual environment inside a checkout)."""
    here = Path(__file__)
    try:
        git = functools.partial(subprocess.run, capture_output=True, text=True, cwd=here.parent, timeout=5)
        tracked = git(["git", "ls-files", "--error-unmatch", here.name]).returncode == 0
        commit = git(["git", "rev-parse", "--short", "HEAD"]).stdout.strip() if tracked else ""
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return f"{__version__}+{commit}" if commit else __version__


class CollectionError(RuntimeError):
    """Some episodes produced no shard (their worker died twice, or the expert or driver raised)."""


@dataclass(frozen=True)
class CollectJob:
    """One episode of a collection, as a worker receives it."""

    scenario: str
    seed: int
    expert: str
    noisy: bool
    path: str
    driver: str | None
    bev_config: BevConfig
    environment: dict[str, str]


def collect(
    scenarios: list[str],
    episodes: int,
    first_seed: int,
    out: Path,
    expert: str = "pdm-closed",
    noise_fraction: float = 0.0,
    workers: int = 1,
    progress: Callable[[], None] | None = None,
    driver: str | None = None,
    bev_config: BevConfig = BevConfig(),
    environment: dict[str, str] | None = None,
) -> dict[str, Any]:
    """Collect shards for every (scenario, seed); returns the manifest (also written to out/manifest.json).

    environment: variables set in each job's process before the agents are built (a weights override such
    as SIMBENCH_STUDENT_WEIGHTS), on top of this process's SIMBENCH_* variables: worker processes come from
    a server that outlives a change to this process's environment.
    Raises CollectionError, without writing the manifest, if an episode failed; the other episodes' shards are
    kept, so running the collection again redoes only the failed ones."""
    out.mkdir(parents=True, exist_ok=True)
    specs = [load_scenario(name) for name in scenarios]
    variables = {k: v for k, v in os.environ.items() if k.startswith("SIMBENCH_")} | (environment or {})
    jobs = []
    for spec, name in zip(specs, scenarios):
        for seed in range(first_seed, first_seed + episodes):
            noisy = bool(np.random.default_rng(seed).random() < noise_fraction)
            path = out / spec.name / f"seed{seed}.npz"
            jobs.append(CollectJob(name, seed, expert, noisy, str(path), driver, bev_config, variables))
    todo = [job for job in jobs if not Path(job.path).exists()]
    failed = []
    for record in SupervisedPool(workers, _collect_job, failure=_record).run(todo):
        if record["failure"]:
            failed.append(record)
        if progress:
            progress()
    if failed:
        lines = "\n".join(f"  {r['scenario']} seed {r['seed']}: {r['failure']}" for r in failed)
        raise CollectionError(
            f"{len(failed)} of {len(todo)} episodes produced no shard (the other shards are kept under {out}; "
            f"run the collection again to redo only these):\n{lines}"
        )
    shards = [Path(job.path) for job in jobs]
    return _update_manifest(
        out, expert, driver or expert, specs, shards, first_seed, episodes, noise_fraction, bev_config
    )


def _update_manifest(
    out: Path,
    expert: str,
    driver: str,
    specs: list[ScenarioSpec],
    shards: list[Path],
    first_seed: int,
    episodes: int,
    noise_fraction: float,
    bev_config: BevConfig,
) -> dict[str, Any]:
    """Add this collection to out/manifest.json (a dataset may be collected one scenario at a time)."""
    path = out / "manifest.json"
    manifest: dict[str, Any] = json.loads(path.read_text()) if path.exists() else {"scenarios": {}, "shards": []}
    if manifest.get("expert", expert) != expert:
        raise ValueError(f"{out} holds data of expert '{manifest['expert']}', not '{expert}'")
    for spec in specs:
        manifest["scenarios"][spec.name] = dict(
            spec.to_dict(),
            seeds=[first_seed, first_seed + episodes - 1],
            noise_fraction=noise_fraction,
            driver=driver,
            bev=dataclasses.asdict(bev_config),
            code_version=_code_version(),
        )
    manifest["expert"] = expert
    manifest["shards"] = sorted(set(manifest["shards"]) | {str(p.relative_to(out)) for p in shards})
    manifest["frames"] = int(sum(np.load(out / shard)["command"].shape[0] for shard in manifest["shards"]))
    path.write_text(json.dumps(manifest, indent=2))
    return manifest


def _record(job: CollectJob, failure: str | None = None) -> dict[str, Any]:
    """What a worker reports of a job: its episode, and why it produced no shard (None: it did)."""
    return {"scenario": job.scenario, "seed": job.seed, "failure": failure}


def _collect_job(job: CollectJob, on_deadline: Callable[[float], None] | None = None) -> dict[str, Any]:
    """Collect one episode into its shard (in a worker); an error fails this episode only. Collection sets no
    plan deadline, so the pool's on_deadline goes unused."""
    os.environ.update(job.environment)
    try:
        shard = collect_episode(
            load_scenario(job.scenario), job.seed, job.expert, job.noisy, job.driver, job.bev_config
        )
    except Exception as error:  # noqa: BLE001 - a broken agent or simulator fails its episode only
        where = traceback.extract_tb(error.__traceback__)[-1]
        return _record(job, f"{type(error).__name__}: {error} ({where.filename}:{where.lineno})")
    target = Path(job.path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez_compressed(tmp, **shard)
    tmp.replace(target)
    return _record(job)
