# DistillDrive teacher after six DAgger rounds (drives the seventh). Train: simbench train teacher -c configs/teacher-dagger6.yaml
# From round 6 on, a round fine-tunes the previous one (its weights and vocabulary) for 3 epochs at a lower
# learning rate on all the data so far, instead of 10 epochs from scratch: a third of the cost, inside the
# 20-minute budget as the data grows. The data of rounds 0-5: configs/teacher-dagger5.yaml.
# DAgger round 6, driven by the round-5 teacher (configs/teacher-dagger5.yaml):
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger5.safetensors simbench collect -s highway -s merge \
#         -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 240 --driver teacher --workers 2 --out data/v2-dagger6
data: [data/v2, data/v2-dagger, data/v2-dagger2, data/v2-dagger3, data/v2-dagger4, data/v2-dagger5, data/v2-dagger6]   # each folder split on its own
init: agents/weights/teacher-dagger5.safetensors   # paths are relative to the current folder (the checkout root)
output: agents/weights/teacher-dagger6.safetensors
run_dir: runs/teacher-dagger6
seed: 0
epochs: 3
batch_size: 64
lr: 0.0003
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
