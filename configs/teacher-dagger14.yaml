# DistillDrive teacher after fourteen DAgger rounds (shipped as `teacher` until round 15). Train: simbench train teacher -c configs/teacher-dagger14.yaml
# Fine-tunes round 13 (its weights and vocabulary) for 2 epochs at a lower learning rate on all the data so far,
# with the crossings' and the roundabout's shards repeated and the braking frames weighted 4 times, as in round 13.
# New in round 14: the observations mark yellow lights as well as red ones (commit 472038e; the expert stops for
# both), and every folder's sumo-intersection shards were collected with that code, each by its round's driver.
# The data of rounds 0-13: configs/teacher-dagger13.yaml. DAgger round 14, driven by the round-13 teacher
# (configs/teacher-dagger13.yaml), and 80 more crossing episodes by the same driver:
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger13.safetensors simbench collect -s highway -s merge \
#         -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 560 --driver teacher --workers 2 --out data/v2-dagger14
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger13.safetensors simbench collect -s intersection \
#         -s sumo-intersection --episodes 80 --seed 600 --driver teacher --workers 2 --out data/v2-dagger14-crossings
data: [data/v2, data/v2-dagger, data/v2-dagger2, data/v2-dagger3, data/v2-dagger4, data/v2-dagger5, data/v2-dagger6, data/v2-dagger7, data/v2-dagger8, data/v2-dagger9, data/v2-dagger10, data/v2-dagger11, data/v2-dagger12, data/v2-dagger13, data/v2-dagger14, data/v2-dagger14-crossings]   # each folder split on its own
oversample: {intersection: 3, sumo-intersection: 2, roundabout: 2}   # training shards of these scenarios repeated
init: agents/weights/teacher-dagger13.safetensors   # paths are relative to the current folder (the checkout root)
output: agents/weights/teacher-dagger14.safetensors
run_dir: runs/teacher-dagger14
seed: 0
epochs: 2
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
  braking_frame_weight: 4.0   # trajectory and mode loss weight of the frames where the expert brakes (1 = none)
