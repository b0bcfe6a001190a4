"""Leaderboard: aggregate JSONL episode records into one row per agent x setting x scenario (plus a mean per
agent and setting). The setting (mode, traffic: simbench.modes) is part of every key, so the three ways of
evaluating an agent never mix."""

from __future__ import annotations

import csv
import json
import os
import warnings
from collections import defaultdict
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from simbench.errors import UserError
from simbench.modes import DEFAULT_SETTING, SETTINGS, setting_label, setting_of
from simbench.runner import job_key
from simbench.stats import mean_interval, stratified_interval

COLUMNS = [
    "agent",
    "scenario",
    "episodes",
    "failures",
    "nc",
    "dac",
    "ttc",
    "comfort",
    "ep",
    "pdms",
    "collision_rate",
    "at_fault_rate",
]
EXTRA_COLUMNS = ["tlc", "progress_m", "mean_speed", "latency_ms"]
# NAVSIM v2's extended terms and the 95% bootstrap intervals, after the columns older files already had.
INTERVAL_COLUMNS = ["ec", "lane_keeping", "epdms", "pdms_ci_low", "pdms_ci_high", "at_fault_ci_low", "at_fault_ci_high"]
OPEN_LOOP_COLUMNS = ["l2_1s", "l2_2s", "l2_3s", "plan_collision"]  # empty in closed loop
SETTING_COLUMNS = ["mode", "traffic"]
CSV_COLUMNS = COLUMNS + EXTRA_COLUMNS + INTERVAL_COLUMNS + OPEN_LOOP_COLUMNS + SETTING_COLUMNS
# Means over the episodes that ran (a failed episode has no sub-metrics; `failures` counts it).
RAN_METRICS = [
    "nc",
    "dac",
    "ttc",
    "comfort",
    "ep",
    "tlc",
    "ec",
    "lane_keeping",
    "progress_m",
    "mean_speed",
    "latency_ms",
    *OPEN_LOOP_COLUMNS,
]
# Means over every episode, a failed one counting as 0.
SCORES = ["pdms", "epdms"]


def read_results(paths: Iterable[str | Path]) -> list[dict[str, Any]]:
    """Episode records from JSONL files; a truncated last line (an interrupted run) is dropped with a warning.
    A later record for the same (agent, scenario, seed, mode, traffic) replaces an earlier one. Returned in that
    key's order, not the order the episodes finished in, so that the bootstrap intervals of a rerun match."""
    records: dict[tuple, dict[str, Any]] = {}
    for path in paths:
        path = Path(path)
        if not path.exists():
            raise UserError(f"results file not found: {path}")
        lines = path.read_text().splitlines()
        for number, line in enumerate(lines, 1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                if number == len(lines):
                    warnings.warn(f"{path}: dropping truncated last line {number}", stacklevel=2)
                    continue
                raise UserError(f"{path}: line {number} is not valid JSON") from None
            if not all(key in record for key in ("agent", "scenario", "seed", "pdms")):
                raise UserError(f"{path}: line {number} is not a simbench episode record")
            records[job_key(record)] = record
    return [records[key] for key in sorted(records)]


def repair_results(path: str | Path) -> list[dict[str, Any]]:
    """Make a results file safe to append to and return its records.

    An interrupted run can leave a truncated last line: it is cut off (with a warning) so that the
    next appended record starts on a line of its own and the episode is run again under --resume.
    A complete last record that only lacks its newline gets one. A broken line elsewhere is an error.
    """
    path = Path(path)
    if not path.exists():
        return []
    data = path.read_bytes()
    end = len(data.rstrip(b"\r\n \t"))
    start = data.rfind(b"\n", 0, end) + 1  # start of the last non-empty line
    if end:
        try:
            json.loads(data[start:end])
        except ValueError:
            message = f"{path}: dropping truncated last line (an interrupted run); its episode will rerun"
            warnings.warn(message, stacklevel=2)
            with open(path, "r+b") as handle:
                handle.truncate(start)
                handle.flush()
                os.fsync(handle.fileno())
        else:
            if not data.endswith(b"\n"):
                with open(path, "ab") as handle:
                    handle.write(b"\n")
    return read_results([path])


def _mean(values: list[float]) -> float | None:
    return sum(values) / len(values) if values else None


def _ran(record: dict[str, Any]) -> bool:
    return not record.get("failure")


def _metric(records: list[dict[str, Any]], key: str) -> list[float]:
    """The key's values over the episodes that ran and recorded it."""
    return [float(r[key]) for r in records if _ran(r) and r.get(key) is not None]


def _at_fault(records: list[dict[str, Any]]) -> list[float]:
    return [float(bool(r["at_fault_collision"])) for r in records if _ran(r)]


def _row(agent: str, setting: tuple[str, str], scenario: str, records: list[dict[str, Any]]) -> dict[str, Any]:
    row: dict[str, Any] = {
        "agent": agent,
        "scenario": scenario,
        "mode": setting[0],
        "traffic": setting[1],
        "episodes": len(records),
        "failures": sum(1 for r in records if not _ran(r)),
    }
    for key in RAN_METRICS:
        row[key] = _mean(_metric(records, key))
    for key in SCORES:
        row[key] = _mean([float(r.get(key) or 0.0) for r in records])
    row["collision_rate"] = _mean([float(bool(r["any_collision"])) for r in records if _ran(r)])
    row["at_fault_rate"] = _mean(_at_fault(records))
    row["pdms_ci_low"], row["pdms_ci_high"] = mean_interval([float(r["pdms"]) for r in records])
    row["at_fault_ci_low"], row["at_fault_ci_high"] = mean_interval(_at_fault(records))
    return row


def _mean_row(groups: list[list[dict[str, Any]]], scenario_rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The mean of the per-scenario rows, so that each scenario weighs the same, with stratified intervals."""
    first = scenario_rows[0]
    mean: dict[str, Any] = {
        "agent": first["agent"],
        "scenario": "mean",
        "mode": first["mode"],
        "traffic": first["traffic"],
        "episodes": sum(r["episodes"] for r in scenario_rows),
        "failures": sum(r["failures"] for r in scenario_rows),
    }
    for key in RAN_METRICS + SCORES + ["collision_rate", "at_fault_rate"]:
        mean[key] = _mean([r[key] for r in scenario_rows if r[key] is not None])
    mean["pdms_ci_low"], mean["pdms_ci_high"] = stratified_interval([[float(r["pdms"]) for r in g] for g in groups])
    mean["at_fault_ci_low"], mean["at_fault_ci_high"] = stratified_interval([_at_fault(g) for g in groups])
    return mean


def _setting_order(setting: tuple[str, str]) -> tuple[int, tuple[str, str]]:
    return (SETTINGS.index(setting) if setting in SETTINGS else len(SETTINGS), setting)


def build_leaderboard(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows per agent, setting (in SETTINGS order) and scenario, each agent and setting closed by its mean row."""
    groups: dict[tuple[str, tuple[str, str], str], list[dict[str, Any]]] = defaultdict(list)
    for record in records:
        groups[(record["agent"], setting_of(record), record["scenario"])].append(record)
    rows = []
    for agent, setting in sorted({(a, t) for a, t, _ in groups}, key=lambda k: (k[0], _setting_order(k[1]))):
        keys = sorted(key for key in groups if key[:2] == (agent, setting))
        scenario_rows = [_row(*key, groups[key]) for key in keys]
        rows.extend(scenario_rows)
        if len(scenario_rows) > 1:
            rows.append(_mean_row([groups[key] for key in keys], scenario_rows))
    return rows


def shown_columns(rows: list[dict[str, Any]]) -> list[str]:
    """The table columns; mode and traffic after the scenario as soon as a row is not closed loop reactive."""
    if all((row["mode"], row["traffic"]) == DEFAULT_SETTING for row in rows):
        return COLUMNS
    return COLUMNS[:2] + SETTING_COLUMNS + COLUMNS[2:]


def agent_label(agent: str, setting: tuple[str, str]) -> str:
    """The agent's name, with the setting unless it is the default: 'idm', 'idm [open-loop]'."""
    return agent if setting == DEFAULT_SETTING else f"{agent} [{setting_label(*setting)}]"


def paired_difference(records: list[dict[str, Any]], first: str, second: str, key: str = "pdms") -> list[dict]:
    """Per scenario, and over scenarios, the mean of first - second on the seeds both agents ran, with its
    95% bootstrap interval: pairing by seed removes the seeds' own difficulty from the comparison. Both
    agents' records must be of one setting."""
    settings = {setting_of(r) for r in records if r["agent"] in (first, second)}
    if len(settings) > 1:
        names = ", ".join(setting_label(*s) for s in sorted(settings, key=_setting_order))
        raise UserError(f"--paired compares within one setting, and the files hold several ({names})")
    by_agent: dict[str, dict[str, dict[int, float]]] = {first: defaultdict(dict), second: defaultdict(dict)}
    for record in records:
        if record["agent"] in by_agent:
            by_agent[record["agent"]][record["scenario"]][int(record["seed"])] = float(record.get(key) or 0.0)
    for agent, scenarios in by_agent.items():
        if not scenarios:
            raise UserError(f"--paired: no episodes of agent '{agent}' in the given files")
    rows, groups = [], []
    for scenario in sorted(set(by_agent[first]) & set(by_agent[second])):
        a, b = by_agent[first][scenario], by_agent[second][scenario]
        seeds = sorted(set(a) & set(b))
        if not seeds:
            continue
        differences = [a[seed] - b[seed] for seed in seeds]
        groups.append(differences)
        low, high = mean_interval(differences)
        rows.append(
            {"scenario": scenario, "seeds": len(seeds), "difference": _mean(differences), "low": low, "high": high}
        )
    if not rows:
        raise UserError(f"--paired: agents '{first}' and '{second}' share no (scenario, seed)")
    if len(rows) > 1:
        low, high = stratified_interval(groups)
        mean = _mean([r["difference"] for r in rows])
        rows.append(
            {"scenario": "mean", "seeds": sum(r["seeds"] for r in rows), "difference": mean, "low": low, "high": high}
        )
    return rows


def _cell(value: Any, digits: int) -> str:
    if value is None:
        return ""
    return f"{value:.{digits}f}" if isinstance(value, float) else str(value)


def write_csv(rows: list[dict[str, Any]], path: str | Path) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _cell(row[k], 4) for k in CSV_COLUMNS})


def write_markdown(rows: list[dict[str, Any]], path: str | Path) -> None:
    """The leaderboard columns (plus TLC) as a Markdown table, for READMEs and papers."""
    columns = shown_columns(rows) + ["tlc"]
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row[c], 3) or "-" for c in columns) + " |")
    Path(path).write_text("\n".join(lines) + "\n")


def write_summary(rows: list[dict[str, Any]], path: str | Path) -> None:
    """One line per agent: its mean PDMS with the 95% interval, then its PDMS on every scenario (Markdown)."""
    scenarios = sorted({r["scenario"] for r in rows} - {"mean"})
    by_agent: dict[str, dict[str, dict[str, Any]]] = defaultdict(dict)
    for row in rows:
        by_agent[agent_label(row["agent"], (row["mode"], row["traffic"]))][row["scenario"]] = row
    lines = ["| agent | mean PDMS [95% CI] | at fault | " + " | ".join(scenarios) + " |"]
    lines.append("|---|---|---|" + "---|" * len(scenarios))
    # An agent's headline is its mean row, or its only scenario's row.
    headline = {agent: cells.get("mean") or next(iter(cells.values())) for agent, cells in by_agent.items()}
    for agent in sorted(by_agent, key=lambda a: -headline[a]["pdms"]):
        cells, mean = by_agent[agent], headline[agent]
        interval = f"{mean['pdms']:.3f} [{mean['pdms_ci_low']:.3f}, {mean['pdms_ci_high']:.3f}]"
        at_fault = _cell(mean["at_fault_rate"], 3) or "-"
        per_scenario = [_cell(cells[s]["pdms"], 3) if s in cells else "" for s in scenarios]
        lines.append(f"| {agent} | {interval} | {at_fault} | " + " | ".join(per_scenario) + " |")
    Path(path).write_text("\n".join(lines) + "\n")
