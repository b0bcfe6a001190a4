# Student ablation row "no-hungarian": agent query i takes the i-th nearest agent (a fixed assignment) instead of
# the Hungarian matching; all else as the full row (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/no-hungarian.yaml
# Play it: simbench run --agent student-abl-no-hungarian ...
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-no-hungarian.safetensors
run_dir: runs/ablations/no-hungarian
distill:
  hungarian: false
