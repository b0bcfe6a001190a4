# Student ablation row "no-hungarian": agent query i takes the i-th nearest agent (a fixed assignment) instead of
# the Hungarian matching; all else as the full row (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/no-hungarian.yaml
# Not trained yet, so not a registered agent: after training, play it with
# SIMBENCH_STUDENT_WEIGHTS=agents/weights/student-abl-no-hungarian.safetensors simbench run --agent student ...
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-no-hungarian.safetensors
run_dir: runs/ablations/no-hungarian
distill:
  hungarian: false
