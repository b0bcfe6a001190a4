"""The three evaluation settings of one agent on one scene: what moves the ego, and what moves the others.

- closed loop, reactive traffic (the default): the ego drives; the simulator's traffic reacts to it
  (nuPlan's CLS-R).
- closed loop, replayed traffic: the ego drives; the other agents and the signals follow the reference
  planner's recorded episode of the same scenario and seed, whatever the ego does (nuPlan's CLS-NR).
- open loop: the ego is moved along that recorded episode and each plan is scored on its own against the
  log (NAVSIM's one-plan-per-scene scoring, nuPlan's OLS); the traffic is the log's by construction.

Results carry the setting as ``mode`` and ``traffic``; records written before settings existed are closed
loop with reactive traffic.
"""

from __future__ import annotations

from typing import Any

from simbench.errors import UserError

CLOSED_LOOP, OPEN_LOOP = "closed-loop", "open-loop"
REACTIVE, REPLAY = "reactive", "replay"
MODES = (CLOSED_LOOP, OPEN_LOOP)
TRAFFIC = (REACTIVE, REPLAY)
SETTINGS = ((CLOSED_LOOP, REACTIVE), (CLOSED_LOOP, REPLAY), (OPEN_LOOP, REPLAY))  # in the order tables show them
DEFAULT_SETTING = SETTINGS[0]


def resolve_setting(mode: str, traffic: str | None) -> tuple[str, str]:
    """(mode, traffic) from the user's choice; traffic defaults to the mode's own (replay for open loop)."""
    if mode not in MODES:
        raise UserError(f"unknown mode '{mode}'; choose {' or '.join(MODES)}")
    if traffic is None:
        traffic = REPLAY if mode == OPEN_LOOP else REACTIVE
    if traffic not in TRAFFIC:
        raise UserError(f"unknown traffic '{traffic}'; choose {' or '.join(TRAFFIC)}")
    if (mode, traffic) not in SETTINGS:
        raise UserError(
            "open loop moves the ego along the recorded episode, so the other agents are that episode's too: "
            "--mode open-loop goes with --traffic replay only"
        )
    return mode, traffic


def setting_of(record: dict[str, Any]) -> tuple[str, str]:
    """A result record's (mode, traffic)."""
    return record.get("mode", CLOSED_LOOP), record.get("traffic", REACTIVE)


def setting_label(mode: str, traffic: str) -> str:
    """Short name of a setting for tables: 'reactive', 'replay', 'open-loop'."""
    return mode if mode == OPEN_LOOP else traffic
