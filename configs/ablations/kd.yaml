# Student ablation row "kd": KD on, generative module off, RL off (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd.yaml
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd.safetensors
run_dir: runs/ablations/kd
model:
  generative: false
loss:
  rl_weight: 0.0
