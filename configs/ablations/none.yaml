# Student ablation row "none": KD off, generative module off, RL off (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/none.yaml
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-none.safetensors
run_dir: runs/ablations/none
distill:
  kd_weight: 0.0             # the teacher gives only the vocabulary
model:
  generative: false
loss:
  rl_weight: 0.0
