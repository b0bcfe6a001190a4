"""Leaderboard figure: PDMS per agent x scenario with 95% intervals, and the sub-metrics per agent.

Intervals are the leaderboard's percentile bootstraps of the mean over a cell's episodes (simbench.stats).
matplotlib (Agg backend) is imported only here, when a plot is asked for.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from simbench.errors import make_folder
from simbench.leaderboard import agent_label, build_leaderboard
from simbench.modes import setting_of
from simbench.stats import mean_interval

SUB_METRICS = (("NC", "nc"), ("DAC", "dac"), ("TTC", "ttc"), ("C", "comfort"), ("EP", "ep"), ("TLC", "tlc"))


def plot_leaderboard(records: list[dict[str, Any]], path: str | Path) -> None:
    """Write the two-panel leaderboard figure (PNG, or any format matplotlib knows from the suffix)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    cells: dict[tuple[str, str], list[float]] = defaultdict(list)
    for record in records:
        cells[(agent_label(record["agent"], setting_of(record)), record["scenario"])].append(float(record["pdms"]))
    agents = sorted({a for a, _ in cells})
    scenarios = sorted({s for _, s in cells})
    counts = [len(v) for v in cells.values()]
    colours = plt.get_cmap("tab10")(np.arange(len(agents)) % 10)
    width = 0.8 / len(agents)

    fig, (left, right) = plt.subplots(
        1, 2, figsize=(4.0 + 1.6 * len(scenarios) + 0.6 * len(agents), 5.0), width_ratios=[len(scenarios) + 1, 3]
    )
    for j, scenario in enumerate(scenarios):
        present = [agent for agent in agents if (agent, scenario) in cells]  # centred, without gaps
        for k, agent in enumerate(present):
            values = np.array(cells[(agent, scenario)])
            mean = float(values.mean())
            low, high = mean_interval(values)
            x = j + (k - (len(present) - 1) / 2) * width
            colour = colours[agents.index(agent)]
            bars = left.bar([x], [mean], width, yerr=[[mean - low], [high - mean]], capsize=3, color=colour)
            left.bar_label(bars, fmt="%.2f", label_type="center", fontsize=7, color="white")
    left.set_xticks(range(len(scenarios)), scenarios)
    left.set_ylim(0, 1.05)
    left.set_ylabel("PDMS (0-1, higher is better)")
    left.set_title("PDMS per scenario (error bars: 95% bootstrap CI over episodes)", fontsize=10)
    left.grid(axis="y", alpha=0.3)

    # An agent's last leaderboard row is its mean over scenarios (or its only scenario).
    summary = {agent_label(row["agent"], (row["mode"], row["traffic"])): row for row in build_leaderboard(records)}
    for i, agent in enumerate(agents):
        row = summary[agent]
        xs = np.arange(len(SUB_METRICS)) + (i - (len(agents) - 1) / 2) * width
        right.bar(
            xs,
            [np.nan if row[key] is None else row[key] for _, key in SUB_METRICS],
            width,
            color=colours[i],
            label=agent,
        )
    right.set_xticks(range(len(SUB_METRICS)), [label for label, _ in SUB_METRICS])
    right.set_ylim(0, 1.05)
    right.set_ylabel("fraction of episodes passing / mean score")
    right.set_title("Sub-metrics, mean over scenarios", fontsize=10)
    right.grid(axis="y", alpha=0.3)

    spread = f"{min(counts)}" if min(counts) == max(counts) else f"{min(counts)}-{max(counts)}"
    fig.suptitle(
        f"simbench leaderboard: {len(records)} episodes, {spread} per agent x scenario (failed episodes count as 0)",
        fontsize=11,
    )
    handles = [Patch(color=colours[i], label=agent) for i, agent in enumerate(agents)]
    fig.legend(handles=handles, loc="lower center", ncol=min(len(agents), 6), fontsize=9, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    make_folder(Path(path).parent, "--plot")
    fig.savefig(path, dpi=110)
    plt.close(fig)
