# Student ablation row "kd-gen": KD on, generative module on, RL off (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd-gen.yaml
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd-gen.safetensors
run_dir: runs/ablations/kd-gen
loss:
  rl_weight: 0.0
