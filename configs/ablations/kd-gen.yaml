# Student ablation row "kd-gen": KD on, generative module on, RL off (see base.yaml).
# Train: simbench train student -c configs/ablations/kd-gen.yaml
extends: base.yaml
output: agents/weights/student-abl-kd-gen.safetensors
run_dir: runs/ablations/kd-gen
loss:
  rl_weight: 0.0
