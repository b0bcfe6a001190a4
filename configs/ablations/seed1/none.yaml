# The ablation row "none" with training seed 1 (the same data, schedule and terms; another initialisation and batch
# order): how far a row moves with the training seed alone. Not shipped as an agent; play it with
# SIMBENCH_STUDENT_WEIGHTS=runs/ablations/seed1/none/student.safetensors simbench run --agent student ...
# Train: simbench train student -c configs/ablations/seed1/none.yaml
extends: ../none.yaml
seed: 1
output: runs/ablations/seed1/none/student.safetensors
run_dir: runs/ablations/seed1/none
