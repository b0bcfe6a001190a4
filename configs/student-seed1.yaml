# configs/student.yaml with training seed 1: the shipped recipe's second training seed, for the spread between seeds.
# Not shipped: the weights stay in run_dir. Train: simbench train student -c configs/student-seed1.yaml
extends: student.yaml
seed: 1
output: runs/student-seed1/student.safetensors
run_dir: runs/student-seed1
