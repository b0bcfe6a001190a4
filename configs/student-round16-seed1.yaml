# configs/student-round16.yaml with training seed 1: the second training seed of that recipe, for the spread
# between seeds (README, DistillDrive student results). Not shipped: the weights stay in run_dir.
# Train: simbench train student -c configs/student-round16-seed1.yaml
extends: student-round16.yaml
seed: 1
output: runs/student-round16-seed1/student.safetensors
run_dir: runs/student-round16-seed1
