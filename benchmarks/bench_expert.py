"""The expert's plans with and without the broad phase of boxes_overlap, on the same recorded scenes.

pdm-closed tests every proposal against every agent's forecast at every step (collision and TTC); most pairs
are far apart. One episode of pdm-closed per scenario is recorded, then its planning inputs are replanned
alternately with the broad phase on and off, a few passes each, in this process; the plans must agree.
Usage: python benchmarks/bench_expert.py [--scenario intersection-dense --scenario roundabout] [--passes 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import simbench.geometry as geometry
from agents.pdm_closed import PDMClosedAgent
from simbench.agent import AgentInput
from simbench.runner import EpisodeRunner
from simbench.scenario import load_scenario


class _Recorder(PDMClosedAgent):
    def reset(self, scenario, seed: int) -> None:
        super().reset(scenario, seed)
        self.inputs: list[AgentInput] = []

    def act(self, observation: AgentInput):
        self.inputs.append(observation)
        return super().act(observation)


def replan(inputs: list[AgentInput], broad_phase: bool) -> tuple[float, list[np.ndarray]]:
    """Seconds to plan every input once, and the plans."""
    geometry.BROAD_PHASE_MIN_PAIRS = DEFAULT_MIN_PAIRS if broad_phase else np.iinfo(np.int64).max
    expert = PDMClosedAgent()
    expert.reset(None, 0)
    started = time.perf_counter()
    plans = [expert.act(observation).poses for observation in inputs]
    return time.perf_counter() - started, plans


DEFAULT_MIN_PAIRS = geometry.BROAD_PHASE_MIN_PAIRS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", action="append", help="default: intersection-dense, roundabout, highway")
    parser.add_argument("--seed", type=int, default=2000)
    parser.add_argument("--passes", type=int, default=3)
    args = parser.parse_args()
    for name in args.scenario or ["intersection-dense", "roundabout", "highway"]:
        recorder = _Recorder()
        EpisodeRunner(recorder, load_scenario(name)).run(args.seed, {})
        times: dict[bool, list[float]] = {True: [], False: []}
        for _ in range(args.passes):
            seconds, exact = replan(recorder.inputs, broad_phase=False)
            times[False].append(seconds)
            seconds, pruned = replan(recorder.inputs, broad_phase=True)
            times[True].append(seconds)
            assert all(np.array_equal(a, b) for a, b in zip(exact, pruned)), "the broad phase changed a plan"
        plans_n = len(recorder.inputs)
        off, on = np.median(times[False]) / plans_n, np.median(times[True]) / plans_n
        print(
            f"{name}: {plans_n} plans, {1e3 * off:.1f} ms per plan without the broad phase, {1e3 * on:.1f} ms with: "
            f"{off / on:.2f}x"
        )
    geometry.BROAD_PHASE_MIN_PAIRS = DEFAULT_MIN_PAIRS


if __name__ == "__main__":
    main()
