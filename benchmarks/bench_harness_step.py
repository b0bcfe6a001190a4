"""Harness step (backend + World + structured + BEV + tracker, no policy) vs raw highway-env env.step.

Both run the same highway-env scene side by side in this process. Target: ratio >= 0.8.
Usage: python benchmarks/bench_harness_step.py [--scenario highway] [--steps 300]
"""

from __future__ import annotations

import argparse
import time
from collections import deque

import numpy as np

from agents.planning import straight_plan
from simbench.backends.highway import SCENES
from simbench.control import Tracker
from simbench.observe import BevRenderer, StructuredObserver
from simbench.runner import HISTORY_FRAMES, ClosedLoop
from simbench.scenario import load_scenario


def raw_rate(spec, steps: int, seed: int) -> float:
    config = {
        "simulation_frequency": int(spec.physics_hz),
        "policy_frequency": int(spec.physics_hz),
        "duration": 10_000,
        **spec.road,
        **spec.traffic,
    }
    env = SCENES[spec.map](config=config)
    env.fast_road = False  # highway-env's own road, as highway-env ships it
    env.reset(seed=seed)
    started = time.perf_counter()
    for _ in range(steps):
        env.step(1)  # IDLE: highway-env's own DiscreteMetaAction controller keeps the lane
    return steps / (time.perf_counter() - started)


def harness_rate(spec, steps: int, seed: int) -> float:
    loop = ClosedLoop(spec, frozenset({"status"}))
    world = loop.reset(seed)
    backend = loop.backend
    structured, bev, tracker = StructuredObserver(), BevRenderer(), Tracker(spec.dt)
    history = deque([world], maxlen=HISTORY_FRAMES)
    tracker.set_plan(straight_plan(world.ego.speed), world.ego, world.t)
    started = time.perf_counter()
    for step in range(steps):
        if step % spec.replan_every == 0:
            tracker.set_plan(straight_plan(world.ego.speed), world.ego, world.t)
        world = backend.step(tracker.control(world.ego, world.t))
        history.append(world)
        frames = list(history)
        structured(frames, spec.physics_hz)
        bev(frames, spec.physics_hz)
    return steps / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenario", default="highway")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    spec = load_scenario(args.scenario)
    raw, harness = [], []
    for repeat in range(args.repeats):  # interleaved so machine noise hits both alike
        raw.append(raw_rate(spec, args.steps, repeat))
        harness.append(harness_rate(spec, args.steps, repeat))
    raw_median, harness_median = float(np.median(raw)), float(np.median(harness))
    print(
        f"scenario {spec.name}: raw highway-env env.step {raw_median:.0f} steps/s, "
        f"simbench harness step {harness_median:.0f} steps/s, ratio {harness_median / raw_median:.2f}"
    )


if __name__ == "__main__":
    main()
