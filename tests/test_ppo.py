"""PPO baseline: the shipped weights load without any pickle and drive; `simbench train ppo` runs end to end."""

from __future__ import annotations

import pickle
import subprocess
import sys

import pytest
import torch
import yaml

from agents.ppo import WEIGHTS, PPOAgent
from simbench.control import Control
from simbench.runner import EpisodeRunner
from simbench.scenario import load_scenario

SHORT = "tests/data/merge-short.yaml"


@pytest.fixture
def no_pickle(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the PPO loader must not unpickle anything")

    class RefusingUnpickler(pickle.Unpickler):  # a class still, since libraries subclass it at import
        load = refuse

    for target, name in [(torch, "load"), (pickle, "load"), (pickle, "loads")]:
        monkeypatch.setattr(target, name, refuse)
    monkeypatch.setattr(pickle, "Unpickler", RefusingUnpickler)


def play(agent: PPOAgent) -> dict:
    trace = EpisodeRunner(agent, load_scenario(SHORT)).run(0, {"agent": "ppo"})
    assert trace.meta["failure"] is None, trace.meta["failure"]
    return trace.meta


def test_shipped_weights_load_without_pickle_and_drive(no_pickle):
    assert WEIGHTS.exists() and WEIGHTS.stat().st_size < 8_000_000
    meta = play(PPOAgent())
    assert meta["termination"] in ("route_completed", "time_limit", "at_fault_collision")


def test_agent_returns_a_control(no_pickle):
    from simbench.runner import ClosedLoop

    agent = PPOAgent()
    spec = load_scenario(SHORT)
    agent.reset(spec, 0)
    loop = ClosedLoop(spec, agent.inputs)
    loop.reset(0)
    assert isinstance(agent.act(loop.observe()), Control)


def test_tiny_training_run_writes_loadable_weights(tmp_path, no_pickle):
    config = yaml.safe_load(open("configs/ppo.yaml"))
    config.update(scenarios=[SHORT], total_timesteps=256, n_envs=1, vec_env="dummy", progress_bar=False)
    config["ppo"].update(n_steps=128, batch_size=64, n_epochs=1)
    path = tmp_path / "ppo.yaml"
    path.write_text(yaml.safe_dump(config))
    result = subprocess.run(
        [sys.executable, "-m", "simbench.cli", "train", "ppo", "--config", str(path), "--out", str(tmp_path / "w")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert len((tmp_path / "w" / "ppo-log.csv").read_text().splitlines()) == 3  # header + 2 updates
    play(PPOAgent(tmp_path / "w" / "ppo.safetensors"))


def test_unknown_config_key_is_a_user_error(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("scenarios: [merge]\ntotal_timesteps: 10\nlearning_rat: 1\n")
    result = subprocess.run(
        [sys.executable, "-m", "simbench.cli", "train", "ppo", "--config", str(path)], capture_output=True, text=True
    )
    assert result.returncode == 2 and "learning_rat" in result.stderr


def test_progress_bar_without_tqdm_names_the_extra(tmp_path):
    path = tmp_path / "ppo.yaml"
    path.write_text("scenarios: [merge]\ntotal_timesteps: 10\nprogress_bar: true\n")
    code = "import sys; sys.modules['tqdm'] = None; from simbench.cli import main; main()"
    result = subprocess.run(
        [sys.executable, "-c", code, "train", "ppo", "--config", str(path), "--out", str(tmp_path / "w")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "progress_bar" in result.stderr, result.stderr
    assert "pip install 'simbench[progress]'" in result.stderr and "Traceback" not in result.stderr


def test_several_sumo_envs_in_one_process_are_refused_before_training(tmp_path):
    path = tmp_path / "ppo.yaml"
    path.write_text("scenarios: [sumo-merge]\ntotal_timesteps: 10\nn_envs: 2\nvec_env: dummy\nprogress_bar: false\n")
    result = subprocess.run(
        [sys.executable, "-m", "simbench", "train", "ppo", "--config", str(path), "--out", str(tmp_path / "w")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "field 'vec_env'" in result.stderr and "SubprocVecEnv" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "w").exists()
