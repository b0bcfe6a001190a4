"""The leaderboard grid's highway-env cells on highway-env's own road and on simbench's fast road.

Every (agent, scenario, seed) episode is played twice in one worker process, once on each road (the
order alternates by seed so that machine noise hits both alike), exactly as ``simbench run`` plays it
(``run_episode``: agent, closed loop, scoring). Times are CPU seconds of the worker (time.process_time:
the shared 2-core machines are too busy for wall-clock rates). The two records must be equal field by
field (wall time and plan latency aside); the script counts the cells that differ and exits 1 if any does.
The SUMO scenarios never touch highway-env's road, so they are left out by default.
The EP references are computed (or read from the cache) before timing, and each worker builds each agent
once before timing its first episode (imports, weights into the page cache).

Usage: python benchmarks/bench_grid.py [--seeds 10] [--seed 1000] [--workers 2] [--agent A ...] [--scenario S ...]
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from simbench.agent import make_agent
from simbench.backends import highway
from simbench.runner import Job, reference_progress, run_episode
from simbench.scenario import load_scenario

GRID_AGENTS = [
    "pdm-closed",
    "idm",
    "constant-velocity",
    "bev-rules",
    "teacher",
    "teacher-bc",
    "ego-mlp",
    "ppo",
    "student",
    "student-il",
]  # benchmarks/leaderboard_grid.sh
HIGHWAY_ENV_SCENARIOS = ["highway", "merge", "roundabout", "intersection", "merge-dense", "intersection-dense"]
_built_agents: set[str] = set()  # per worker process


def warm_reference(scenario: str, seed: int) -> None:
    reference_progress(load_scenario(scenario), seed)


def timed_episode(job: Job, fast_road: bool) -> tuple[float, dict[str, Any]]:
    if job.agent not in _built_agents:
        make_agent(job.agent)
        _built_agents.add(job.agent)
    highway._HarnessScene.fast_road = fast_road
    started = time.process_time()
    record = run_episode(job)
    seconds = time.process_time() - started
    for clocked in ("wall_s", "latency_ms"):  # clocks, not outcomes
        record.pop(clocked)
    return seconds, record


def both_roads(job: Job) -> tuple[Job, float, float, bool]:
    """(job, CPU s on highway-env's road, CPU s on the fast road, whether the records are equal)."""
    order = (False, True) if job.seed % 2 == 0 else (True, False)
    (first_s, first), (second_s, second) = (timed_episode(job, fast) for fast in order)
    plain_s, fast_s = (first_s, second_s) if order[0] is False else (second_s, first_s)
    return job, plain_s, fast_s, first == second


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=10, help="seeds per agent and scenario (default 10)")
    parser.add_argument("--seed", type=int, default=1000, help="first seed (default 1000, the grid's)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--agent", action="append", help="repeatable; default: the grid's ten agents")
    parser.add_argument("--scenario", action="append", help="repeatable; default: the six highway-env scenes")
    args = parser.parse_args()
    agents, scenarios = args.agent or GRID_AGENTS, args.scenario or HIGHWAY_ENV_SCENARIOS
    seeds = range(args.seed, args.seed + args.seeds)
    jobs = [Job(agent, scenario, seed) for agent in agents for scenario in scenarios for seed in seeds]
    plain: dict[tuple[str, str], float] = collections.defaultdict(float)  # CPU s by (agent, scenario)
    fast: dict[tuple[str, str], float] = collections.defaultdict(float)
    differing = []
    with ProcessPoolExecutor(args.workers) as pool:
        scenes = [(scenario, seed) for scenario in scenarios for seed in seeds]
        list(pool.map(warm_reference, *zip(*scenes)))
        for done, (job, plain_s, fast_s, equal) in enumerate(pool.map(both_roads, jobs), 1):
            plain[job.agent, job.scenario] += plain_s
            fast[job.agent, job.scenario] += fast_s
            if not equal:
                differing.append(job)
            print(
                f"  [{done}/{len(jobs)}] {job.agent} {job.scenario} {job.seed}: highway-env road {plain_s:.2f} s,"
                f" fast road {fast_s:.2f} s{'' if equal else ', RECORDS DIFFER'}",
                flush=True,
            )

    def report(label: str, keys: list[tuple[str, str]]) -> None:
        before, after = sum(plain[k] for k in keys), sum(fast[k] for k in keys)
        print(f"{label:<32} {before:9.1f} s {after:9.1f} s {before / after:6.2f}x")

    print(f"\nCPU seconds over {len(seeds)} seeds from {args.seed} ({len(jobs)} episodes per road)")
    print(f"{'':<32} {'hw-env road':>11} {'fast road':>11} {'ratio':>7}")
    for scenario in scenarios:
        report(scenario, [(a, scenario) for a in agents])
    for agent in agents:
        report(agent, [(agent, s) for s in scenarios])
    report("all", list(plain))
    print(f"records that differ between the roads: {len(differing)} of {len(jobs)}")
    sys.exit(1 if differing else 0)


if __name__ == "__main__":
    main()
