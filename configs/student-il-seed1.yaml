# configs/student-il.yaml with training seed 1: the imitation arm's second training seed (see
# configs/student-round16-seed1.yaml). Train: simbench train student -c configs/student-il-seed1.yaml
extends: student-il.yaml
seed: 1
output: runs/student-il-seed1/student-il.safetensors
run_dir: runs/student-il-seed1
