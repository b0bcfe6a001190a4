# DistillDrive teacher after five DAgger rounds (drives the sixth). Train: simbench train teacher -c configs/teacher-dagger5.yaml
# Data: simbench collect -s highway -s merge -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 0 --noise 0.3 --workers 2 --out data/v2
# DAgger data, driven by `teacher-bc` (configs/teacher-bc.yaml) and labelled by the expert:
#   simbench collect -s highway -s merge -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 40 --driver teacher-bc --workers 2 --out data/v2-dagger
# Second DAgger round, driven by the round-1 teacher (configs/teacher-dagger1.yaml):
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger1.safetensors simbench collect -s highway -s merge \
#         -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 80 --driver teacher --workers 2 --out data/v2-dagger2
# Third DAgger round, driven by the round-2 teacher (configs/teacher-dagger2.yaml):
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger2.safetensors simbench collect -s highway -s merge \
#         -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 120 --driver teacher --workers 2 --out data/v2-dagger3
# Fourth DAgger round, driven by the round-3 teacher (configs/teacher-dagger3.yaml):
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger3.safetensors simbench collect -s highway -s merge \
#         -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 160 --driver teacher --workers 2 --out data/v2-dagger4
# Fifth DAgger round, driven by the round-4 teacher (configs/teacher-dagger4.yaml):
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger4.safetensors simbench collect -s highway -s merge \
#         -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 200 --driver teacher --workers 2 --out data/v2-dagger5
data: [data/v2, data/v2-dagger, data/v2-dagger2, data/v2-dagger3, data/v2-dagger4, data/v2-dagger5]   # each split on its own
output: agents/weights/teacher-dagger5.safetensors   # paths are relative to the current folder (the checkout root)
run_dir: runs/teacher-dagger5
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
