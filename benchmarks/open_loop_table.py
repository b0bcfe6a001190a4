"""The README's open-loop table: every shipped teacher / ego-mlp weights file on the validation split of
data/v2 (the expert's own episodes, seeds 36-39 of each scenario), the paper's nuScenes-style metrics.

Usage: python benchmarks/open_loop_table.py [--data data/v2]
"""

from __future__ import annotations

import argparse

import torch

from agents.distilldrive.agent import WEIGHTS, load_model
from agents.distilldrive.data import FrameDataset, split_roots
from agents.distilldrive.model import STATUS_SCALE
from agents.distilldrive.train import open_loop_metrics, select_modes

TEACHERS = (
    "teacher",
    "teacher-dagger15",
    "teacher-dagger14",
    "teacher-dagger13",
    "teacher-dagger12",
    "teacher-dagger11",
    "teacher-dagger10",
    "teacher-dagger9",
    "teacher-dagger8",
    "teacher-dagger7",
    "teacher-dagger6",
    "teacher-dagger5",
    "teacher-dagger4",
    "teacher-dagger3",
    "teacher-dagger2",
    "teacher-dagger1",
    "teacher-bc",
    "teacher-no-rl",
    "teacher-focal",
    "teacher-no-recovery",
)

COLUMNS = (
    "weights",
    "train frames",
    "train time (s)",
    "L2 1 s (m)",
    "L2 2 s (m)",
    "L2 3 s (m)",
    "collision",
    "brake recall",
)


def chosen_plan(name: str, batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict]:
    model, metadata = load_model(WEIGHTS / f"{name}.safetensors")
    if metadata["kind"] == "ego-mlp":
        return model(batch["status"] / STATUS_SCALE, batch["command"]), metadata
    out = model(batch)
    chosen = select_modes(out["logits"], batch["command"])
    return out["trajectories"][torch.arange(len(chosen)), chosen], metadata


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/v2")
    args = parser.parse_args()
    torch.set_num_threads(1)
    _, val = split_roots(args.data, 0.1)
    batch = FrameDataset(val).tensors
    print(f"{args.data} validation split: {len(batch['command'])} frames, {len(val)} episodes")
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * len(COLUMNS))
    for name in (*TEACHERS, "ego-mlp"):
        with torch.no_grad():
            plan, metadata = chosen_plan(name, batch)
        m = open_loop_metrics(plan, batch)
        print(
            f"| `{name}` | {metadata['train_frames']} | {metadata['train_time_s']:.0f} | {m['l2_1s']:.2f} "
            f"| {m['l2_2s']:.2f} | {m['l2_3s']:.2f} | {100 * m['collision_rate']:.1f}% "
            f"| {100 * m['brake_recall']:.0f}% |"
        )


if __name__ == "__main__":
    main()
