"""The student ablation tables from the closed-loop results of `benchmarks/ablation_table.sh`.

Prints, in markdown: every row (the terms it keeps; NC, DAC, TTC, C, EP; mean PDMS and at-fault rate with their
95% bootstrap intervals, from `simbench leaderboard`'s rows), then the 2^3 table's main effects: for KD, the
generative module and RL, the mean over the four pairs of rows that differ only in that term of the paired (same
scenario and seed) PDMS difference, with its 95% interval (each scenario resampled on its own, as the leaderboard's
paired difference), and each row's paired difference from the full row.

Usage: python benchmarks/ablation_effects.py OUT_DIR   (OUT_DIR holds student-abl-ROW.jsonl files)
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from itertools import combinations
from pathlib import Path

import numpy as np

from simbench.leaderboard import build_leaderboard, paired_difference, read_results
from simbench.stats import stratified_interval

FACTORS = ("kd", "gen", "rl")
FULL = "kd-gen-rl"


def row_name(terms: frozenset[str]) -> str:
    return "-".join(f for f in FACTORS if f in terms) or "none"


def main_effect(pdms: dict[str, dict[tuple[str, int], float]], factor: str) -> tuple[float, float, float] | None:
    """Mean over the 2^3 table's four pairs (with factor, without) of the paired PDMS difference, per scenario
    and seed; None unless all eight rows ran on the same scenes."""
    rest = [f for f in FACTORS if f != factor]
    kept = [frozenset(terms) for n in range(len(rest) + 1) for terms in combinations(rest, n)]  # all subsets
    pairs = [(row_name(others | {factor}), row_name(others)) for others in kept]
    rows = [row for pair in pairs for row in pair]
    if any(row not in pdms for row in rows):
        return None
    by_scenario: dict[str, list[float]] = defaultdict(list)
    for scene in sorted(set.intersection(*(set(pdms[row]) for row in rows))):
        by_scenario[scene[0]].append(float(np.mean([pdms[a][scene] - pdms[b][scene] for a, b in pairs])))
    groups = list(by_scenario.values())
    low, high = stratified_interval(groups)
    return float(np.mean([np.mean(g) for g in groups])), low, high


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", type=Path)
    args = parser.parse_args()
    files = sorted(args.out_dir.glob("student-abl-*.jsonl"))
    if not files:
        raise SystemExit(f"no student-abl-*.jsonl in {args.out_dir}: run benchmarks/ablation_table.sh first")
    records = read_results(files)
    means = {r["agent"].removeprefix("student-abl-"): r for r in build_leaderboard(records) if r["scenario"] == "mean"}
    pdms: dict[str, dict[tuple[str, int], float]] = defaultdict(dict)
    for record in records:
        pdms[record["agent"].removeprefix("student-abl-")][record["scenario"], int(record["seed"])] = float(
            record.get("pdms") or 0.0
        )
    print("| row | NC | DAC | TTC | C | EP | mean PDMS [95% CI] | at-fault rate [95% CI] | - full row, paired |")
    print("|---|---|---|---|---|---|---|---|---|")
    for row, r in sorted(means.items(), key=lambda item: -item[1]["pdms"]):
        paired = "" if row == FULL or FULL not in means else _paired(records, row)
        cells = " | ".join(f"{r[k]:.3f}" for k in ("nc", "dac", "ttc", "comfort", "ep"))
        print(
            f"| `{row}` | {cells} | {r['pdms']:.3f} [{r['pdms_ci_low']:.3f}, {r['pdms_ci_high']:.3f}] "
            f"| {r['at_fault_rate']:.3f} [{r['at_fault_ci_low']:.3f}, {r['at_fault_ci_high']:.3f}] | {paired} |"
        )
    effects = {factor: main_effect(pdms, factor) for factor in FACTORS}
    if all(effects.values()):
        print("\n| term | main effect on mean PDMS (4 pairs of rows, paired by seed) [95% CI] |")
        print("|---|---|")
        for factor, (mean, low, high) in effects.items():
            print(f"| {factor} | {mean:+.3f} [{low:+.3f}, {high:+.3f}] |")


def _paired(records: list[dict], row: str) -> str:
    mean = paired_difference(records, f"student-abl-{row}", f"student-abl-{FULL}")[-1]
    return f"{mean['difference']:+.3f} [{mean['low']:+.3f}, {mean['high']:+.3f}]"


if __name__ == "__main__":
    main()
