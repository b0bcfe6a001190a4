# configs/student-il.yaml with training seed 1: the shipped imitation arm's second training seed.
# Not shipped: the weights stay in run_dir. Train: simbench train student -c configs/student-il-seed1.yaml
extends: student-il.yaml
seed: 1
output: runs/student-il-seed1/student-il.safetensors
run_dir: runs/student-il-seed1
