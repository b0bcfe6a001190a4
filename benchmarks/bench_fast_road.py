"""The fast road vs highway-env's own: bare traffic, and simbench's whole closed loop vs bare traffic.

Per scenario and seed, interleaved so that machine noise hits all alike:
  plain   highway-env's bare traffic, ``road.act(); road.step(dt)`` on highway-env's Road
  fast    the same on simbench's fast road (simbench.backends.fast_road), same vehicles
  loop    simbench's whole closed loop with the fast road: backend + World + observations + tracker +
          the idm agent (what ``simbench run --agent idm`` plays), as many steps as the episode lasts
The bare runs take as many steps as the closed-loop episode on that seed (the intersection's traffic
keeps spawning, as in the backend).  Rates are steps per second of this process's CPU time
(time.process_time: the shared 2-core machines are too busy for wall-clock rates), ratios are
medians over seeds, and the closed loop's per-seed ratios also get their mean with a 95% bootstrap interval
(simbench.stats.mean_interval): a target is met when that interval lies above it.
Targets: loop / plain >= 2.0 on every scenario.

Usage: python benchmarks/bench_fast_road.py [--scenario highway ...] [--seeds 5] [--agent idm]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from simbench.agent import make_agent
from simbench.backends.highway import HighwayBackend
from simbench.runner import ClosedLoop
from simbench.scenario import ScenarioSpec, load_scenario
from simbench.stats import mean_interval


def bare_rate(spec: ScenarioSpec, fast: bool, seed: int, steps: int) -> float:
    backend = HighwayBackend(spec)
    backend.env.fast_road = fast
    backend.reset(seed)
    env, road, hz = backend.env, backend.road, int(round(spec.physics_hz))
    started = time.process_time()
    for step in range(1, steps + 1):
        road.act()
        road.step(spec.dt)
        if spec.map == "intersection" and step % hz == 0:
            env._clear_vehicles()
            env._spawn_vehicle(spawn_probability=env.config["spawn_probability"])
    return steps / (time.process_time() - started)


def loop_rate(spec: ScenarioSpec, agent_name: str, seed: int) -> tuple[float, int]:
    """Steps per second of one closed-loop episode (EpisodeRunner's loop, reset not timed) and its steps."""
    agent = make_agent(agent_name)
    loop = ClosedLoop(spec, agent.inputs)
    agent.reset(spec, seed)
    loop.reset(seed)
    started = time.process_time()
    while not loop.done:
        loop.apply(agent.act(loop.observe()))
    steps = len(loop.worlds) - 1
    return steps / (time.process_time() - started), steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", action="append", help="repeatable; default: the four highway-env scenes")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--agent", default="idm")
    args = parser.parse_args()
    for name in args.scenario or ["highway", "merge", "roundabout", "intersection"]:
        spec = load_scenario(name)
        rows = []
        for seed in range(args.seeds):
            loop, steps = loop_rate(spec, args.agent, seed)
            plain = bare_rate(spec, False, seed, steps)
            fast = bare_rate(spec, True, seed, steps)
            rows.append((plain, fast, loop))
            print(
                f"  {name} seed {seed}: {steps} steps; plain {plain:.0f}/s, fast {fast:.0f}/s, loop {loop:.0f}/s;"
                f" fast/plain {fast / plain:.2f}, loop/plain {loop / plain:.2f}",
                flush=True,
            )
        plain, fast, loop = np.array(rows).T
        low, high = mean_interval(loop / plain)
        print(
            f"{name}: median over {args.seeds} seeds: fast road / highway-env road {np.median(fast / plain):.2f}x, "
            f"closed loop ({args.agent}) / highway-env bare traffic {np.median(loop / plain):.2f}x "
            f"(plain {np.median(plain):.0f}, fast {np.median(fast):.0f}, loop {np.median(loop):.0f} steps/s); "
            f"closed loop / bare traffic mean {np.mean(loop / plain):.2f}x [{low:.2f}, {high:.2f}]",
            flush=True,
        )


if __name__ == "__main__":
    main()
