"""SUMO harness step rate on sumo-merge: backend.step (bicycle model, moveToXY, simulationStep, World
build), and the full harness step (plus tracker, structured observation and BEV raster), against raw
libsumo.simulationStep on the same episodes, measured side by side in one run. Target: >= 1000 steps/s.

    python benchmarks/bench_sumo_step.py [--episodes 5] [--steps 200]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections import deque

import libsumo
import numpy as np

from simbench.backends.sumo import SumoBackend, load_network
from simbench.control import Plan, Tracker
from simbench.geometry import interpolate_polyline, to_local
from simbench.observe import BevRenderer, StructuredObserver
from simbench.runner import HISTORY_FRAMES
from simbench.scenario import load_scenario
from simbench.world import World


def route_plan(world: World) -> Plan:
    """Follow the route centreline at 25 m/s, so the ego stays on the road for a whole episode."""
    station = world.route.station(world.ego.xy)
    xy, heading = interpolate_polyline(world.route.centerline, station + 12.5 * np.arange(1, 9))
    poses = np.column_stack([to_local(xy, world.ego.xy, world.ego.heading), heading - world.ego.heading])
    return Plan(poses)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as cache:  # cold network build, as a fresh worker sees it
        os.environ["SIMBENCH_CACHE"] = cache
        start = time.perf_counter()
        load_network("sumo-merge")
        build_s = time.perf_counter() - start
    os.environ.pop("SIMBENCH_CACHE")
    backend = SumoBackend(load_scenario("sumo-merge"))
    dt = backend.spec.dt
    harness_s = raw_s = full_s = 0.0
    structured, bev = StructuredObserver(), BevRenderer()
    reset_s, counts = [], []
    for seed in range(args.episodes):
        start = time.perf_counter()
        world = backend.reset(seed)
        reset_s.append(time.perf_counter() - start)
        tracker = Tracker(dt)
        history = deque([world], maxlen=HISTORY_FRAMES)
        for step in range(args.steps):
            if step % backend.spec.replan_every == 0:
                tracker.set_plan(route_plan(world), world.ego, world.t)
            started = time.perf_counter()
            control = tracker.control(world.ego, world.t)
            start = time.perf_counter()
            world = backend.step(control)
            harness_s += time.perf_counter() - start
            history.append(world)
            frames = list(history)
            structured(frames, backend.spec.physics_hz)
            bev(frames, backend.spec.physics_hz)
            full_s += time.perf_counter() - started
            counts.append(len(world.agents))
        backend.reset(seed)  # same episode again, stepping libsumo alone
        start = time.perf_counter()
        for _ in range(args.steps):
            libsumo.simulationStep()
        raw_s += time.perf_counter() - start
    backend.close()

    n = args.episodes * args.steps
    harness_rate, raw_rate = n / harness_s, n / raw_s
    print(f"network build (netconvert + LaneMap, cold cache): {build_s * 1e3:.0f} ms")
    print(f"reset: {np.mean(reset_s) * 1e3:.1f} ms mean over {args.episodes} episodes")
    print(f"vehicles besides the ego: mean {np.mean(counts):.1f}, min {min(counts)}, max {max(counts)}")
    print(f"raw libsumo.simulationStep: {raw_rate:8.0f} steps/s")
    print(f"backend.step + World:       {harness_rate:8.0f} steps/s  ({harness_s / n * 1e6:.0f} us/step)")
    print(f"ratio harness / raw:        {harness_rate / raw_rate:8.2f}")
    print(f"full harness step (tracker + backend + World + structured + BEV): {n / full_s:8.0f} steps/s")


if __name__ == "__main__":
    main()
