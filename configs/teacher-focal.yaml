# Ablation of `teacher-bc`, round 0 of configs/teacher.yaml (the teacher before DAgger) (focal). Train: simbench train teacher -c configs/teacher-focal.yaml
# Data: data/v2, the folder of round 0 of configs/teacher.yaml:
#   simbench collect -s highway -s merge -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 0 --noise 0.3 --workers 2 --out data/v2
data: data/v2
output: agents/weights/teacher-focal.safetensors
run_dir: runs/teacher-focal
seed: 0
epochs: 10
batch_size: 64
lr: 0.001
threads: 2
validation_share: 0.1
model:
  dim: 64
  heads: 4
  decoder_layers: 2
loss:
  trajectory_weight: 2.0
  status_weight: 3.0
  classification_weight: 0.5
  classification: focal   # ablation: hard-label focal loss
  rl_weight: 1.0          # 0 = no RL status optimisation
  gamma: 0.95
  speed_range: [0.0, 30.0]
