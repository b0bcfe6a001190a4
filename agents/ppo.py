"""PPO baseline: stable-baselines3 PPO on the Gymnasium env (structured observation, control actions).

The policy outputs (accel, steer) in [-1, 1]^2, scaled to ACCEL_RANGE and +-MAX_STEER and held for one
replanning period.  The steering range is far below the vehicle's 0.6 rad: at highway speed a few
hundredths of a radian already change lanes, so a narrow range makes early exploration stay on the road.

Weights ship as a safetensors state_dict plus a JSON of the architecture, the action scaling and the
observation normalisation (VecNormalize's running mean / variance), so loading them runs no pickle:
the agent rebuilds the SB3 policy from the env's spaces and calls ``load_state_dict``.
torch and stable-baselines3 are imported inside functions so that ``simbench --help`` stays fast.
"""

from __future__ import annotations

import functools
import importlib.util
import json
import time
from importlib import resources
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from simbench.agent import Agent, AgentInput
from simbench.control import Control
from simbench.errors import UserError, make_folder

WEIGHTS = Path(str(resources.files("agents") / "weights" / "ppo.safetensors"))  # shipped as package data
ACCEL_RANGE = (-5.0, 2.0)  # m/s^2; the top is inside the comfort bound (2.4)
MAX_STEER = 0.05  # rad
NORMALISED_KEYS = ("agents", "lanes", "status")  # the Box parts of the observation; masks and command stay raw
CONFIG_KEYS = {
    "scenarios",
    "total_timesteps",
    "n_envs",
    "vec_env",
    "seed",
    "ppo",
    "policy",
    "clip_obs",
    "progress_bar",
    "out",
}


class ScaledControl(gym.ActionWrapper):
    """Maps the policy's [-1, 1]^2 action to the env's (accel, steer) control (see to_control)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def action(self, action: np.ndarray) -> np.ndarray:
        return np.asarray(to_control(action), np.float32)


def to_control(action: np.ndarray) -> tuple[float, float]:
    """Piecewise-linear in acceleration so that the untrained policy's zero action keeps the speed."""
    a = np.clip(np.asarray(action, np.float64), -1.0, 1.0)
    low, high = ACCEL_RANGE
    return float(a[0] * (high if a[0] > 0 else -low)), float(a[1] * MAX_STEER)


def _make_env(scenario: str) -> gym.Env:
    from simbench.envs import SimbenchEnv

    return ScaledControl(SimbenchEnv(scenario, observation="structured", action="control"))


def _policy(metadata: dict[str, Any]):
    """The SB3 policy network described by a weights JSON (on the env's own spaces)."""
    import torch
    from stable_baselines3.common.policies import MultiInputActorCriticPolicy

    from simbench.envs import structured_space

    return MultiInputActorCriticPolicy(
        structured_space(),
        gym.spaces.Box(-1.0, 1.0, (2,), np.float32),
        lr_schedule=lambda _: 0.0,
        net_arch=dict(pi=metadata["net_arch"], vf=metadata["net_arch"]),
        activation_fn=getattr(torch.nn, metadata["activation"]),
        log_std_init=metadata["log_std_init"],
    )


def load_policy(path: str | Path = WEIGHTS) -> tuple[Any, dict[str, Any], dict[str, np.ndarray]]:
    """Policy, metadata and normalisation statistics from `path` (.safetensors) and its .json; no pickle."""
    from safetensors.numpy import load_file as load_numpy
    from safetensors.torch import load_file

    path = Path(path)
    if not path.exists():
        raise UserError(f"PPO weights not found: {path} (train them with `simbench train ppo -c configs/ppo.yaml`)")
    metadata = json.loads(path.with_suffix(".json").read_text())
    policy = _policy(metadata)
    policy.load_state_dict(load_file(path))
    policy.set_training_mode(False)
    stats = load_numpy(path.with_name(path.stem + "-obs.safetensors"))
    return policy, metadata, stats


def normalise(obs: dict[str, Any], stats: dict[str, np.ndarray], clip: float, epsilon: float) -> dict[str, Any]:
    """VecNormalize's observation transform with stored statistics."""
    out = dict(obs)
    for key in NORMALISED_KEYS:
        scaled = (obs[key] - stats[f"{key}.mean"]) / np.sqrt(stats[f"{key}.var"] + epsilon)
        out[key] = np.clip(scaled, -clip, clip).astype(np.float32)
    return out


class PPOAgent(Agent):
    """The shipped PPO policy, acting deterministically (the mean action)."""

    name = "ppo"
    inputs = frozenset({"structured", "status"})

    def __init__(self, weights: str | Path = WEIGHTS) -> None:
        self.weights = Path(weights)
        self._policy = None

    def reset(self, scenario, seed: int) -> None:
        if self._policy is None:
            self._policy, self._meta, self._stats = load_policy(self.weights)

    def act(self, observation: AgentInput) -> Control:
        import torch

        from simbench.envs import structured_dict

        obs = normalise(
            structured_dict(observation.structured), self._stats, self._meta["clip_obs"], self._meta["epsilon"]
        )
        with torch.no_grad():
            action, _ = self._policy.predict(obs, deterministic=True)
        return Control(*to_control(action))


def _read_config(config_path: Path) -> dict[str, Any]:
    try:
        config = yaml.safe_load(Path(config_path).read_text()) or {}
    except yaml.YAMLError as error:
        raise UserError(f"{config_path}: not valid YAML: {error}") from None
    unknown = set(config) - CONFIG_KEYS
    if unknown:
        raise UserError(f"{config_path}: unknown keys {sorted(unknown)}; valid: {sorted(CONFIG_KEYS)}")
    for key in ("scenarios", "total_timesteps"):
        if key not in config:
            raise UserError(f"{config_path}: missing '{key}'")
    if config.get("vec_env", "subproc") not in ("subproc", "dummy"):
        raise UserError(f"{config_path}: vec_env must be 'subproc' or 'dummy'")
    return config


def train(config_path: Path, out_dir: Path | None) -> None:
    """`simbench train ppo`: PPO on vectorised envs; writes ppo.safetensors, ppo-obs.safetensors, ppo.json,
    ppo-log.csv (SB3's training log) into out_dir or the recipe's `out`."""
    import stable_baselines3
    import torch
    from safetensors.numpy import save_file as save_numpy
    from safetensors.torch import save_file
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import CSVOutputFormat, Logger
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor, VecNormalize

    from simbench.scenario import load_scenario

    config = _read_config(config_path)
    progress_bar = bool(config.get("progress_bar", True))
    if progress_bar and importlib.util.find_spec("tqdm") is None:
        raise UserError(
            f"{config_path}: field 'progress_bar': needs tqdm: pip install 'simbench[progress]', or set it false"
        )
    torch.set_num_threads(1)  # the net is small: more threads only contend with the env workers for the cores
    scenarios = list(config["scenarios"])
    for scenario in scenarios:
        load_scenario(scenario)  # a bad name fails here, with the valid names
    out = Path(out_dir or config.get("out", "agents/weights"))
    make_folder(out, "--out")
    n_envs, seed = int(config.get("n_envs", 2)), int(config.get("seed", 0))
    factories = [functools.partial(_make_env, scenarios[k % len(scenarios)]) for k in range(n_envs)]
    vec_cls = SubprocVecEnv if config.get("vec_env", "subproc") == "subproc" else DummyVecEnv
    clip_obs = float(config.get("clip_obs", 10.0))
    env = VecNormalize(VecMonitor(vec_cls(factories)), norm_obs_keys=list(NORMALISED_KEYS), clip_obs=clip_obs)
    env.seed(seed)
    policy_config = {"net_arch": [64, 64], "activation": "Tanh", "log_std_init": -2.0, **config.get("policy", {})}
    model = PPO(
        "MultiInputPolicy",
        env,
        seed=seed,
        device="cpu",
        verbose=0,
        policy_kwargs=dict(
            net_arch=dict(pi=policy_config["net_arch"], vf=policy_config["net_arch"]),
            activation_fn=getattr(torch.nn, policy_config["activation"]),
            log_std_init=policy_config["log_std_init"],
        ),
        **config.get("ppo", {}),
    )
    model.set_logger(Logger(folder=None, output_formats=[CSVOutputFormat(str(out / "ppo-log.csv"))]))
    started = time.perf_counter()
    try:
        model.learn(total_timesteps=int(config["total_timesteps"]), progress_bar=progress_bar)
    finally:
        env.close()
    wall_s = time.perf_counter() - started
    save_file({k: v.contiguous() for k, v in model.policy.state_dict().items()}, out / "ppo.safetensors")
    stats = {}
    for key in NORMALISED_KEYS:
        stats[f"{key}.mean"] = env.obs_rms[key].mean.astype(np.float32)
        stats[f"{key}.var"] = env.obs_rms[key].var.astype(np.float32)
    save_numpy(stats, out / "ppo-obs.safetensors")
    metadata = {
        **policy_config,
        "clip_obs": clip_obs,
        "epsilon": float(env.epsilon),
        "accel_range": list(ACCEL_RANGE),
        "max_steer": MAX_STEER,
        "scenarios": scenarios,
        "total_timesteps": int(model.num_timesteps),
        "n_envs": n_envs,
        "vec_env": vec_cls.__name__,
        "seed": seed,
        "ppo": config.get("ppo", {}),
        "train_wall_s": round(wall_s, 1),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
    }
    (out / "ppo.json").write_text(json.dumps(metadata, indent=2) + "\n")
    print(f"trained {model.num_timesteps} timesteps in {wall_s:.0f} s; wrote {out / 'ppo.safetensors'}")
