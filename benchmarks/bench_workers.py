"""Episodes per second: serial vs --workers 2 on the same jobs (target: >= 1.7x on 2 cores).

References (pdm-closed EP baselines) are computed first so both runs do the same work.
Usage: python benchmarks/bench_workers.py [--agent idm] [--scenario merge] [--episodes 12]
"""

from __future__ import annotations

import argparse
import time

from simbench.executors import iter_results
from simbench.runner import Job


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--agent", default="idm")
    parser.add_argument("--scenario", default="merge")
    parser.add_argument("--episodes", type=int, default=12)
    args = parser.parse_args()
    jobs = [Job(args.agent, args.scenario, seed) for seed in range(args.episodes)]
    list(iter_results([Job("pdm-closed", args.scenario, seed) for seed in range(args.episodes)], workers=2))
    list(iter_results(jobs[:1], workers=1, executor="serial"))  # imports and scene setup out of the timing
    rates = {}
    for label, workers, executor in (("serial", 1, "serial"), ("process x2", 2, "process")):
        started = time.perf_counter()
        list(iter_results(jobs, workers=workers, executor=executor))
        rates[label] = len(jobs) / (time.perf_counter() - started)
        print(f"{label}: {rates[label]:.2f} episodes/s")
    print(f"speed-up with 2 workers: {rates['process x2'] / rates['serial']:.2f}x")


if __name__ == "__main__":
    main()
