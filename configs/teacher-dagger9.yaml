# DistillDrive teacher after nine DAgger rounds. Train: simbench train teacher -c configs/teacher-dagger9.yaml
# Fine-tunes round 8 (its weights and vocabulary) for 3 epochs at a lower learning rate on all the data so
# far, as rounds 6-8 did. New in round 9: the crossings' training shards are repeated (oversample), so that
# their rare decisions (slow down for the car from the side) weigh more against the motorway's many frames.
# On the validation seeds this round scored 0.811 with it and 0.799 without (within the noise; README).
# DAgger round 9, driven by the round-8 teacher (configs/teacher-dagger8.yaml):
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger8.safetensors simbench collect -s highway -s merge \
#         -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 360 --driver teacher --workers 2 --out data/v2-dagger9
data: [data/v2, data/v2-dagger, data/v2-dagger2, data/v2-dagger3, data/v2-dagger4, data/v2-dagger5, data/v2-dagger6, data/v2-dagger7, data/v2-dagger8, data/v2-dagger9]   # each folder split on its own
oversample: {intersection: 3, sumo-intersection: 2}   # training shards of these scenarios repeated
init: agents/weights/teacher-dagger8.safetensors   # paths are relative to the current folder (the checkout root)
output: agents/weights/teacher-dagger9.safetensors
run_dir: runs/teacher-dagger9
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
