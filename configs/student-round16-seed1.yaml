# configs/student.yaml with training seed 1: the second training seed of the shipped recipe, for the spread
# between seeds (README, DistillDrive student results). Not shipped: the weights stay in run_dir.
# Train: simbench train student -c configs/student-seed1.yaml
extends: student.yaml
seed: 1
output: runs/student-seed1/student.safetensors
run_dir: runs/student-seed1
