# The imitation arm of the round-16 recipe, shipped as `student-il` until the lateral weights. It is
# configs/student-round16.yaml (the same network, perception losses, schedule, seeds, raster and data budget, each
# with its comment; it drives its own rounds) with distillation, the generative module and RL status optimisation
# switched off; the teacher gives only the 18-mode vocabulary. The base of configs/student-il.yaml (shipped) and of
# its seed-1 twin. Not shipped: the weights stay in run_dir.
# Train: simbench train student -c configs/student-il-round16.yaml
extends: student-round16.yaml
output: runs/student-il-round16/student-il.safetensors
run_dir: runs/student-il-round16  # round data, checkpoints, log.csv: a rerun resumes from here
model:
  generative: false
loss:
  rl_weight: 0.0
distill:
  kd_weight: 0.0              # off; over L_en + L_de + L_cls
  generative_weight: 0.0
