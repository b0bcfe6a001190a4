# Ablation of `teacher-bc`, round 0 of configs/teacher.yaml (the teacher before DAgger) (no-recovery). Train: simbench train teacher -c configs/teacher-no-recovery.yaml
# Data: data/v2, the folder of round 0 of configs/teacher.yaml:
#   simbench collect -s highway -s merge -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 0 --noise 0.3 --workers 2 --out data/v2
data: data/v2
output: agents/weights/teacher-no-recovery.safetensors
run_dir: runs/teacher-no-recovery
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
  classification: kl      # kl (0.9 / 0.05 soft labels) | focal (hard labels)
  rl_weight: 1.0          # 0 = no RL status optimisation
  gamma: 0.95
  speed_range: [0.0, 30.0]
recovery_data: false   # ablation: drop the episodes with control noise
