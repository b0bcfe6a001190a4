"""`simbench --help` wall time (target < 1 s): heavy packages must be imported lazily."""

from __future__ import annotations

import statistics
import subprocess
import sys
import time


def main() -> None:
    times = []
    for _ in range(5):
        started = time.perf_counter()
        subprocess.run([sys.executable, "-m", "simbench.cli", "--help"], check=True, capture_output=True)
        times.append(time.perf_counter() - started)
    print(f"simbench --help: median {statistics.median(times):.3f} s over {len(times)} runs")


if __name__ == "__main__":
    main()
