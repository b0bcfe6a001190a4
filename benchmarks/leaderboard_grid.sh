#!/usr/bin/env bash
# The README leaderboard: every shipped agent x scenario x 50 seeds (1000..1049) with 2 workers.
# Usage: bash benchmarks/leaderboard_grid.sh OUT_DIR
set -euo pipefail
out=${1:-leaderboard-run}
mkdir -p "$out"
scenarios=(-s highway -s merge -s roundabout -s intersection -s sumo-merge -s sumo-intersection)
start=$(date +%s)
for agent in pdm-closed idm constant-velocity; do
  simbench run --agent "$agent" "${scenarios[@]}" --episodes 50 --seed 1000 --workers 2 --out "$out/$agent.jsonl"
done
echo "grid wall time: $(( $(date +%s) - start )) s"
simbench leaderboard "$out"/*.jsonl --csv "$out/leaderboard.csv"
