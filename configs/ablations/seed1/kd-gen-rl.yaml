# The ablation row "kd-gen-rl" with training seed 1 (the same data, schedule and terms; another initialisation and batch
# order): how far a row moves with the training seed alone. Not shipped as an agent; play it with
# SIMBENCH_STUDENT_WEIGHTS=runs/ablations/seed1/kd-gen-rl/student.safetensors simbench run --agent student ...
# Train: simbench train student -c configs/ablations/seed1/kd-gen-rl.yaml
extends: ../kd-gen-rl.yaml
seed: 1
output: runs/ablations/seed1/kd-gen-rl/student.safetensors
run_dir: runs/ablations/seed1/kd-gen-rl
