# Ego-status-only baseline on the teacher's data. Train: simbench train ego-mlp -c configs/ego-mlp.yaml
data: data/v2
output: agents/weights/ego-mlp.safetensors
run_dir: runs/ego-mlp
seed: 0
epochs: 30
batch_size: 64
lr: 0.001
hidden: 128
validation_share: 0.1
