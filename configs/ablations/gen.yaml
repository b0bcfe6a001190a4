# Student ablation row "gen": KD off, generative module on, RL off (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/gen.yaml
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-gen.safetensors
run_dir: runs/ablations/gen
distill:
  kd_weight: 0.0             # the teacher gives only the vocabulary
loss:
  rl_weight: 0.0
