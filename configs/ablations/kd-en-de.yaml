# Student ablation row "kd-en-de": distillation by L_en + L_de only; generative module and RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd-en-de.yaml
# Not trained yet, so not a registered agent: after training, play it with
# SIMBENCH_STUDENT_WEIGHTS=agents/weights/student-abl-kd-en-de.safetensors simbench run --agent student ...
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd-en-de.safetensors
run_dir: runs/ablations/kd-en-de
distill:
  classification_weight: 0.0
