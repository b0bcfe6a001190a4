"""Trainer registry: `simbench train NAME` runs the callable registered as NAME under 'simbench.trainers'.

Trainers live with their agents (agents -> simbench, never back), e.g.
``teacher = "agents.distilldrive.train:train_teacher"``; each takes (config_path, out_dir or None).
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import entry_points
from pathlib import Path

from simbench.errors import UserError

TRAINER_GROUP = "simbench.trainers"

Trainer = Callable[[Path, Path | None], None]


def registered_trainers() -> dict[str, str]:
    return {ep.name: ep.value for ep in entry_points(group=TRAINER_GROUP)}


def load_trainer(name: str) -> Trainer:
    for ep in entry_points(group=TRAINER_GROUP):
        if ep.name == name:
            return ep.load()
    valid = ", ".join(sorted(registered_trainers())) or "(none installed)"
    raise UserError(f"unknown trainer '{name}'. Valid names: {valid}")
