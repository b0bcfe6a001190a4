# Student ablation row "kd-cls": distillation by L_cls only; generative module and RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd-cls.yaml
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd-cls.safetensors
run_dir: runs/ablations/kd-cls
distill:
  instance_weight: 0.0
  decoder_weight: 0.0
