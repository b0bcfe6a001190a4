# The DistillDrive teacher (privileged, structured input): its whole DAgger schedule, 21 rounds, the last one
# the shipped `teacher`. Train (collection included, resumable): simbench train teacher -c configs/teacher.yaml
# Round 0 is behaviour cloning on the expert's episodes (30% with control noise, for recovery data): `teacher-bc`.
# From round 1 on, the teacher of the round before drives and the expert labels every frame it visits (DAgger),
# and the round trains on every folder collected so far (from round 17 on, those from round 17 on: the earlier ones
# were labelled by the earlier expert), each folder split into training and validation on its own.
# Every round writes its weights: a round whose file exists is done, so in a checkout with the shipped weights this
# trains nothing; `--out FOLDER` runs the whole schedule from scratch under FOLDER. The shipped files were trained
# round by round as the code evolved (docs/teacher-rounds.md): a run today collects with today's expert and
# tracker, so it trains a teacher of this recipe, not those bytes. Each round's time: docs/teacher-results.md
# (rounds 17-20: docs/teacher-rounds.md).
run_dir: runs/teacher          # round k's log and checkpoints: runs/teacher/round<k>
expert: pdm-closed
scenarios: [highway, merge, roundabout, intersection, sumo-merge, sumo-intersection]
workers: 2                     # collection processes
train:                         # round 0's training recipe; a round's `train` changes it from that round on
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
    classification: kl        # kl (0.9 / 0.05 soft labels) | focal (hard labels)
    rl_weight: 1.0            # 0 = no RL status optimisation
    gamma: 0.95
    speed_range: [0.0, 30.0]
rounds:
  # Round 0: behaviour cloning, 10 epochs from scratch (vocabulary: k-means of the expert's plans).
  - output: agents/weights/teacher-bc.safetensors
    collect:
      - {out: data/v2, driver: expert, episodes: 40, first_seed: 0, noise_fraction: 0.3}
  # Rounds 1-5: 10 epochs from scratch on all the data so far.
  - output: agents/weights/teacher-dagger1.safetensors
    collect:
      - {out: data/v2-dagger, driver: learner, episodes: 40, first_seed: 40}
  - output: agents/weights/teacher-dagger2.safetensors
    collect:
      - {out: data/v2-dagger2, driver: learner, episodes: 40, first_seed: 80}
  - output: agents/weights/teacher-dagger3.safetensors
    collect:
      - {out: data/v2-dagger3, driver: learner, episodes: 40, first_seed: 120}
  - output: agents/weights/teacher-dagger4.safetensors
    collect:
      - {out: data/v2-dagger4, driver: learner, episodes: 40, first_seed: 160}
  - output: agents/weights/teacher-dagger5.safetensors
    collect:
      - {out: data/v2-dagger5, driver: learner, episodes: 40, first_seed: 200}
  # From round 6 on, a round fine-tunes the round before (its weights and vocabulary) for 3 epochs at a lower
  # learning rate instead of 10 from scratch: a third of the cost as the data grows.
  - output: agents/weights/teacher-dagger6.safetensors
    fine_tune: true
    train: {epochs: 3, lr: 0.0003}
    collect:
      - {out: data/v2-dagger6, driver: learner, episodes: 40, first_seed: 240}
  - output: agents/weights/teacher-dagger7.safetensors
    collect:
      - {out: data/v2-dagger7, driver: learner, episodes: 40, first_seed: 280}
  - output: agents/weights/teacher-dagger8.safetensors
    collect:
      - {out: data/v2-dagger8, driver: learner, episodes: 40, first_seed: 320}
  # Round 9: the crossings' training shards are repeated, so that their rare decisions (slow down for the car
  # from the side) weigh more against the motorway's many frames.
  - output: agents/weights/teacher-dagger9.safetensors
    train: {oversample: {intersection: 3, sumo-intersection: 2}}
    collect:
      - {out: data/v2-dagger9, driver: learner, episodes: 40, first_seed: 360}
  - output: agents/weights/teacher-dagger10.safetensors
    collect:
      - {out: data/v2-dagger10, driver: learner, episodes: 40, first_seed: 400}
  # Round 11: the frames where the expert brakes weigh 4 times in the trajectory and mode losses (the teacher
  # slowed down in too few of them).
  - output: agents/weights/teacher-dagger11.safetensors
    train: {loss: {braking_frame_weight: 4.0}}
    collect:
      - {out: data/v2-dagger11, driver: learner, episodes: 40, first_seed: 440}
  # Round 12: the roundabout's shards are repeated too (the teacher entered the ring too wide and left the road).
  - output: agents/weights/teacher-dagger12.safetensors
    train: {oversample: {roundabout: 2}}
    collect:
      - {out: data/v2-dagger12, driver: learner, episodes: 40, first_seed: 480}
  # Round 13: 2 epochs instead of 3 (the validation seeds scored the same), inside 20 minutes as the data grows.
  - output: agents/weights/teacher-dagger13.safetensors
    train: {epochs: 2}
    collect:
      - {out: data/v2-dagger13, driver: learner, episodes: 40, first_seed: 520}
  # Rounds 14-16 add 80 crossing episodes by the same driver. Round 14's code marks yellow lights as well as red
  # ones in the observations (the expert stops for both); every earlier folder's sumo-intersection shards were
  # collected again with that code, each by its round's driver.
  - output: agents/weights/teacher-dagger14.safetensors
    collect:
      - {out: data/v2-dagger14, driver: learner, episodes: 40, first_seed: 560}
      - {out: data/v2-dagger14-crossings, driver: learner, episodes: 80, first_seed: 600,
         scenarios: [intersection, sumo-intersection]}
  - output: agents/weights/teacher-dagger15.safetensors
    collect:
      - {out: data/v2-dagger15, driver: learner, episodes: 40, first_seed: 680}
      - {out: data/v2-dagger15-crossings, driver: learner, episodes: 80, first_seed: 720,
         scenarios: [intersection, sumo-intersection]}
  # Round 16: past-motion dropout (ChauffeurNet). In half of the training frames the decoder
  # sees only the current ego frame, so it cannot copy its own past motion; 1 epoch keeps the twenty folders inside
  # 20 minutes.
  - output: agents/weights/teacher-dagger16.safetensors
    train: {epochs: 1, history_dropout: 0.5}
    collect:
      - {out: data/v2-dagger16, driver: learner, episodes: 40, first_seed: 800}
      - {out: data/v2-dagger16-crossings, driver: learner, episodes: 80, first_seed: 840,
         scenarios: [intersection, sumo-intersection]}
  # Round 17, the first under the current tracker and the expert that gives way: the earlier folders were labelled
  # by the earlier expert and are dropped. Round 16 drives 120 episodes of each of eight scenarios (the dense merge
  # and crossing too) and 80 more of each crossing; the expert drives 60 with control noise, so that states the
  # teacher no longer visits keep labels. 2 epochs; the dense crossing's shards repeated like the other crossing's.
  - output: agents/weights/teacher-dagger17.safetensors
    drop_earlier_folders: true
    train: {epochs: 2, oversample: {intersection-dense: 3}}
    collect:
      - {out: data/v3-dagger17, driver: learner, episodes: 120, first_seed: 3200, scenarios: &eight [highway, merge,
         merge-dense, roundabout, intersection, intersection-dense, sumo-merge, sumo-intersection]}
      - {out: data/v3-expert, driver: expert, episodes: 60, first_seed: 3400, noise_fraction: 0.3, scenarios: *eight}
      - {out: data/v3-dagger17-crossings, driver: learner, episodes: 80, first_seed: 3500,
         scenarios: [intersection, intersection-dense, sumo-intersection]}
  # Round 18: round 17 gives way on the sumo ramp as the new expert does and drifts off it at 9-10 m/s, a state
  # round 16 never drove: it drives 100 episodes of each of the eight.
  - output: agents/weights/teacher-dagger18.safetensors
    collect:
      - {out: data/v3-dagger18, driver: learner, episodes: 100, first_seed: 3600, scenarios: *eight}
  # Round 19: round 18 enters the roundabout's ring too wide (as round 11 did), so its shards weigh 4 times.
  - output: agents/weights/teacher-dagger19.safetensors
    train: {oversample: {roundabout: 4}}
    collect:
      - {out: data/v3-dagger19, driver: learner, episodes: 80, first_seed: 3700, scenarios: *eight}
  # Round 20, the shipped `teacher`: round 19 drives 80 episodes of each of the eight.
  - output: agents/weights/teacher.safetensors
    collect:
      - {out: data/v3-dagger20, driver: learner, episodes: 80, first_seed: 3800, scenarios: *eight}
