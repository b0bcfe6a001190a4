# Student ablation row "kd-de": distillation by L_de only; generative module and RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd-de.yaml
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd-de.safetensors
run_dir: runs/ablations/kd-de
distill:
  instance_weight: 0.0
  classification_weight: 0.0
