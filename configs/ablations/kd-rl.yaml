# Student ablation row "kd-rl": KD on, generative module off, RL on (see base.yaml).
# Train: simbench train student -c configs/ablations/kd-rl.yaml
extends: base.yaml
output: agents/weights/student-abl-kd-rl.safetensors
run_dir: runs/ablations/kd-rl
model:
  generative: false
