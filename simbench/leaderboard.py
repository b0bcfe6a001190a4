"""Leaderboard: aggregate JSONL episode records into one row per agent x scenario (plus a mean per agent)."""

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


def read_results(paths: Iterable[str | Path]) -> list[dict[str, Any]]:
    """Episode records from JSONL files; a truncated last line (an interrupted run) is dropped with a warning.
    A later record for the same (agent, scenario, seed) replaces an earlier one."""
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
            records[(record["agent"], record["scenario"], record["seed"])] = record
    return list(records.values())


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


def _mean(values: list[float]) -> float:
    return sum(values) / len(values) if values else 0.0


def _row(agent: str, scenario: str, records: list[dict[str, Any]]) -> dict[str, Any]:
    row: dict[str, Any] = {
        "agent": agent,
        "scenario": scenario,
        "episodes": len(records),
        "failures": sum(1 for r in records if r.get("failure")),
    }
    for key in ("nc", "dac", "ttc", "comfort", "ep", "pdms"):  # failed episodes count as 0 (their stored scores)
        row[key] = _mean([float(r[key]) for r in records])
    row["collision_rate"] = _mean([float(bool(r["any_collision"])) for r in records])
    row["at_fault_rate"] = _mean([float(bool(r["at_fault_collision"])) for r in records])
    for key in EXTRA_COLUMNS:
        row[key] = _mean([float(r.get(key, 1.0 if key == "tlc" else 0.0) or 0.0) for r in records])
    return row


def build_leaderboard(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for record in records:
        groups[(record["agent"], record["scenario"])].append(record)
    rows = []
    for agent in sorted({a for a, _ in groups}):
        scenario_rows = [_row(agent, s, groups[(agent, s)]) for a, s in sorted(groups) if a == agent]
        rows.extend(scenario_rows)
        if len(scenario_rows) > 1:  # the mean of the per-scenario scores, so each scenario weighs the same
            mean = {
                "agent": agent,
                "scenario": "mean",
                "episodes": sum(r["episodes"] for r in scenario_rows),
                "failures": sum(r["failures"] for r in scenario_rows),
            }
            for key in COLUMNS[4:] + EXTRA_COLUMNS:
                mean[key] = _mean([r[key] for r in scenario_rows])
            rows.append(mean)
    return rows


def write_csv(rows: list[dict[str, Any]], path: str | Path) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS + EXTRA_COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in row.items()})


def write_markdown(rows: list[dict[str, Any]], path: str | Path) -> None:
    """The leaderboard columns (plus TLC) as a Markdown table, for READMEs and papers."""
    columns = COLUMNS + ["tlc"]
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        cells = [f"{row[c]:.3f}" if isinstance(row[c], float) else str(row[c]) for c in columns]
        lines.append("| " + " | ".join(cells) + " |")
    Path(path).write_text("\n".join(lines) + "\n")
