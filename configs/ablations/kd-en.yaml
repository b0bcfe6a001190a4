# Student ablation row "kd-en": distillation by L_en only; generative module and RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd-en.yaml
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd-en.safetensors
run_dir: runs/ablations/kd-en
distill:
  decoder_weight: 0.0
  classification_weight: 0.0
