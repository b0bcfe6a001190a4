# The DistillDrive student, shipped as `student`. Train (collection included, resumable): simbench train student -c configs/student.yaml
# The round-16 recipe (configs/student-round16.yaml: the online-distillation schedule, seeds, raster, model and
# losses, each with its comment) distilled from the shipped teacher instead, with lateral weights in its trajectory L1.
extends: student-round16.yaml
output: agents/weights/student.safetensors
run_dir: runs/student         # round data, checkpoints, log.csv: a rerun resumes from here
teacher: agents/weights/teacher.safetensors  # the shipped teacher (round 20 of configs/teacher.yaml)
loss:
  # x (ahead), y (left) and heading errors in the trajectory L1: a lateral error of half a metre leaves sumo-merge's
  # 3.2 m ramp lane, one of metres ahead does not (docs/student-results.md, "Lateral weights")
  axis_weights: [1.0, 3.0, 3.0]
