"""Wall time per closed-loop step of each part of the loop (idm agent): where the time beside the traffic goes.

cProfile charges every Python call, which inflates the many small calls of the planners; here each part is
timed with a perf_counter wrapper instead, over whole episodes (reset not timed, one warm-up episode first).
Parts nest (the agent's act holds its lane paths and leader searches; the backend's step holds the traffic),
so the rows do not add up. To time other code (an older commit unpacked in DIR), run with PYTHONPATH=DIR.
Usage: python benchmarks/loop_parts.py [--scenario merge] [--seeds 12]
"""

from __future__ import annotations

import argparse
import collections
import time
from collections.abc import Callable

import agents.idm as idm
from agents.planning import LanePath
from simbench.agent import make_agent
from simbench.backends.highway import HighwayBackend
from simbench.control import Tracker
from simbench.runner import ClosedLoop
from simbench.scenario import load_scenario

PARTS = [
    (ClosedLoop, "apply"),
    (HighwayBackend, "step"),
    (HighwayBackend, "_world"),
    (idm.IDMAgent, "act"),
    (idm, "idm_accel"),
    (LanePath, "_leader"),
    (idm, "current_lane"),
    (idm, "lane_path"),
    (idm, "neighbour_lanes"),
    (idm, "idm_rollout"),
    (idm, "poses_along"),
    (idm.IDMAgent, "_safe"),
    (Tracker, "control"),
    (Tracker, "set_plan"),
    (ClosedLoop, "_first_contact_at_fault"),
]


def timed(function: Callable, label: str, seconds: collections.Counter, calls: collections.Counter) -> Callable:
    def wrapper(*args, **kwargs):
        started = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            seconds[label] += time.perf_counter() - started
            calls[label] += 1

    return wrapper


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="merge")
    parser.add_argument("--seeds", type=int, default=12)
    args = parser.parse_args()
    spec = load_scenario(args.scenario)
    agent = make_agent("idm")
    loop = ClosedLoop(spec, agent.inputs)
    agent.reset(spec, args.seeds)  # warm-up on a seed not measured
    loop.reset(args.seeds)
    while not loop.done:
        loop.apply(agent.act(loop.observe()))
    seconds, calls = collections.Counter(), collections.Counter()
    for owner, name in PARTS:
        label = f"{getattr(owner, '__name__', owner)}.{name}"
        setattr(owner, name, timed(getattr(owner, name), label, seconds, calls))
    steps = 0
    for seed in range(args.seeds):
        agent.reset(spec, seed)
        loop.reset(seed)
        road = loop.backend.road
        for name in ("act", "step"):  # the traffic: highway-env's Road.act / Road.step on the fast road
            setattr(road, name, timed(getattr(road, name), "traffic (road.act + road.step)", seconds, calls))
        while not loop.done:
            loop.apply(agent.act(loop.observe()))
        steps += len(loop.worlds) - 1
    print(f"{args.scenario}: {steps} steps of {args.seeds} episodes (idm)")
    print(f"  {'part':48s} {'ms/step':>8s} {'ms/call':>8s} {'calls':>7s}")
    for label, total in seconds.most_common():
        print(f"  {label:48s} {1e3 * total / steps:8.4f} {1e3 * total / calls[label]:8.4f} {calls[label]:7d}")


if __name__ == "__main__":
    main()
