# Student ablation row "kd-en-cls": distillation by L_en + L_cls only; generative module and RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd-en-cls.yaml
# Play it: simbench run --agent student-abl-kd-en-cls ...
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd-en-cls.safetensors
run_dir: runs/ablations/kd-en-cls
distill:
  decoder_weight: 0.0
