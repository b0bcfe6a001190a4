# Student ablation row "kd-en-de": distillation by L_en + L_de only; generative module and RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd-en-de.yaml
# Play it: simbench run --agent student-abl-kd-en-de ...
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd-en-de.safetensors
run_dir: runs/ablations/kd-en-de
distill:
  classification_weight: 0.0
