"""Collected shards as a torch Dataset; the split is by seed so no episode is in both train and validation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from simbench.errors import UserError

TEACHER_KEYS = (
    "agents",
    "agent_mask",
    "lanes",
    "lane_mask",
    "lane_types",
    "ego_history",
    "status",
    "command",
    "expert_plan",
    "decision",
    "agent_future",
    "agent_future_valid",
)


def shard_paths(root: Path, scenarios: list[str] | None = None) -> list[Path]:
    manifest = root / "manifest.json"
    if not manifest.exists():
        raise UserError(f"no dataset at {root}: manifest.json missing (create one with `simbench collect`)")
    shards = [root / s for s in json.loads(manifest.read_text())["shards"]]
    return [p for p in shards if scenarios is None or p.parent.name in scenarios]


def seed_of(path: Path) -> int:
    return int(path.stem.removeprefix("seed"))


class FrameDataset(Dataset):
    """All frames of the given shards in memory, as float32 / bool / int64 tensors."""

    def __init__(self, paths: list[Path], keys: tuple[str, ...] = TEACHER_KEYS, recovery_data: bool = True) -> None:
        if not paths:
            raise UserError("the dataset split is empty: collect more episodes or change the validation share")
        arrays: dict[str, list[np.ndarray]] = {key: [] for key in keys}
        for path in paths:
            with np.load(path) as shard:
                if not recovery_data and shard["noisy"].any():
                    continue  # an episode with injected control noise
                for key in keys:
                    arrays[key].append(shard[key])
        self.tensors = {key: torch.from_numpy(np.concatenate(value)) for key, value in arrays.items()}
        for key, tensor in self.tensors.items():
            if tensor.dtype == torch.float64:
                self.tensors[key] = tensor.float()

    def __len__(self) -> int:
        return len(self.tensors["command"])

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        return {key: tensor[index] for key, tensor in self.tensors.items()}


def split_roots(
    roots: str | list[str], validation_share: float, scenarios: list[str] | None = None
) -> tuple[list[Path], list[Path]]:
    """Train / validation shards of one or several dataset folders, each split on its own (so adding a
    DAgger folder leaves the expert data's validation split unchanged)."""
    train, val = [], []
    for root in [roots] if isinstance(roots, str) else roots:
        own_train, own_val = split(shard_paths(Path(root), scenarios), validation_share)
        train += own_train
        val += own_val
    return train, val


def split(paths: list[Path], validation_share: float) -> tuple[list[Path], list[Path]]:
    """Per scenario, the highest seeds go to validation."""
    train, val = [], []
    for scenario in sorted({p.parent.name for p in paths}):
        own = sorted((p for p in paths if p.parent.name == scenario), key=seed_of)
        n_val = max(1, int(round(validation_share * len(own)))) if len(own) > 1 else 0
        train += own[: len(own) - n_val]
        val += own[len(own) - n_val :]
    return train, val


def oversample(paths: list[Path], repeats: dict[str, int], source: str) -> list[Path]:
    """The shards, those of each named scenario repeated ``repeats[scenario]`` times (the others once). A
    crossing's rare decisions (slow down for the car from the side) would otherwise be drowned by the
    motorway's many easy frames."""
    if not isinstance(repeats, dict):
        raise UserError(f"{source}: field 'oversample': expected a mapping like {{intersection: 3}}, got {repeats!r}")
    present = {p.parent.name for p in paths}
    for scenario, times in repeats.items():
        if scenario not in present:
            raise UserError(f"{source}: field 'oversample': no training shards of '{scenario}'; have {sorted(present)}")
        if isinstance(times, bool) or not isinstance(times, int) or times < 1:
            raise UserError(f"{source}: field 'oversample': '{scenario}' must repeat a whole number >= 1 of times")
    return [p for p in paths for _ in range(repeats.get(p.parent.name, 1))]
