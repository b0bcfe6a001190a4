"""Student losses: perception (Hungarian-matched detection, motion) and distillation from the teacher.

L = L_IL + kd_weight (L_en + L_de + L_cls) + generative_weight L_DS + rl_weight L_RL + detection + motion,
each term weighted (0 switches it off) in the recipe's `distill` section (DistillDrive: 0.5, 1, 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from pydantic import ConfigDict, NonNegativeFloat
from pydantic.dataclasses import dataclass as pydantic_dataclass
from scipy.optimize import linear_sum_assignment
from torch import nn
from torch.nn import functional as F

from agents.distilldrive.losses import command_logits
from simbench.observe.bev import BevConfig

BOX_SCALE = torch.tensor([1 / 50, 1 / 50, 1, 1, 1 / 5, 1 / 5])  # x, y, cos, sin, length, width -> O(1)


@pydantic_dataclass(frozen=True, config=ConfigDict(extra="forbid", allow_inf_nan=False))
class DistillConfig:
    """The `distill` section of a student recipe: the weight of every term beside the teacher's IL and RL."""

    kd_weight: NonNegativeFloat = 0.5  # the paper's L_KD weight, over the three terms below
    instance_weight: NonNegativeFloat = 1.0  # L_en: matched agent queries against the teacher's agent tokens
    decoder_weight: NonNegativeFloat = 1.0  # L_de: adapter(student mode features) against the teacher's
    classification_weight: NonNegativeFloat = 1.0  # L_cls: KL(teacher || student) over the command's modes
    generative_weight: NonNegativeFloat = 1.0  # L_DS: KL(future || present) of the generative module
    detection_weight: NonNegativeFloat = 1.0
    motion_weight: NonNegativeFloat = 1.0
    hungarian: bool = True  # off: query i takes the i-th nearest agent (a fixed assignment)

    @property
    def uses_teacher(self) -> bool:
        weights = (self.instance_weight, self.decoder_weight, self.classification_weight)
        return self.kd_weight > 0 and any(w > 0 for w in weights)


@dataclass(frozen=True)
class Matches:
    """Which agent query stands for which stored agent slot: three aligned index tensors."""

    frame: torch.Tensor
    query: torch.Tensor
    slot: torch.Tensor


def agents_in_raster(agents: torch.Tensor, agent_mask: torch.Tensor, bev: BevConfig) -> torch.Tensor:
    """[B, N] the agents present now whose centre lies inside the raster (the ones the student can see)."""
    x, y = agents[..., -1, 0], agents[..., -1, 1]
    half_width = bev.size * bev.resolution / 2
    return agent_mask & (x < bev.metres_ahead) & (x > -bev.metres_behind) & (y.abs() < half_width)


def target_boxes(agents: torch.Tensor) -> torch.Tensor:
    """[B, N, 6] the current boxes of the stored agents, scaled like the detection head's output."""
    now = agents[..., -1, :]
    return torch.cat([now[..., :4], now[..., 6:8]], -1) * BOX_SCALE


def match(
    objectness: torch.Tensor, boxes: torch.Tensor, targets: torch.Tensor, visible: torch.Tensor, hungarian: bool
) -> Matches:
    """DETR's bipartite matching per frame (scipy's linear_sum_assignment on L1 box cost minus objectness
    probability), or without Hungarian matching a fixed assignment: query i takes the i-th nearest agent."""
    frames, queries, slots = [], [], []
    probability = objectness.detach().sigmoid()
    for b in range(len(targets)):
        candidates = torch.nonzero(visible[b])[:, 0]
        if len(candidates) == 0:
            continue
        if hungarian:
            cost = (boxes[b].detach()[:, None] - targets[b, candidates][None]).abs().sum(-1) - probability[b][:, None]
            rows, cols = linear_sum_assignment(cost.numpy())
        else:
            nearest = targets[b, candidates, :2].norm(dim=-1).argsort().numpy()
            cols = nearest[: boxes.shape[1]]
            rows = np.arange(len(cols))
        frames.append(np.full(len(rows), b))
        queries.append(rows)
        slots.append(candidates.numpy()[cols])
    if not frames:
        empty = torch.zeros(0, dtype=torch.long)
        return Matches(empty, empty, empty)
    return Matches(*(torch.from_numpy(np.concatenate(part)).long() for part in (frames, queries, slots)))


def matched_futures(matches: Matches, batch: dict, queries: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Per agent query, its matched agent's recorded future [B, Q, 8, 2] and whether all 8 steps exist [B, Q]."""
    b = len(batch["command"])
    future = torch.zeros(b, queries, *batch["agent_future"].shape[2:3], 2)
    valid = torch.zeros(b, queries, dtype=torch.bool)
    future[matches.frame, matches.query] = batch["agent_future"][matches.frame, matches.slot, :, :2]
    valid[matches.frame, matches.query] = batch["agent_future_valid"][matches.frame, matches.slot].all(-1)
    return future, valid


def perception_loss(
    out: dict, batch: dict, matches: Matches, targets: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """(detection, motion): objectness BCE over every query plus L1 of the matched boxes; L1 of the matched
    queries' motion against the recorded future positions (metres / 50) where they exist."""
    objectness_target = torch.zeros_like(out["objectness"])
    objectness_target[matches.frame, matches.query] = 1.0
    detection = F.binary_cross_entropy_with_logits(out["objectness"], objectness_target)
    if len(matches.frame) == 0:
        zero = out["boxes"].sum() * 0.0
        return detection + zero, zero
    box_error = (out["boxes"][matches.frame, matches.query] - targets[matches.frame, matches.slot]).abs().mean()
    predicted = out["motion"][matches.frame, matches.query]  # [M, 8, 2]
    recorded = batch["agent_future"][matches.frame, matches.slot, :, :2]
    valid = batch["agent_future_valid"][matches.frame, matches.slot]  # [M, 8]
    motion = ((predicted - recorded).abs().sum(-1) / 50.0 * valid).sum() / valid.sum().clamp(min=1)
    return detection + box_error, motion


class DecoderAdapter(nn.Module):
    """Linear-ReLU-Linear from the student's mode features to the teacher's; used only in training."""

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.net = nn.Sequential(nn.Linear(dim, dim), nn.ReLU(), nn.Linear(dim, dim))

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.net(features)


def instance_distillation(
    student_features: torch.Tensor, teacher_tokens: torch.Tensor, matches: Matches
) -> torch.Tensor:
    """L_en: relative MSE of each matched agent query against the teacher's token of the same agent. The anchors' raw
    queries carry no scene information, so the instances the two models share are the agents."""
    if len(matches.frame) == 0:
        return student_features.sum() * 0.0
    student = student_features[matches.frame, matches.query]
    teacher = teacher_tokens[matches.frame, matches.slot].float()
    return relative_mse(student, teacher)


def decoder_distillation(
    student_features: torch.Tensor, teacher_features: torch.Tensor, adapter: DecoderAdapter
) -> torch.Tensor:
    """L_de: relative MSE of adapter(student mode features) [B, layers, 18, D] against the teacher's."""
    return relative_mse(adapter(student_features), teacher_features.float())


def relative_mse(student: torch.Tensor, teacher: torch.Tensor) -> torch.Tensor:
    """MSE over the teacher's mean square: 1 for a student that outputs zeros, whatever the teacher's feature
    scale (its decoder features' mean square is ~9), so the feature terms weigh like the others."""
    return F.mse_loss(student, teacher) / teacher.pow(2).mean().clamp(min=1e-6)


def classification_distillation(
    student_logits: torch.Tensor, teacher_logits: torch.Tensor, command: torch.Tensor
) -> torch.Tensor:
    """L_cls: KL(teacher || student) of the mode probabilities over the command's six modes, mean over frames."""
    teacher = F.softmax(command_logits(teacher_logits.float(), command), -1)
    student = F.log_softmax(command_logits(student_logits, command), -1)
    return F.kl_div(student, teacher, reduction="batchmean")
