#!/usr/bin/env bash
# The student's ablation tables (the 2^3 KD / generative module / RL table, the distillation terms alone): for each
# row, trains it if its weights are missing (configs/ablations/ROW.yaml, offline on the collected rounds in
# runs/student-round16, which `simbench train student -c configs/student-round16.yaml` makes; an interrupted row
# resumes), then plays agent student-abl-ROW in closed loop on every scenario and in open loop, and writes the tables
# to OUT_DIR.
# Usage: bash benchmarks/ablation_table.sh OUT_DIR [EPISODES] [OPEN_LOOP_EPISODES] [ROW ...]
# (default rows: every registered student-abl-ROW agent, one per configs/ablations/ROW.yaml; a new row needs its
# entry point in pyproject.toml, as the others have)
set -euo pipefail
out=${1:-ablation-run}
episodes=${2:-50}
open_loop_episodes=${3:-10}
shift $(( $# < 3 ? $# : 3 ))
if [ $# -gt 0 ]; then rows=("$@"); else
  rows=($(python -c "from simbench.agent import registered_agents as r; print(*(n.removeprefix('student-abl-') for n in r() if n.startswith('student-abl-')))"))
fi
scenarios=(highway merge roundabout intersection sumo-merge sumo-intersection merge-dense intersection-dense
           sumo-merge-dense sumo-crossing)
mkdir -p "$out"
for row in "${rows[@]}"; do
  [ -f "agents/weights/student-abl-$row.safetensors" ] || simbench train student -c "configs/ablations/$row.yaml"
done
for row in "${rows[@]}"; do
  simbench run --agent "student-abl-$row" "${scenarios[@]/#/--scenario=}" --episodes "$episodes" --seed 1000 --workers 2 \
    --out "$out/student-abl-$row.jsonl" --resume
done
simbench leaderboard "$out"/*.jsonl --csv "$out/ablations.csv" --markdown "$out/ablations.md"
python benchmarks/ablation_effects.py "$out" | tee "$out/effects.md"
python benchmarks/open_loop_table.py "${rows[@]/#/--agent=student-abl-}" "${scenarios[@]/#/--scenario=}" \
  --episodes "$open_loop_episodes" | tee "$out/open-loop.md"
