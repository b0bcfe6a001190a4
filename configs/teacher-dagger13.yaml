# DistillDrive teacher after thirteen DAgger rounds (shipped as `teacher` until round 14). Train: simbench train teacher -c configs/teacher-dagger13.yaml
# Fine-tunes round 12 (its weights and vocabulary) at a lower learning rate on all the data so far, with the
# crossings' and the roundabout's shards repeated and the braking frames weighted 4 times, as in round 12.
# New in round 13: 2 epochs instead of 3, so that the 169,545 training frames (repeats counted) train inside 20 minutes;
# on the validation seeds the 2-epoch run scored as the 3-epoch one. The data of rounds 0-12:
# configs/teacher-dagger12.yaml.
# DAgger round 13, driven by the round-12 teacher (configs/teacher-dagger12.yaml):
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger12.safetensors simbench collect -s highway -s merge \
#         -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 520 --driver teacher --workers 2 --out data/v2-dagger13
data: [data/v2, data/v2-dagger, data/v2-dagger2, data/v2-dagger3, data/v2-dagger4, data/v2-dagger5, data/v2-dagger6, data/v2-dagger7, data/v2-dagger8, data/v2-dagger9, data/v2-dagger10, data/v2-dagger11, data/v2-dagger12, data/v2-dagger13]   # each folder split on its own
oversample: {intersection: 3, sumo-intersection: 2, roundabout: 2}   # training shards of these scenarios repeated
init: agents/weights/teacher-dagger12.safetensors   # paths are relative to the current folder (the checkout root)
output: agents/weights/teacher-dagger13.safetensors
run_dir: runs/teacher-dagger13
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
