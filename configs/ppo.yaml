# PPO baseline (agents/ppo.py): `simbench train ppo --config configs/ppo.yaml`.
# Writes agents/weights/ppo.safetensors, ppo-obs.safetensors, ppo.json and ppo-log.csv.
scenarios: [merge]          # env k trains on scenarios[k % len(scenarios)]
total_timesteps: 16384      # env steps (one step = one 0.5 s replanning period)
n_envs: 2
vec_env: subproc            # subproc (one process per env) | dummy (all in this process)
seed: 0
clip_obs: 10.0
progress_bar: true
policy:
  net_arch: [64, 64]
  activation: Tanh
  log_std_init: -2.0        # std 0.14 of the [-1, 1] action: exploration that stays on the road
ppo:
  learning_rate: 0.0003
  n_steps: 512              # per env: 1024 samples per update
  batch_size: 128
  n_epochs: 10
  gamma: 0.97
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
out: agents/weights
