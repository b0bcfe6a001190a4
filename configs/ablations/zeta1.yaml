# Student ablation row "zeta1": the generative module's training noise at zeta = 1.0 instead of 0.5; all else as
# the full row (see kd-gen-rl.yaml). Train: simbench train student -c configs/ablations/zeta1.yaml
# Play it: simbench run --agent student-abl-zeta1 ...
extends: kd-gen-rl.yaml
output: agents/weights/student-abl-zeta1.safetensors
run_dir: runs/ablations/zeta1
model:
  zeta: 1.0
