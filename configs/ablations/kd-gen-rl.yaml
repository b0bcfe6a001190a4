# The base of the student's 2^3 ablation (KD / generative module / RL status optimisation on and off), at a reduced
# budget: each row trains from scratch, offline, on the frames configs/student-round16.yaml's online schedule
# collected (runs/student-round16: rounds 0-7, 31,322 training frames, expert-labelled, teacher targets computed on
# them), so that every row sees the same data. The schedule: 2 epochs with the current-speed ego memory, then 1
# epoch with the status memory (as that recipe's round 8). This file is the full row "kd-gen-rl" (every term on); the other
# rows extend it and switch terms off.
# Train a row: simbench train student -c configs/ablations/ROW.yaml (runs/student-round16 must exist: it is made by
# simbench train student -c configs/student-round16.yaml). The whole table: benchmarks/ablation_table.sh
extends: ../student-round16.yaml
output: agents/weights/student-abl-kd-gen-rl.safetensors
run_dir: runs/ablations/kd-gen-rl
data_from: runs/student-round16
threads: 1                    # two rows train side by side on the 2-core machine
rounds:
  - {driver: none, epochs: 2, lr: 0.001}
  - {driver: none, epochs: 1, lr: 0.0005, ego_memory: status}
