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
from typing import Annotated, Any, Literal

import gymnasium as gym
import numpy as np
from pydantic import Field, NonNegativeFloat, NonNegativeInt, PositiveFloat, PositiveInt

from simbench.agent import Agent, AgentInput
from simbench.control import Control
from simbench.errors import UserError, make_folder
from simbench.recipe import Recipe, load_config

WEIGHTS = Path(str(resources.files("agents") / "weights" / "ppo.safetensors"))  # shipped as package data
ACCEL_RANGE = (-5.0, 2.0)  # m/s^2; the top is inside the comfort bound (2.4)
MAX_STEER = 0.05  # rad
NORMALISED_KEYS = ("agents", "lanes", "status")  # the Box parts of the observation; masks and command stay raw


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

    return ScaledControl(SimbenchEnv(scenario, observation="structured", action="control", score=False))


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
    action = "control"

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


class PPOSettings(Recipe):
    """The `ppo` section: stable-baselines3 PPO arguments (those not given keep SB3's defaults)."""

    learning_rate: PositiveFloat = 3e-4
    n_steps: Annotated[int, Field(ge=2)] = 2048  # per env
    batch_size: Annotated[int, Field(ge=2)] = 64
    n_epochs: PositiveInt = 10
    gamma: Annotated[float, Field(ge=0, le=1)] = 0.99
    gae_lambda: Annotated[float, Field(ge=0, le=1)] = 0.95
    clip_range: PositiveFloat = 0.2
    ent_coef: NonNegativeFloat = 0.0
    vf_coef: NonNegativeFloat = 0.5
    max_grad_norm: PositiveFloat = 0.5


class PolicySettings(Recipe):
    net_arch: list[PositiveInt] = [64, 64]
    activation: Literal["Tanh", "ReLU", "ELU", "GELU", "SiLU"] = "Tanh"  # a torch.nn activation
    log_std_init: float = -2.0


class PPORecipe(Recipe):
    """configs/ppo.yaml."""

    scenarios: Annotated[list[str], Field(min_length=1)]  # env k trains on scenarios[k % len(scenarios)]
    total_timesteps: PositiveInt
    n_envs: PositiveInt = 2
    vec_env: Literal["subproc", "dummy"] = "subproc"  # dummy: all envs in this process (highway-env only)
    seed: NonNegativeInt = 0
    clip_obs: PositiveFloat = 10.0
    progress_bar: bool = True
    policy: PolicySettings = PolicySettings()
    ppo: PPOSettings = PPOSettings()
    out: str = "agents/weights"  # relative to the current folder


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

    from simbench.backends import ONE_PER_PROCESS
    from simbench.scenario import load_scenario

    recipe = load_config(PPORecipe, config_path)
    if recipe.progress_bar and importlib.util.find_spec("tqdm") is None:
        raise UserError(
            f"{config_path}: field 'progress_bar': needs tqdm: pip install 'simbench[progress]', or set it false"
        )
    torch.set_num_threads(1)  # the net is small: more threads only contend with the env workers for the cores
    scenarios = recipe.scenarios
    backends = {load_scenario(scenario).backend for scenario in scenarios}  # a bad name fails here
    if recipe.vec_env == "dummy" and recipe.n_envs > 1 and backends & ONE_PER_PROCESS:
        raise UserError(
            f"{config_path}: field 'vec_env': {', '.join(sorted(backends & ONE_PER_PROCESS))} runs one simulation "
            "per process, so n_envs > 1 needs 'subproc' (SubprocVecEnv)"
        )
    out = Path(out_dir or recipe.out)
    make_folder(out, "--out")
    n_envs, seed = recipe.n_envs, recipe.seed
    factories = [functools.partial(_make_env, scenarios[k % len(scenarios)]) for k in range(n_envs)]
    vec_cls = SubprocVecEnv if recipe.vec_env == "subproc" else DummyVecEnv
    clip_obs = recipe.clip_obs
    env = VecNormalize(VecMonitor(vec_cls(factories)), norm_obs_keys=list(NORMALISED_KEYS), clip_obs=clip_obs)
    env.seed(seed)
    policy_config = recipe.policy.model_dump()
    ppo_settings = recipe.ppo.model_dump(exclude_unset=True)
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
        **ppo_settings,
    )
    model.set_logger(Logger(folder=None, output_formats=[CSVOutputFormat(str(out / "ppo-log.csv"))]))
    started = time.perf_counter()
    try:
        model.learn(total_timesteps=recipe.total_timesteps, progress_bar=recipe.progress_bar)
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
        "ppo": ppo_settings,
        "train_wall_s": round(wall_s, 1),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
    }
    (out / "ppo.json").write_text(json.dumps(metadata, indent=2) + "\n")
    print(f"trained {model.num_timesteps} timesteps in {wall_s:.0f} s; wrote {out / 'ppo.safetensors'}")
