# Student ablation row "rl": KD off, generative module off, RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/rl.yaml
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-rl.safetensors
run_dir: runs/ablations/rl
distill:
  kd_weight: 0.0             # the teacher gives only the vocabulary
model:
  generative: false
