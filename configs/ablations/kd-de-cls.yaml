# Student ablation row "kd-de-cls": distillation by L_de + L_cls only; generative module and RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd-de-cls.yaml
# Play it: simbench run --agent student-abl-kd-de-cls ...
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd-de-cls.safetensors
run_dir: runs/ablations/kd-de-cls
distill:
  instance_weight: 0.0
