# The imitation arm of the round-16 recipe (configs/student-round16.yaml), shipped as `student-il` until the lateral
# weights: the same network, the same perception losses, schedule and data budget, and it drives its own rounds; no
# distillation (kd_weight 0: the teacher gives only the 18-mode vocabulary), no generative module, no RL status
# optimisation. The base of configs/student-il.yaml (shipped) and of its seed-1 twin. Not shipped: the weights stay in
# run_dir. Train: simbench train student -c configs/student-il-round16.yaml
# Round 0 the expert drives (30% of the episodes with control noise); rounds 1-7 this model as trained so far
# drives and the expert labels every frame it visits (DAgger); after each round it trains on all the rounds'
# data so far. The same seeds as configs/student.yaml (5000-5799).
output: runs/student-il-round16/student-il.safetensors
run_dir: runs/student-il-round16  # round data, checkpoints, log.csv: a rerun resumes from here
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
  generative: false
  zeta: 0.5
loss:
  rl_weight: 0.0
distill:
  kd_weight: 0.0              # off; over L_en + L_de + L_cls
  instance_weight: 1.0
  decoder_weight: 1.0
  classification_weight: 1.0
  generative_weight: 0.0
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
