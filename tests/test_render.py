"""Rendering: animations from a saved trace (no simulation), the CLI's user errors, mode shading weights."""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys

import imageio.v2 as imageio
import numpy as np
import pytest

from simbench.render import EXPERT_PLAN, FrameRenderer, RenderConfig, mode_weights, render_trace
from simbench.runner import Job, reference_log, run_episode, trace_path
from simbench.scenario import load_scenario
from simbench.trace import Trace

SHORT = "tests/data/merge-short.yaml"
OPEN_LOOP = ("open-loop", "replay")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One cache for the module: the reference's episode of seed 0 is also the log that replay plays."""
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def trace_file(tmp_path_factory, cache):
    root = tmp_path_factory.mktemp("traces")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SIMBENCH_CACHE", str(cache))
        record = run_episode(Job("pdm-closed", SHORT, 0), save_traces=str(root))
    assert record["failure"] is None
    return trace_path(root, "pdm-closed", "merge-short", 0)


@pytest.fixture(scope="module")
def open_loop(tmp_path_factory, cache, trace_file) -> tuple[Trace, Trace]:
    """(constant-velocity's open-loop trace on seed 0, the log it moved along)."""
    root = tmp_path_factory.mktemp("open-loop")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SIMBENCH_CACHE", str(cache))
        record = run_episode(Job("constant-velocity", SHORT, 0, *OPEN_LOOP), save_traces=str(root))
        log = reference_log(load_scenario(SHORT), 0)
    assert record["failure"] is None
    return Trace.load(trace_path(root, "constant-velocity", "merge-short", 0, *OPEN_LOOP)), log


def test_gif_from_a_saved_trace_has_one_frame_per_kept_step(trace_file, tmp_path, monkeypatch):
    trace = Trace.load(trace_file)
    assert trace.plan_modes is not None and "score" in trace.meta  # what the renderer draws and prints
    monkeypatch.setattr("simbench.runner.EpisodeRunner.run", lambda *a: pytest.fail("rendering ran the simulator"))
    out = tmp_path / "ep.gif"
    frames = render_trace(trace, out, RenderConfig(size=256, every=2))
    assert frames == math.ceil(len(trace) / 2)
    images = imageio.mimread(out)
    assert len(images) == frames and images[0].shape[:2] == (256, 256)
    assert np.std(images[-1][..., :3]) > 10  # something is drawn


def test_an_open_loop_trace_keeps_the_experts_plans_and_each_plans_scores(open_loop):
    trace, log = open_loop
    expert = dict(zip(log.plan_steps.tolist(), log.plan_poses))
    np.testing.assert_array_equal(trace.plan_expert_poses, [expert[step] for step in trace.plan_steps.tolist()])
    table = trace.meta["plan_scores"]
    assert all(len(values) == len(trace.plan_steps) for values in table.values())
    # NAVSIM's two-frame EC: none for the first plan, nor for the last, whose rollout the log's end cuts to 0.5 s
    assert table["ec"][0] is None and table["ec"][-1] is None and set(table["ec"][1:-1]) <= {0.0, 1.0}
    assert trace.meta["score"]["ec"] == pytest.approx(np.mean(table["ec"][1:-1]))
    assert trace.meta["score"]["pdms"] == pytest.approx(np.mean(table["pdms"]))


def _expert_pixels(image: np.ndarray) -> int:
    return int((np.abs(image.astype(int) - EXPERT_PLAN).max(axis=-1) < 10).sum())


def test_open_loop_frames_draw_the_experts_plan_and_the_plans_scores(open_loop):
    trace, _ = open_loop
    step = int(trace.plan_steps[3])
    renderer = FrameRenderer(trace, RenderConfig(size=256))
    assert _expert_pixels(renderer.frame(step)) > 20
    without = dataclasses.replace(trace, plan_expert_poses=None)
    assert _expert_pixels(FrameRenderer(without, RenderConfig(size=256)).frame(step)) == 0
    lines = renderer._plan_scores(step)
    table = trace.meta["plan_scores"]
    assert lines[0].startswith("plan 4,") and f"PDMS {table['pdms'][3]:.2f}" in lines[0]
    assert f"{table['l2_3s'][3]:.2f} m" in lines[1]


def test_an_open_loop_trace_without_its_scores_shows_none(open_loop):
    """Re-scoring it as a closed-loop episode would score the logged expert's drive, not the agent's plans."""
    trace, _ = open_loop
    bare = dataclasses.replace(trace, meta={k: v for k, v in trace.meta.items() if k != "score"})
    assert FrameRenderer(bare).scores == {}


def test_mp4_writer_works_offline(trace_file, tmp_path):
    out = tmp_path / "ep.mp4"
    render_trace(Trace.load(trace_file), out, RenderConfig(size=128, every=10))
    assert out.stat().st_size > 1000


def cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "simbench.cli", *args], capture_output=True, text=True, env=env)


@pytest.mark.parametrize("setting", [["--traffic", "replay"], ["--mode", "open-loop"]])
def test_render_cli_plays_an_episode_in_another_setting(setting, cache, trace_file, tmp_path):
    out = tmp_path / "ep.gif"
    args = ["render", "--agent", "constant-velocity", "--scenario", SHORT, "--out", str(out), "--every", "10"]
    result = cli(*args, *setting, env=dict(os.environ, SIMBENCH_CACHE=str(cache)))
    assert result.returncode == 0, result.stderr
    assert len(imageio.mimread(out)) > 1


def test_render_cli_from_trace(trace_file, tmp_path):
    result = cli("render", "--trace", str(trace_file), "--out", str(tmp_path / "ep.gif"), "--every", "5")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "ep.gif").stat().st_size > 0


WITHOUT_FFMPEG = "import sys; sys.modules['imageio_ffmpeg'] = None; from simbench.cli import main; main()"


@pytest.mark.parametrize("suffix, code", [(".mp4", 2), (".gif", 0)])
def test_without_the_video_extra_mp4_names_the_extra_and_gif_still_works(trace_file, tmp_path, suffix, code):
    out = tmp_path / f"ep{suffix}"
    args = ["render", "--trace", str(trace_file), "--out", str(out), "--every", "10"]
    result = subprocess.run([sys.executable, "-c", WITHOUT_FFMPEG, *args], capture_output=True, text=True)
    assert result.returncode == code, result.stderr
    assert out.exists() == (code == 0)
    if code:
        assert "pip install 'simbench[video]'" in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    "args, message",
    [
        (["--trace", "missing.npz", "--out", "ep.gif"], "trace file not found"),
        (["--trace", "missing.npz", "--out", "ep.avi"], "must end in .gif or .mp4"),
        (["--out", "ep.gif"], "either --trace"),
        (["--trace", "x.npz", "--agent", "idm", "--out", "ep.gif"], "either --trace"),
        (["--trace", "x.npz", "--mode", "open-loop", "--out", "ep.gif"], "go with --agent"),
    ],
)
def test_render_cli_user_errors_exit_2(args, message):
    result = cli("render", *args)
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr


def test_mode_weights_keep_probabilities_and_softmax_logits():
    np.testing.assert_allclose(mode_weights(np.array([0.2, 0.8, np.nan])), [0.2, 0.8, 0.0])
    logits = mode_weights(np.array([0.0, 2.0]))
    np.testing.assert_allclose(logits, np.exp([0.0, 2.0]) / np.exp([0.0, 2.0]).sum())
