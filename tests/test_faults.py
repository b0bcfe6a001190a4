"""Fault tolerance (issue 5): plan timeouts, killed workers, Ctrl-C, --resume, a truncated results file,
and the same scores from every executor. Episodes use the 6 s merge-short scenario."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from simbench.executors import iter_results
from simbench.runner import Job

SHORT = "tests/data/merge-short.yaml"
T = "tests.agents_for_tests:"
SCORES = ("pdms", "nc", "dac", "ttc", "comfort", "ep", "progress_m", "steps", "termination")


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def _by_agent(records):
    return {r["agent"].removeprefix(T): r for r in records}


def test_hanging_agents_time_out_and_the_run_goes_on():
    """In Python code the in-worker SIGALRM ends the episode; stuck where no signal reaches (C code),
    the parent kills the worker at the hard deadline and a fresh worker takes the next job."""
    jobs = [Job(T + "HangingAgent", SHORT, 0), Job(T + "StuckInCAgent", SHORT, 0)]
    jobs += [Job(T + "StraightAgent", SHORT, seed) for seed in (0, 1)]
    started = time.perf_counter()
    records = list(iter_results(jobs, workers=2, executor="process", plan_timeout=1.0))
    assert time.perf_counter() - started < 40
    assert len(records) == 4
    by_agent = _by_agent(records)
    for name in ("HangingAgent", "StuckInCAgent"):
        record = by_agent[name]
        assert record["failure"].startswith("timeout") and record["termination"] == "failure"
        assert record["pdms"] == 0.0
    assert "killed" in by_agent["StuckInCAgent"]["failure"] and "killed" not in by_agent["HangingAgent"]["failure"]
    healthy = [r for r in records if r["agent"].endswith("StraightAgent")]
    assert sorted(r["seed"] for r in healthy) == [0, 1] and all(r["failure"] is None for r in healthy)


def test_serial_executor_times_out_a_hanging_agent():
    jobs = [Job(T + "HangingAgent", SHORT, 0), Job(T + "StraightAgent", SHORT, 0)]
    hanging, healthy = iter_results(jobs, executor="serial", plan_timeout=0.5)
    assert hanging["failure"].startswith("timeout") and hanging["termination"] == "failure"
    assert healthy["failure"] is None


def test_a_killed_worker_is_retried_once_then_marked_failed():
    jobs = [Job(T + "SelfKillingAgent", SHORT, 0)] + [Job(T + "StraightAgent", SHORT, s) for s in (0, 1, 2)]
    records = list(iter_results(jobs, workers=2, executor="process"))
    assert len(records) == 4  # nothing else is lost
    crashed = [r for r in records if r["agent"].endswith("SelfKillingAgent")]
    assert len(crashed) == 1 and crashed[0]["failure"].startswith("worker_crashed")
    assert "signal 9" in crashed[0]["failure"] and "2 attempts" in crashed[0]["failure"]
    assert crashed[0]["termination"] == "failure" and crashed[0]["pdms"] == 0.0
    assert sorted(r["seed"] for r in records if r["failure"] is None) == [0, 1, 2]


def _cli(*args: str, env: dict | None = None, **kwargs) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "simbench.cli", "run", "--scenario", SHORT, *args]
    return subprocess.run(command, capture_output=True, text=True, env=env, **kwargs)


def _lines(path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_a_retried_episode_scores_as_if_undisturbed(tmp_path):
    """KilledOnceAgent dies on its first attempt of each seed; the retry drives like StraightAgent."""
    env = dict(os.environ, SIMBENCH_TEST_MARKERS=str(tmp_path))
    out = tmp_path / "r.jsonl"
    result = _cli("--agent", T + "KilledOnceAgent", "--episodes", "2", "--workers", "2", "--out", str(out), env=env)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.glob("seed*")) == ["seed0", "seed1"]  # both first attempts died
    killed = {r["seed"]: r for r in _lines(out)}
    assert sorted(killed) == [0, 1] and all(r["failure"] is None for r in killed.values())
    straight = {r["seed"]: r for r in iter_results([Job(T + "StraightAgent", SHORT, s) for s in (0, 1)], 1, "serial")}
    for seed in (0, 1):
        assert all(killed[seed][k] == straight[seed][k] for k in SCORES)


def test_a_collection_survives_crashed_workers(tmp_path, monkeypatch):
    """simbench collect runs in the supervised pool: an episode whose worker dies is retried on a fresh one; one
    that dies in every attempt is reported after the others are collected, and their shards are kept."""
    from simbench.collect import CollectionError, collect

    monkeypatch.setenv("SIMBENCH_TEST_MARKERS", str(tmp_path))  # reaches the workers like every SIMBENCH_ variable
    expert = T + "StraightAgent"
    retried = collect([SHORT], 2, 0, tmp_path / "retried", expert, workers=2, driver=T + "KilledOnceAgent")
    assert sorted(p.name for p in tmp_path.glob("seed*")) == ["seed0", "seed1"]  # both first attempts died
    assert len(retried["shards"]) == 2 and retried["frames"] > 0

    out = tmp_path / "crashed"
    with pytest.raises(CollectionError, match=r"(?s)1 of 3 episodes.*seed 0: worker_crashed.*in 2 attempts"):
        collect([SHORT], 3, 0, out, expert, workers=2, driver=T + "CrashesOnSeedZeroAgent")
    assert sorted(p.name for p in (out / "merge-short").iterdir()) == ["seed1.npz", "seed2.npz"]
    assert not (out / "manifest.json").exists()  # written once every episode has its shard


def test_resume_skips_done_episodes_and_reruns_a_truncated_last_line(tmp_path):
    out = tmp_path / "r.jsonl"
    args = ("--agent", "constant-velocity", "--episodes", "2", "--executor", "serial", "--out", str(out))
    assert _cli(*args).returncode == 0
    first = _lines(out)
    text = out.read_text()
    out.write_text(text[: len(text) - 40])  # as if killed while writing the second record
    result = _cli(*args, "--resume")
    assert result.returncode == 0, result.stderr
    assert "truncated last line" in result.stderr and "skipping 1 episodes" in result.stderr
    second = _lines(out)  # every line parses: the broken tail was cut before appending
    assert [r["seed"] for r in second] == [0, 1]
    assert all(second[1][k] == first[1][k] for k in SCORES)


def test_ctrl_c_stops_cleanly_and_resume_finishes(tmp_path):
    out = tmp_path / "r.jsonl"
    episodes = 8  # four rounds of two: the run goes on well after the first records, even on a busy machine
    args = ["--agent", T + "SlowAgent", "--episodes", str(episodes), "--workers", "2", "--out", str(out)]
    command = [sys.executable, "-m", "simbench.cli", "run", "--scenario", SHORT, *args]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (out.exists() and out.read_text().count("\n") >= 1):
        time.sleep(0.1)
    assert process.poll() is None, "the run ended before the test could interrupt it"
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 130, stderr
    assert "interrupted" in stderr and "--resume" in stderr and "Traceback" not in stderr
    done = _lines(out)  # valid JSONL
    assert 1 <= len(done) < episodes
    result = _cli(*args, "--resume")
    assert result.returncode == 0, result.stderr
    assert f"skipping {len(done)} episodes" in result.stderr
    assert sorted(r["seed"] for r in _lines(out)) == list(range(episodes))


def test_workers_of_a_killed_run_exit_quietly(tmp_path):
    """A run killed from outside (SIGTERM, not Ctrl-C) leaves its workers mid-episode; each must exit
    when it finds the parent gone instead of printing a BrokenPipeError traceback into the terminal."""
    out, log = tmp_path / "r.jsonl", tmp_path / "stderr.txt"
    args = ["--agent", T + "SlowAgent", "--episodes", "4", "--workers", "2", "--out", str(out)]
    command = [sys.executable, "-m", "simbench.cli", "run", "--scenario", SHORT, *args]
    with log.open("w") as stderr:
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=stderr)
    deadline = time.time() + 60
    while time.time() < deadline and not (out.exists() and out.read_text().count("\n") >= 1):
        time.sleep(0.2)
    children = Path(f"/proc/{process.pid}/task/{process.pid}/children").read_text().split()
    assert children, "the run should have worker processes"
    process.terminate()
    process.wait(timeout=30)
    deadline = time.time() + 60  # the workers finish the episode they are playing (6 s at 0.15 s per plan)
    while time.time() < deadline and any(Path(f"/proc/{pid}").exists() for pid in children):
        time.sleep(0.2)
    assert not any(Path(f"/proc/{pid}").exists() for pid in children), "workers outlived their run"
    assert "Traceback" not in log.read_text()


@pytest.mark.parametrize(
    "args, words",
    [
        (["--plan-timeout", "-1"], "--plan-timeout"),
        (["--address", "auto"], "--address is for --executor ray"),
        (["--executor", "dask"], "unknown executor 'dask'"),
    ],
)
def test_bad_run_options_exit_2(tmp_path, args, words):
    result = _cli("--agent", "idm", "--out", str(tmp_path / "r.jsonl"), *args)
    assert result.returncode == 2 and words in result.stderr, result.stderr
    assert "Traceback" not in result.stderr


def test_ray_gives_the_same_scores_as_serial():
    """On a local 2-CPU Ray (~10 s to start). serial == process is tested in test_runner."""
    pytest.importorskip("ray", reason="the ray executor needs ray (pip install 'simbench[ray]'; in the dev extra)")
    jobs = [Job("idm", SHORT, seed) for seed in (0, 1)]
    serial = sorted(iter_results(jobs, executor="serial"), key=lambda r: r["seed"])
    on_ray = sorted(iter_results(jobs, workers=2, executor="ray"), key=lambda r: r["seed"])
    for a, b in zip(serial, on_ray, strict=True):
        assert all(a[k] == b[k] for k in SCORES)
