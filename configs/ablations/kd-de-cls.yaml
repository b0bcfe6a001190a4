# Student ablation row "kd-de-cls": distillation by L_de + L_cls only; generative module and RL on (see kd-gen-rl.yaml).
# Train: simbench train student -c configs/ablations/kd-de-cls.yaml
# Not trained yet, so not a registered agent: after training, play it with
# SIMBENCH_STUDENT_WEIGHTS=agents/weights/student-abl-kd-de-cls.safetensors simbench run --agent student ...
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-kd-de-cls.safetensors
run_dir: runs/ablations/kd-de-cls
distill:
  instance_weight: 0.0
