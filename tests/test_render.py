"""Rendering: animations from a saved trace (no simulation), the CLI's user errors, mode shading weights."""

from __future__ import annotations

import math
import subprocess
import sys

import imageio.v2 as imageio
import numpy as np
import pytest

from simbench.render import RenderConfig, mode_weights, render_trace
from simbench.runner import Job, run_episode, trace_path
from simbench.trace import Trace

SHORT = "tests/data/merge-short.yaml"


@pytest.fixture(scope="module")
def trace_file(tmp_path_factory):
    root = tmp_path_factory.mktemp("traces")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SIMBENCH_CACHE", str(root / "cache"))
        record = run_episode(Job("pdm-closed", SHORT, 0), save_traces=str(root))
    assert record["failure"] is None
    return trace_path(root, "pdm-closed", "merge-short", 0)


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


def test_mp4_writer_works_offline(trace_file, tmp_path):
    out = tmp_path / "ep.mp4"
    render_trace(Trace.load(trace_file), out, RenderConfig(size=128, every=10))
    assert out.stat().st_size > 1000


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "simbench.cli", *args], capture_output=True, text=True)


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
    ],
)
def test_render_cli_user_errors_exit_2(args, message):
    result = cli("render", *args)
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr


def test_mode_weights_keep_probabilities_and_softmax_logits():
    np.testing.assert_allclose(mode_weights(np.array([0.2, 0.8, np.nan])), [0.2, 0.8, 0.0])
    logits = mode_weights(np.array([0.0, 2.0]))
    np.testing.assert_allclose(logits, np.exp([0.0, 2.0]) / np.exp([0.0, 2.0]).sum())
