"""Observation builders on one core: BEV frames per second at the default 128 x 128 and at the student's
96 x 96 raster, and structured frames per second (target >= 3000 each).

Usage: python benchmarks/bench_observations.py [--scenario highway] [--frames 2000]
"""

from __future__ import annotations

import argparse
import os
import time

from simbench.control import Control
from simbench.observe import BevRenderer, StructuredObserver
from simbench.observe.bev import BevConfig
from simbench.runner import ClosedLoop
from simbench.scenario import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenario", default="highway")
    parser.add_argument("--frames", type=int, default=2000)
    args = parser.parse_args()
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    spec = load_scenario(args.scenario)
    loop = ClosedLoop(spec, frozenset({"status"}))
    history = [loop.reset(0)]
    for _ in range(40):
        history.append(loop.backend.step(Control(0.0, 0.0)))
    history = history[-32:]
    builders = (
        ("bev 128x128", BevRenderer()),
        ("bev 96x96 (student)", BevRenderer(BevConfig(size=96, resolution=0.75, ego_offset=0.27))),
        ("structured", StructuredObserver()),
    )
    for name, builder in builders:
        builder(history, spec.physics_hz)  # builds the per-episode caches
        started = time.perf_counter()
        for _ in range(args.frames):
            builder(history, spec.physics_hz)
        rate = args.frames / (time.perf_counter() - started)
        print(f"{name}: {rate:.0f} frames/s on one core ({len(history[-1].agents)} agents, {spec.name})")


if __name__ == "__main__":
    main()
