# The student trained by imitation alone, shipped as `student-il` (the paper's "none" row): the imitation arm of
# configs/student.yaml. The same network, perception losses, trajectory loss (lateral weights), vocabulary (the
# shipped teacher's), schedule, seeds and data budget, and it drives its own rounds; no distillation, no generative
# module, no RL status optimisation (configs/student-il-round16.yaml, which this extends, says which switches).
# Train (collection included, resumable): simbench train student -c configs/student-il.yaml
extends: student-il-round16.yaml
output: agents/weights/student-il.safetensors
run_dir: runs/student-il      # round data, checkpoints, log.csv: a rerun resumes from here
teacher: agents/weights/teacher.safetensors  # the shipped teacher: only its 18-mode vocabulary is used
loss:
  axis_weights: [1.0, 3.0, 3.0]  # as configs/student.yaml
