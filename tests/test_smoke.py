"""Closed-loop smoke tests (CI): a rule-based agent on two scenarios with 2 workers, leaderboard CSV, rerun; and
the main job, the shipped student, with 2 workers."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys

from simbench.leaderboard import COLUMNS


def _run(out, env):
    command = [
        sys.executable,
        "-m",
        "simbench.cli",
        "run",
        "--agent",
        "idm",
        "--scenario",
        "merge",
        "--scenario",
        "sumo-merge",
        "--episodes",
        "2",
        "--workers",
        "2",
        "--out",
        str(out),
    ]
    result = subprocess.run(command, capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    return {(r["scenario"], r["seed"]): r for r in map(json.loads, out.read_text().splitlines())}


def test_closed_loop_smoke_two_workers(tmp_path):
    env = dict(os.environ, SIMBENCH_CACHE=str(tmp_path / "cache"))
    first = _run(tmp_path / "first.jsonl", env)
    assert set(first) == {("merge", 0), ("merge", 1), ("sumo-merge", 0), ("sumo-merge", 1)}
    assert all(r["failure"] is None and r["steps"] > 50 for r in first.values())

    board = tmp_path / "board.csv"
    result = subprocess.run(
        [sys.executable, "-m", "simbench.cli", "leaderboard", str(tmp_path / "first.jsonl"), "--csv", str(board)],
        capture_output=True,
        text=True,
        env=env,
    )
    assert result.returncode == 0, result.stderr
    rows = list(csv.DictReader(board.open()))
    assert list(rows[0])[: len(COLUMNS)] == COLUMNS
    assert [(r["agent"], r["scenario"]) for r in rows] == [("idm", "merge"), ("idm", "sumo-merge"), ("idm", "mean")]
    for row in rows:
        for column in COLUMNS[4:]:
            assert 0.0 <= float(row[column]) <= 1.0, (column, row[column])

    second = _run(tmp_path / "second.jsonl", env)
    for key, record in first.items():
        for score in ("pdms", "nc", "dac", "ttc", "comfort", "ep", "progress_m"):
            assert second[key][score] == record[score], (key, score)


def test_main_job_the_student_on_merge_with_two_workers(tmp_path):
    """README's main job, shortened to 2 seeds: the shipped student drives merge closed loop on 2 workers."""
    env = dict(os.environ, SIMBENCH_CACHE=str(tmp_path / "cache"))
    env.pop("SIMBENCH_STUDENT_WEIGHTS", None)
    out = tmp_path / "student.jsonl"
    command = [sys.executable, "-m", "simbench.cli", "run", "--agent", "student", "--scenario", "merge"]
    result = subprocess.run(
        [*command, "--episodes", "2", "--workers", "2", "--out", str(out)], capture_output=True, text=True, env=env
    )
    assert result.returncode == 0, result.stderr
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r["seed"] for r in sorted(records, key=lambda r: r["seed"])] == [0, 1]
    assert all(r["agent"] == "student" and r["failure"] is None and r["steps"] > 50 for r in records)
