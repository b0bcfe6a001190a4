#!/usr/bin/env bash
# The README leaderboard: every shipped agent x scenario x 100 seeds (1000..1099, used by no training data
# and no validation: those take seeds below 1000, 2000..2049 and from 3000 on) with 2 workers, then the
# teacher ablations on fewer seeds.
# Usage: bash benchmarks/leaderboard_grid.sh OUT_DIR [ABLATION_EPISODES]
set -euo pipefail
out=${1:-leaderboard-run}
ablation_episodes=${2:-20}
mkdir -p "$out"
scenarios=(-s highway -s merge -s roundabout -s intersection -s sumo-merge -s sumo-intersection -s merge-dense -s intersection-dense
           -s sumo-merge-dense -s sumo-crossing)
start=$(date +%s)
# pdm-closed first: its runs fill the EP reference cache that every other agent is scored against.
for agent in pdm-closed idm constant-velocity bev-rules teacher teacher-bc ego-mlp ppo student student-il; do
  simbench run --agent "$agent" "${scenarios[@]}" --episodes 100 --seed 1000 --workers 2 \
    --out "$out/$agent.jsonl" --resume
done
echo "grid wall time (10 agents x 10 scenarios x 100 seeds): $(( $(date +%s) - start )) s"
for agent in teacher-no-rl teacher-focal teacher-no-recovery; do
  simbench run --agent "$agent" "${scenarios[@]}" --episodes "$ablation_episodes" --seed 1000 --workers 2 \
    --out "$out/ablations/$agent.jsonl" --resume
done
# The shipped teacher choosing its mode with the collision-aware rescore, and with its input cut to what the
# student's raster shows (information parity): same weights, so all 50 seeds.
for agent in teacher-rescore teacher-raster-view; do
  simbench run --agent "$agent" "${scenarios[@]}" --episodes 50 --seed 1000 --workers 2 \
    --out "$out/ablations/$agent.jsonl" --resume
done
echo "total wall time with ablations: $(( $(date +%s) - start )) s"
simbench leaderboard "$out"/*.jsonl --csv "$out/leaderboard.csv" --markdown "$out/leaderboard.md"
