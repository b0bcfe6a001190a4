"""CLI: exit codes and messages for user mistakes, the run -> leaderboard path."""

from __future__ import annotations

import csv
import subprocess
import sys

import pytest

from simbench.leaderboard import COLUMNS


def simbench(*args: str, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "simbench.cli", *args], capture_output=True, text=True, env=env)


def test_unknown_agent_exits_2_with_valid_names():
    result = simbench("run", "--agent", "nope", "--scenario", "merge")
    assert result.returncode == 2
    assert "unknown agent 'nope'" in result.stderr and "pdm-closed" in result.stderr
    assert "Traceback" not in result.stderr


def test_unknown_scenario_exits_2_with_valid_names():
    result = simbench("run", "--agent", "idm", "--scenario", "nope")
    assert result.returncode == 2
    assert "unknown scenario 'nope'" in result.stderr and "roundabout" in result.stderr


def test_malformed_scenario_names_file_and_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nbackend: highway\nmap: merge\nduration_s: -3\n")
    result = simbench("run", "--agent", "idm", "--scenario", str(bad))
    assert result.returncode == 2
    assert str(bad) in result.stderr and "duration_s" in result.stderr


def test_unknown_key_is_rejected(tmp_path):
    bad = tmp_path / "typo.yaml"
    bad.write_text("name: x\nbackend: highway\nmap: merge\nduraton_s: 3\n")
    result = simbench("run", "--agent", "idm", "--scenario", str(bad))
    assert result.returncode == 2 and "duraton_s" in result.stderr


@pytest.mark.parametrize("args", [["--episodes", "0"], ["--workers", "0"], ["--executor", "threads"]])
def test_bad_cli_values_exit_2(args):
    result = simbench("run", "--agent", "idm", "--scenario", "merge", *args)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr


def test_leaderboard_of_missing_file_exits_2(tmp_path):
    result = simbench("leaderboard", str(tmp_path / "none.jsonl"))
    assert result.returncode == 2 and "not found" in result.stderr


def test_run_then_leaderboard_csv(tmp_path, monkeypatch):
    import os

    env = dict(os.environ, SIMBENCH_CACHE=str(tmp_path / "cache"))
    out = tmp_path / "results.jsonl"
    result = simbench(
        "run",
        "--agent",
        "constant-velocity",
        "--scenario",
        "tests/data/merge-short.yaml",
        "--episodes",
        "2",
        "--out",
        str(out),
        env=env,
    )
    assert result.returncode == 0, result.stderr
    assert len(out.read_text().splitlines()) == 2
    table = tmp_path / "board.csv"
    result = simbench("leaderboard", str(out), "--csv", str(table), env=env)
    assert result.returncode == 0, result.stderr
    rows = list(csv.DictReader(table.open()))
    assert list(rows[0])[: len(COLUMNS)] == COLUMNS
    assert rows[0]["agent"] == "constant-velocity" and rows[0]["episodes"] == "2"
    markdown = tmp_path / "board.md"
    assert simbench("leaderboard", str(out), "--markdown", str(markdown), env=env).returncode == 0
    lines = markdown.read_text().splitlines()
    assert (
        lines[0].startswith("| agent | scenario | episodes") and "| constant-velocity | merge-short | 2 |" in lines[2]
    )


def test_truncated_last_line_is_dropped_with_warning(tmp_path):
    import json
    import warnings

    from simbench.leaderboard import read_results

    path = tmp_path / "r.jsonl"
    record = {"agent": "a", "scenario": "s", "seed": 0, "pdms": 0.5}
    path.write_text(json.dumps(record) + "\n" + json.dumps(record | {"seed": 1})[:20])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        records = read_results([path])
    assert len(records) == 1 and any("truncated" in str(w.message) for w in caught)


def test_help_is_fast():
    import time

    started = time.perf_counter()
    assert simbench("--help").returncode == 0
    assert time.perf_counter() - started < 10  # generous here; benchmarks/ measures the real number


@pytest.mark.parametrize(
    "args, message",
    [
        (["--mode", "sideways"], "unknown mode 'sideways'"),
        (["--traffic", "frozen"], "unknown traffic 'frozen'"),
        (["--mode", "open-loop", "--traffic", "reactive"], "goes with --traffic replay only"),
        (["--agent", "ppo", "--mode", "open-loop"], "returns controls, not plans"),
    ],
)
@pytest.mark.parametrize("command", ["run", "render"])
def test_a_setting_mistake_exits_2(command, args, message, tmp_path):
    """render plays an episode in the setting that run would: the same options, refused the same way."""
    out = ["--out", str(tmp_path / "ep.gif")] if command == "render" else []
    result = simbench(command, "--agent", "idm", "--scenario", "merge", *out, *args)
    assert result.returncode == 2 and message in result.stderr
    assert "Traceback" not in result.stderr


def test_resume_never_counts_another_setting_as_done(tmp_path):
    import json
    import os

    env = dict(os.environ, SIMBENCH_CACHE=str(tmp_path / "cache"))
    out = tmp_path / "results.jsonl"
    run = ["run", "--agent", "constant-velocity", "--scenario", "tests/data/merge-short.yaml", "--episodes", "1"]
    run += ["--executor", "serial", "--out", str(out)]
    assert simbench(*run, env=env).returncode == 0
    result = simbench(*run, "--traffic", "replay", "--resume", env=env)
    assert result.returncode == 0, result.stderr
    assert "skipping 0 episodes" in result.stderr and "replay" in result.stderr  # the summary shows the setting
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert [(r["seed"], r["traffic"]) for r in records] == [(0, "reactive"), (0, "replay")]
    result = simbench(*run, "--traffic", "replay", "--resume", env=env)
    assert "skipping 1 episodes" in result.stderr and len(out.read_text().splitlines()) == 2
