# Student ablation row "gen-rl": KD off, generative module on, RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/gen-rl.yaml
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-gen-rl.safetensors
run_dir: runs/ablations/gen-rl
distill:
  kd_weight: 0.0             # the teacher gives only the vocabulary
