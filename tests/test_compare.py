"""Results of the three settings: kept apart by the leaderboard, compared by rank correlation."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_leaderboard import record

from simbench.compare import OPEN_LOOP_L2, OPEN_LOOP_PDMS, REACTIVE_PDMS, REPLAY_PDMS, compare_modes
from simbench.errors import UserError
from simbench.leaderboard import build_leaderboard, paired_difference, read_results, shown_columns
from simbench.stats import rank_correlation

SETTINGS = {
    "reactive": ("closed-loop", "reactive"),
    "replay": ("closed-loop", "replay"),
    "open": ("open-loop", "replay"),
}


def in_setting(row: dict, setting: str, l2: float | None = None) -> dict:
    mode, traffic = SETTINGS[setting]
    if l2 is not None:
        row |= {"l2_1s": l2 / 2, "l2_2s": l2, "l2_3s": 1.5 * l2, "plan_collision": 0.0}
    return row | {"mode": mode, "traffic": traffic}


def test_the_settings_never_mix(tmp_path):
    path = tmp_path / "results.jsonl"
    lines = [record("a", "merge", 0, 0.9), in_setting(record("a", "merge", 0, 0.5), "replay")]
    lines.append(in_setting(record("a", "merge", 0, 0.7), "open", l2=1.0))
    path.write_text("".join(json.dumps(line) + "\n" for line in lines))
    records = read_results([path])
    assert len(records) == 3  # one scene, three settings: three episodes, none replacing another
    rows = build_leaderboard(records)
    assert [(r["mode"], r["traffic"], r["pdms"]) for r in rows] == [
        ("closed-loop", "reactive", 0.9),
        ("closed-loop", "replay", 0.5),
        ("open-loop", "replay", 0.7),
    ]
    assert rows[2]["l2_2s"] == 1.0 and rows[0]["l2_2s"] is None
    assert shown_columns(rows)[:4] == ["agent", "scenario", "mode", "traffic"]
    assert "mode" not in shown_columns(rows[:1])  # a closed-loop reactive table looks as it always did
    with pytest.raises(UserError, match="within one setting"):
        paired_difference(records, "a", "a")


def test_rank_correlation_and_its_interval():
    rng = np.random.default_rng(0)
    scenes = rng.uniform(0.0, 0.5, 40)  # each scene's difficulty, shared by every agent
    skill = np.array([0.1, 0.2, 0.3, 0.4])
    first = skill[:, None] + scenes[None]
    assert rank_correlation(first, 2 * first) == (1.0, 1.0, 1.0)  # the order holds in every resample
    assert rank_correlation(first, -first)[0] == -1.0
    noisy = first + rng.normal(0.0, 0.3, first.shape)
    rho, low, high = rank_correlation(first, noisy)
    assert low <= rho <= high and low < high
    assert np.isnan(rank_correlation(first, np.ones_like(first))[0])  # no ranks among equal means


def test_compare_modes_correlates_the_agents_over_their_shared_scenes():
    records = []
    for k, agent in enumerate(["w", "x", "y", "z"]):
        for seed in range(6):
            records.append(record(agent, "merge", seed, 0.2 * k + 0.01 * seed))
            records.append(in_setting(record(agent, "merge", seed, 0.2 * k), "replay"))
            records.append(in_setting(record(agent, "merge", seed, 0.9 - 0.2 * k), "open", l2=1.0 + k))
    records.append(record("only-closed", "merge", 0, 0.5))
    comparison = compare_modes(records)
    assert comparison.scenes == 6 and comparison.left_out == ["only-closed"]
    assert [a.agent for a in comparison.agents] == ["z", "y", "x", "w"]
    assert comparison.agents[0].values[REACTIVE_PDMS] == pytest.approx(0.625)
    rho = {(c.first, c.second): c.rho for c in comparison.correlations}
    assert rho[(OPEN_LOOP_PDMS, REACTIVE_PDMS)] == -1.0  # open loop ranks these agents backwards
    assert rho[(OPEN_LOOP_L2, REACTIVE_PDMS)] == 1.0
    assert rho[(REPLAY_PDMS, REACTIVE_PDMS)] == 1.0
    with pytest.raises(UserError, match="at least 3 agents"):
        compare_modes([r for r in records if r["agent"] in ("w", "x")])
