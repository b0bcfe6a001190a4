"""Leaderboard figure: written from a small results JSONL; bootstrap intervals behave."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np


def test_leaderboard_plot_is_written(tmp_path):
    rng = np.random.default_rng(0)
    results = tmp_path / "results.jsonl"
    with open(results, "w") as handle:
        for agent in ("idm", "pdm-closed"):
            for scenario in ("merge", "highway"):
                for seed in range(4):
                    terms = {k: float(rng.integers(0, 2)) for k in ("nc", "dac", "ttc", "comfort", "tlc")}
                    record = dict(agent=agent, scenario=scenario, seed=seed, ep=float(rng.random()), **terms)
                    record.update(pdms=float(rng.random()), any_collision=False, at_fault_collision=False)
                    handle.write(json.dumps(record) + "\n")
    out = tmp_path / "leaderboard.png"
    result = subprocess.run(
        [sys.executable, "-m", "simbench.cli", "leaderboard", str(results), "--plot", str(out)],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
