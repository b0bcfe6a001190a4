# DistillDrive teacher after ten DAgger rounds. Train: simbench train teacher -c configs/teacher-dagger10.yaml
# Fine-tunes round 9 (its weights and vocabulary) for 3 epochs at a lower learning rate on all the data so
# far, with the crossings' shards repeated as in round 9. The data of rounds 0-9: configs/teacher-dagger9.yaml.
# DAgger round 10, driven by the round-9 teacher (configs/teacher-dagger9.yaml):
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger9.safetensors simbench collect -s highway -s merge \
#         -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 400 --driver teacher --workers 2 --out data/v2-dagger10
data: [data/v2, data/v2-dagger, data/v2-dagger2, data/v2-dagger3, data/v2-dagger4, data/v2-dagger5, data/v2-dagger6, data/v2-dagger7, data/v2-dagger8, data/v2-dagger9, data/v2-dagger10]   # each folder split on its own
oversample: {intersection: 3, sumo-intersection: 2}   # training shards of these scenarios repeated
init: agents/weights/teacher-dagger9.safetensors   # paths are relative to the current folder (the checkout root)
output: agents/weights/teacher-dagger10.safetensors
run_dir: runs/teacher-dagger10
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
