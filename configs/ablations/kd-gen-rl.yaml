# Student ablation row "kd-gen-rl": KD on, generative module on, RL on (see base.yaml).
# Train: simbench train student -c configs/ablations/kd-gen-rl.yaml
extends: base.yaml
output: agents/weights/student-abl-kd-gen-rl.safetensors
run_dir: runs/ablations/kd-gen-rl
