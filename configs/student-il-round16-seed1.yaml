# configs/student-il-round16.yaml with training seed 1: that imitation arm's second training seed (see
# configs/student-round16-seed1.yaml). Train: simbench train student -c configs/student-il-round16-seed1.yaml
extends: student-il-round16.yaml
seed: 1
output: runs/student-il-round16-seed1/student-il.safetensors
run_dir: runs/student-il-round16-seed1
