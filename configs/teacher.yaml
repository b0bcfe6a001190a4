# DistillDrive teacher (privileged, structured input) after sixteen DAgger rounds, the shipped `teacher`. Train: simbench train teacher -c configs/teacher.yaml
# Fine-tunes round 15 (its weights and vocabulary) for 1 epoch at a lower learning rate on all the data so far,
# with the crossings' and the roundabout's shards repeated and the braking frames weighted 4 times, as in round 15.
# New in round 16: past-motion dropout (ChauffeurNet). In half of the training frames the decoder sees only the
# current ego frame, not the three before it, so it cannot copy its own past motion. 1 epoch instead of 2 keeps
# the twenty folders inside the 20 minutes.
# The data of rounds 0-15: configs/teacher-dagger15.yaml. DAgger round 16, driven by the round-15 teacher
# (configs/teacher-dagger15.yaml), and 80 more crossing episodes by the same driver:
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger15.safetensors simbench collect -s highway -s merge \
#         -s roundabout -s intersection -s sumo-merge -s sumo-intersection \
#         --episodes 40 --seed 800 --driver teacher --workers 2 --out data/v2-dagger16
#   SIMBENCH_TEACHER_WEIGHTS=agents/weights/teacher-dagger15.safetensors simbench collect -s intersection \
#         -s sumo-intersection --episodes 80 --seed 840 --driver teacher --workers 2 --out data/v2-dagger16-crossings
data: [data/v2, data/v2-dagger, data/v2-dagger2, data/v2-dagger3, data/v2-dagger4, data/v2-dagger5, data/v2-dagger6, data/v2-dagger7, data/v2-dagger8, data/v2-dagger9, data/v2-dagger10, data/v2-dagger11, data/v2-dagger12, data/v2-dagger13, data/v2-dagger14, data/v2-dagger14-crossings, data/v2-dagger15, data/v2-dagger15-crossings, data/v2-dagger16, data/v2-dagger16-crossings]   # each folder split on its own
oversample: {intersection: 3, sumo-intersection: 2, roundabout: 2}   # training shards of these scenarios repeated
init: agents/weights/teacher-dagger15.safetensors   # paths are relative to the current folder (the checkout root)
output: agents/weights/teacher.safetensors
run_dir: runs/teacher
seed: 0
epochs: 1
batch_size: 64
lr: 0.0003
threads: 2
validation_share: 0.1
history_dropout: 0.5   # share of training frames that see only the current ego frame (0 = none)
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
