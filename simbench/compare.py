"""Do the three evaluation settings rank agents alike? (`simbench leaderboard --compare-modes`)

Dauner et al. (2023, "Parting with misconceptions about learning-based vehicle motion planning") found that
open-loop scores and closed-loop scores disagree. This compares, on the scenes (scenario, seed) that every
compared agent ran in all three settings, each agent's mean PDMS in closed loop with reactive traffic, in
closed loop with replayed traffic and in open loop, with its open-loop L2; and, across agents, Spearman's
rank correlation between them with a bootstrap interval over the scenes (simbench.stats.rank_correlation).
A mean here is over scenes, which is the leaderboard's mean over scenarios when every scenario has as many
seeds.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import Any

import numpy as np

from simbench.errors import UserError
from simbench.modes import CLOSED_LOOP, OPEN_LOOP, REACTIVE, REPLAY, SETTINGS, setting_label, setting_of
from simbench.stats import rank_correlation

MIN_AGENTS = 3  # fewer agents have no rank order worth correlating
REACTIVE_PDMS = f"{setting_label(CLOSED_LOOP, REACTIVE)} PDMS"
REPLAY_PDMS = f"{setting_label(CLOSED_LOOP, REPLAY)} PDMS"
OPEN_LOOP_PDMS = f"{setting_label(OPEN_LOOP, REPLAY)} PDMS"
OPEN_LOOP_L2 = "open-loop L2 (m)"  # the mean of L2 at 1, 2 and 3 s
# (first, second) of each correlation: what open loop and replayed traffic tell about the reactive closed loop.
PAIRS = (
    (OPEN_LOOP_PDMS, REACTIVE_PDMS),
    (OPEN_LOOP_L2, REACTIVE_PDMS),
    (OPEN_LOOP_PDMS, REPLAY_PDMS),
    (OPEN_LOOP_L2, REPLAY_PDMS),
    (REPLAY_PDMS, REACTIVE_PDMS),
)


@dataclass(frozen=True)
class AgentModes:
    """One agent's means over the shared scenes."""

    agent: str
    values: dict[str, float]  # REACTIVE_PDMS, REPLAY_PDMS, OPEN_LOOP_PDMS, OPEN_LOOP_L2 -> mean
    plan_collision: float  # open loop: share of plans that overlap a logged box


@dataclass(frozen=True)
class Correlation:
    first: str
    second: str
    rho: float
    low: float
    high: float


@dataclass(frozen=True)
class ModeComparison:
    scenes: int
    agents: list[AgentModes]  # best reactive PDMS first
    correlations: list[Correlation]
    left_out: list[str]  # agents without results in every setting


def _l2(record: dict[str, Any]) -> float:
    """The mean of an open-loop episode's L2 at 1, 2 and 3 s (NaN for a failed episode)."""
    values = [record.get(key) for key in ("l2_1s", "l2_2s", "l2_3s")]
    return float(np.mean(values)) if all(v is not None for v in values) else np.nan


def compare_modes(records: list[dict[str, Any]]) -> ModeComparison:
    """The comparison of the agents that have results in all three settings; raises UserError when fewer than
    MIN_AGENTS do, or when they share no scene."""
    by_agent: dict[str, dict[tuple[str, str], dict[tuple[str, int], dict[str, Any]]]] = defaultdict(
        lambda: defaultdict(dict)
    )
    for record in records:
        scene = (record["scenario"], int(record["seed"]))
        by_agent[record["agent"]][setting_of(record)][scene] = record
    complete = sorted(a for a, settings in by_agent.items() if all(s in settings for s in SETTINGS))
    left_out = sorted(set(by_agent) - set(complete))
    if len(complete) < MIN_AGENTS:
        raise UserError(
            f"--compare-modes needs at least {MIN_AGENTS} agents with results in all three settings (closed loop "
            f"reactive and replay, open loop); {len(complete)} have them"
            + (f", and these lack some: {', '.join(left_out)}" if left_out else "")
        )
    scenes = sorted(set.intersection(*(set(by_agent[a][s]) for a in complete for s in SETTINGS)))
    if not scenes:
        raise UserError("--compare-modes: the agents share no scene (scenario and seed) in all three settings")

    def per_scene(agent: str, setting: tuple[str, str], value) -> np.ndarray:
        return np.array([value(by_agent[agent][setting][scene]) for scene in scenes], dtype=float)

    samples = {
        name: np.stack([per_scene(a, setting, lambda r: float(r["pdms"])) for a in complete])
        for name, setting in zip((REACTIVE_PDMS, REPLAY_PDMS, OPEN_LOOP_PDMS), SETTINGS)
    }
    samples[OPEN_LOOP_L2] = np.stack([per_scene(a, SETTINGS[2], _l2) for a in complete])
    collisions = [per_scene(a, SETTINGS[2], lambda r: r.get("plan_collision") or 0.0) for a in complete]
    agents = [
        AgentModes(agent, {name: float(np.nanmean(samples[name][i])) for name in samples}, float(collisions[i].mean()))
        for i, agent in enumerate(complete)
    ]
    agents.sort(key=lambda a: -a.values[REACTIVE_PDMS])
    correlations = [Correlation(a, b, *rank_correlation(samples[a], samples[b])) for a, b in PAIRS]
    return ModeComparison(len(scenes), agents, correlations, left_out)
