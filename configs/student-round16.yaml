# The DistillDrive student as shipped until the lateral weights replaced it: distilled from teacher round 16 with
# the plain trajectory L1. The base of the shipped recipe (configs/student.yaml extends it), of the training-seed
# spread (student-round16-seed1.yaml) and of the ablation rows (configs/ablations/, trained on this run's rounds).
# Its own weights are not shipped; train with simbench train student -c configs/student-round16.yaml
# Online distillation: round 0 the expert drives (30% of the episodes with control noise, for recovery data);
# rounds 1-7 the student as trained so far drives and the expert labels every frame it visits (DAgger). After
# each round the student trains on all the rounds' data so far. The frozen teacher gives the distillation
# targets on the same frames, from the structured inputs stored with each frame. Seeds 5000-5799: no
# evaluation (1000-1099) or validation (2000-2049) seed.
output: runs/student-round16/student.safetensors
run_dir: runs/student-round16  # round data, checkpoints, log.csv: a rerun resumes from here
teacher: agents/weights/teacher-dagger16.safetensors  # round 16 of configs/teacher.yaml
expert: pdm-closed
scenarios: [highway, merge, merge-dense, roundabout, intersection, intersection-dense, sumo-merge, sumo-intersection]
seed: 0
batch_size: 64
threads: 2
workers: 2
validation_share: 0.1         # the highest seeds of each round and scenario: open-loop validation
bev:                          # the raster the student sees (stored with its weights; the agent renders it)
  size: 96                    # pixels, square
  resolution: 0.75            # metres per pixel: a 2 m wide car is 2.7 pixels wide
  ego_offset: 0.27            # the ego sits this share of the height below the centre: 55.4 m ahead, 16.6 m behind
model:
  agent_queries: 16
  ego_memory: speed           # rounds 0-7: only the current speed; round 8 switches to the status memory (below)
  generative: true
  zeta: 0.5
loss:
  rl_weight: 1.0
distill:
  kd_weight: 0.5              # over L_en + L_de + L_cls
  instance_weight: 1.0
  decoder_weight: 1.0
  classification_weight: 1.0
  generative_weight: 1.0
  detection_weight: 1.0
  motion_weight: 1.0
  hungarian: true
rounds:
  - {driver: expert, episodes: 30, first_seed: 5000, noise_fraction: 0.3, epochs: 4, lr: 0.001}
  - {driver: learner, episodes: 15, first_seed: 5100, epochs: 2, lr: 0.0005}
  - {driver: learner, episodes: 15, first_seed: 5200, epochs: 2, lr: 0.0005}
  - {driver: learner, episodes: 15, first_seed: 5300, epochs: 2, lr: 0.0005}
  - {driver: learner, episodes: 15, first_seed: 5400, epochs: 1, lr: 0.0005}
  - {driver: learner, episodes: 15, first_seed: 5500, epochs: 1, lr: 0.0005}
  - {driver: learner, episodes: 15, first_seed: 5600, epochs: 1, lr: 0.0005}
  - {driver: learner, episodes: 15, first_seed: 5700, epochs: 1, lr: 0.0005}
  # Round 8 collects nothing: it fine-tunes on all the rounds' data with the ego memory switched to "status" (past
  # poses dead-reckoned from the status's speed, acceleration and yaw rate). Trained with it from round 0 on, the
  # planner learns to continue its own turning (the copycat problem) and weaves off narrow roads: docs/student-results.md.
  - {driver: none, epochs: 2, lr: 0.0005, ego_memory: status}
