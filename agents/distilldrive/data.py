"""Collected shards as a torch Dataset; the split is by seed so no episode is in both train and validation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from simbench.errors import UserError
from simbench.observe.bev import CHANNELS, GREY_CHANNELS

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


def _manifest(root: Path) -> dict:
    return json.loads((root / "manifest.json").read_text())


def speed_range_of(shard: Path, frames: int) -> np.ndarray:
    """[frames, 2] the speed range of the shard's scenario (from its dataset's manifest): the RL status term
    rewards a speed inside it, so a crossing's frames are not judged by the motorway's range."""
    low, high = _manifest(shard.parent.parent)["scenarios"][shard.parent.name]["speed_range"]
    return np.tile(np.array([low, high], np.float32), (frames, 1))


def shard_paths(root: Path, scenarios: list[str] | None = None) -> list[Path]:
    manifest = root / "manifest.json"
    if not manifest.exists():
        raise UserError(f"no dataset at {root}: manifest.json missing (create one with `simbench collect`)")
    shards = [root / s for s in _manifest(root)["shards"]]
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
                arrays.setdefault("speed_range", []).append(speed_range_of(path, len(shard["command"])))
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


STUDENT_KEYS = (
    "status",
    "command",
    "expert_plan",
    "decision",
    "agent_mask",
    "agent_future",
    "agent_future_valid",
)
TEACHER_INPUTS = ("agents", "agent_mask", "lanes", "lane_mask", "lane_types", "ego_history")
GREY = [CHANNELS.index(name) for name in GREY_CHANNELS]  # raster channels kept as bytes
BINARY = [i for i in range(len(CHANNELS)) if i not in GREY]  # raster channels bit-packed


class StudentFrames:
    """The student's frames of many shards, compact in memory: the raster's binary channels bit-packed (eight
    pixels a byte), its two grey channels as bytes, the agents' current step only, and the frozen teacher's
    outputs on the same frames (computed once per shard from its stored structured inputs, half precision)
    in place of the structured inputs themselves. A 96 x 96 frame takes about 52 KB
    (measured) instead of about 125 KB."""

    def __init__(self, teacher: torch.nn.Module | None) -> None:
        self.teacher = teacher
        self.shards: dict[Path, dict[str, np.ndarray]] = {}
        self.bev_shape: tuple[int, ...] | None = None

    def add(self, paths: list[Path]) -> None:
        """Load the shards not loaded yet."""
        for path in paths:
            if path in self.shards:
                continue
            with np.load(path) as shard:
                frames = {key: shard[key] for key in STUDENT_KEYS}
                bev = shard["bev"]
                if self.bev_shape is None:
                    self.bev_shape = bev.shape[1:]
                if bev.shape[1:] != self.bev_shape or bev.shape[1] != len(CHANNELS):
                    raise UserError(f"{path}: raster of shape {bev.shape[1:]}, the other shards' is {self.bev_shape}")
                frames["bev_bits"] = np.packbits(bev[:, BINARY] > 0, axis=1)
                frames["bev_grey"] = bev[:, GREY]
                frames["agents_now"] = shard["agents"][:, :, -1:]
                if self.teacher is not None:
                    frames |= self._teacher_outputs({key: shard[key] for key in TEACHER_INPUTS})
            frames["speed_range"] = speed_range_of(path, len(frames["command"]))
            self.shards[path] = frames

    @torch.no_grad()
    def _teacher_outputs(self, inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        batch = {key: torch.from_numpy(value) for key, value in inputs.items()}
        out = self.teacher(batch)
        return {
            "teacher_agent_tokens": out["agent_tokens"].half().numpy(),
            "teacher_decoder_features": out["decoder_features"].half().numpy(),
            "teacher_logits": out["logits"].numpy(),
        }

    def select(self, paths: list[Path]) -> dict[str, np.ndarray]:
        """The named shards' frames concatenated (for one epoch's batches)."""
        parts = [self.shards[p] for p in paths]
        return {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}

    def batches(self, frames: dict[str, np.ndarray], batch_size: int, generator: torch.Generator | None):
        """Batches of tensors, shuffled with generator (None: in order), the raster unpacked to uint8."""
        n = len(frames["command"])
        order = torch.randperm(n, generator=generator).numpy() if generator is not None else np.arange(n)
        channels, height, width = self.bev_shape
        for start in range(0, n, batch_size):
            rows = np.sort(order[start : start + batch_size])
            bev = np.empty((len(rows), channels, height, width), np.uint8)
            bits = np.unpackbits(frames["bev_bits"][rows], axis=1, count=len(BINARY))
            bev[:, BINARY] = bits * np.uint8(255)
            bev[:, GREY] = frames["bev_grey"][rows]
            batch = {key: torch.from_numpy(value[rows]) for key, value in frames.items() if not key.startswith("bev")}
            batch["agents"] = batch.pop("agents_now")
            batch["bev"] = torch.from_numpy(bev)
            yield batch
