# Student ablation row "kd-rl": KD on, generative module off, RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd-rl.yaml
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd-rl.safetensors
run_dir: runs/ablations/kd-rl
model:
  generative: false
