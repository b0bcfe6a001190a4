"""Leaderboard aggregation: failed episodes, bootstrap intervals and the paired-by-seed difference."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from simbench.errors import UserError
from simbench.leaderboard import CSV_COLUMNS, build_leaderboard, paired_difference, read_results, write_csv
from simbench.scoring import EpisodeScore
from simbench.stats import mean_interval, stratified_interval


def record(agent: str, scenario: str, seed: int, pdms: float, at_fault: bool = False, failure: str | None = None):
    score = EpisodeScore(failure=failure)
    if failure is None:
        score.nc, score.dac, score.ttc, score.comfort, score.ep, score.tlc = 1.0, 1.0, 1.0, 1.0, 1.0, 1.0
        score.any_collision = score.at_fault_collision = at_fault
        score.mean_speed, score.progress_m, score.latency_ms = 10.0, 100.0, 1.0
        score.pdms = score.epdms = pdms
    return {"agent": agent, "scenario": scenario, "seed": seed, **score.to_dict()}


def test_a_failed_episode_counts_zero_in_pdms_and_nowhere_else() -> None:
    records = [record("a", "merge", 0, 1.0), record("a", "merge", 1, 0.8), record("a", "merge", 2, 0.0, failure="x")]
    (row,) = build_leaderboard(records)
    assert (row["episodes"], row["failures"]) == (3, 1)
    assert row["pdms"] == pytest.approx(0.6)
    assert (row["nc"], row["comfort"], row["mean_speed"], row["at_fault_rate"]) == (1.0, 1.0, 10.0, 0.0)


def test_a_cell_where_everything_failed_has_no_sub_metrics(tmp_path) -> None:
    (row,) = build_leaderboard([record("a", "merge", 0, 0.0, failure="x")])
    assert row["pdms"] == 0.0 and row["nc"] is None and row["at_fault_rate"] is None
    write_csv([row], tmp_path / "board.csv")
    (written,) = list(csv.DictReader(open(tmp_path / "board.csv")))
    assert written["nc"] == "" and written["pdms"] == "0.0000"


def test_csv_keeps_the_old_columns_first_and_adds_intervals(tmp_path) -> None:
    records = [record("a", "merge", s, float(s % 2), at_fault=s % 3 == 0) for s in range(20)]
    write_csv(build_leaderboard(records), tmp_path / "board.csv")
    (row,) = list(csv.DictReader(open(tmp_path / "board.csv")))
    assert list(row) == CSV_COLUMNS
    assert list(row)[:12] == ["agent", "scenario", "episodes", "failures", "nc", "dac", "ttc", "comfort", "ep"] + [
        "pdms",
        "collision_rate",
        "at_fault_rate",
    ]
    assert float(row["pdms_ci_low"]) < float(row["pdms"]) == 0.5 < float(row["pdms_ci_high"])
    assert float(row["at_fault_ci_low"]) < float(row["at_fault_rate"]) < float(row["at_fault_ci_high"])


def test_intervals_bracket_the_mean_inside_the_unit_range() -> None:
    values = [0.0, 1.0, 1.0, 1.0, 0.0, 1.0]
    low, high = mean_interval(values)
    assert 0.0 <= low < np.mean(values) < high <= 1.0
    assert mean_interval([0.7]) == (0.7, 0.7)
    assert mean_interval([1.0] * 10) == (1.0, 1.0)
    low, high = stratified_interval([[0.0, 1.0] * 10, [1.0] * 5])
    assert low < 0.75 < high  # the mean of the two means, not of the 25 values (0.6)


def test_intervals_do_not_depend_on_the_order_the_episodes_finished_in(tmp_path) -> None:
    rng = np.random.default_rng(0)
    records = [record("a", "merge", seed, float(rng.uniform()), at_fault=seed % 7 == 0) for seed in range(40)]
    boards = []
    for name, order in (("in-order", records), ("as-finished", [records[i] for i in rng.permutation(40)])):
        path = tmp_path / f"{name}.jsonl"
        path.write_text("".join(json.dumps(r) + "\n" for r in order))
        boards.append(build_leaderboard(read_results([path])))
    assert boards[0] == boards[1]


def test_paired_difference_by_seed() -> None:
    rng = np.random.default_rng(0)
    base = rng.uniform(0.3, 0.9, 30)
    records = [record("b", "merge", s, float(base[s])) for s in range(30)]
    records += [record("a", "merge", s, float(base[s] + 0.1)) for s in range(25)]  # seeds 25-29: only b
    (row,) = paired_difference(records, "a", "b")
    assert row["seeds"] == 25
    assert row["difference"] == pytest.approx(0.1)
    assert row["low"] == pytest.approx(0.1) and row["high"] == pytest.approx(0.1)  # same offset on every seed


def test_paired_difference_over_scenarios_and_unknown_agents() -> None:
    records = [record("a", sc, s, 1.0 if sc == "merge" else 0.5) for sc in ("merge", "highway") for s in range(5)]
    records += [record("b", sc, s, 0.5) for sc in ("merge", "highway") for s in range(5)]
    rows = paired_difference(records, "a", "b")
    assert [r["scenario"] for r in rows] == ["highway", "merge", "mean"]
    assert rows[-1]["difference"] == pytest.approx(0.25)
    with pytest.raises(UserError, match="no episodes of agent 'c'"):
        paired_difference(records, "a", "c")


def test_summary_has_one_line_per_agent_best_first(tmp_path) -> None:
    from simbench.leaderboard import write_summary

    records = [record("weak", sc, s, 0.2) for sc in ("merge", "highway") for s in range(4)]
    records += [record("strong", sc, s, 0.9 if sc == "merge" else 0.7) for sc in ("merge", "highway") for s in range(4)]
    write_summary(build_leaderboard(records), tmp_path / "summary.md")
    lines = (tmp_path / "summary.md").read_text().splitlines()
    assert lines[0] == "| agent | mean PDMS [95% CI] | at fault | highway | merge |"
    assert lines[2] == "| strong | 0.800 [0.800, 0.800] | 0.000 | 0.700 | 0.900 |"
    assert lines[3].startswith("| weak | 0.200 ")
