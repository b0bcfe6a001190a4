"""Batch-1 CPU latency of one plan, teacher against student, on one thread (the paper's FPS column).

Both models plan the same recorded frames of one episode (collected here with the expert); each frame is
timed on its own, model inference only (the observation builders have their own benchmark).

Usage: python benchmarks/bench_planner_latency.py [--scenario merge] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from agents.distilldrive.agent import WEIGHTS, load_model
from agents.distilldrive.data import TEACHER_INPUTS
from simbench.collect import collect_episode
from simbench.observe.bev import BevConfig
from simbench.scenario import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenario", default="merge")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    teacher, _ = load_model(WEIGHTS / "teacher.safetensors")
    student, metadata = load_model(WEIGHTS / "student.safetensors")
    shard = collect_episode(
        load_scenario(args.scenario), 0, "pdm-closed", False, bev_config=BevConfig(**metadata["bev"])
    )
    frames = len(shard["command"])
    inputs = {
        "teacher": [
            {k: torch.from_numpy(np.asarray(shard[k][i]))[None] for k in TEACHER_INPUTS} for i in range(frames)
        ],
        "student": [
            {"bev": torch.from_numpy(shard["bev"][i])[None], "status": torch.from_numpy(shard["status"][i])[None]}
            for i in range(frames)
        ],
    }
    for name, model in (("teacher", teacher), ("student", student)):
        times = []
        with torch.no_grad():
            for _ in range(args.repeats):
                for batch in inputs[name]:
                    started = time.perf_counter()
                    model(batch)
                    times.append(time.perf_counter() - started)
        median = statistics.median(times) * 1000
        print(f"{name}: {median:.1f} ms per plan (median of {len(times)}), {1000 / median:.0f} plans/s on one thread")


if __name__ == "__main__":
    main()
