"""Teacher losses: imitation (trajectory, status, soft-label KL or focal) and RL status optimisation."""

from __future__ import annotations

from typing import Annotated, Literal

import torch
from pydantic import ConfigDict, Field, NonNegativeFloat, PositiveFloat
from pydantic.dataclasses import dataclass
from torch import nn
from torch.nn import functional as F

from agents.distilldrive.model import STATUS_SCALE
from agents.distilldrive.vocab import MODES_PER_COMMAND
from simbench.control import PLAN_DT, PLAN_STEPS
from simbench.observe.structured import STATUS_DIM, STATUS_SPEED

BRAKING_SHARE = 0.8  # a plan brakes when it covers under this share of the distance at constant speed
LAUNCH_SPEED = 0.5  # m/s: an ego slower than this is standing
LAUNCH_DISTANCE = 3.0  # m: a plan from standing launches when it moves at least this far in its 4 s


@dataclass(frozen=True, config=ConfigDict(extra="forbid", allow_inf_nan=False))
class LossConfig:
    """The `loss` section of a teacher recipe (validated by pydantic, also when built in code)."""

    trajectory_weight: NonNegativeFloat = 2.0
    status_weight: NonNegativeFloat = 3.0
    classification_weight: NonNegativeFloat = 0.5
    classification: Literal["kl", "focal"] = "kl"  # "kl" (0.9 / 0.05 soft labels) or "focal" (hard labels)
    rl_weight: NonNegativeFloat = 1.0  # 0 switches RL status optimisation off
    gamma: Annotated[float, Field(ge=0, le=1)] = 0.95
    speed_range: tuple[NonNegativeFloat, PositiveFloat] = (0.0, 30.0)
    braking_frame_weight: PositiveFloat = 1.0  # trajectory and mode loss weight of frames where the expert brakes
    launch_frame_weight: PositiveFloat = 1.0  # the same for frames where the expert drives off from standing
    # Weights of a plan's x (ahead), y (left) and heading errors in the trajectory L1. A lateral error of
    # half a metre leaves a one-lane ramp while one of several metres ahead is harmless, and the plain L1
    # (1, 1, 1) is dominated by the longitudinal term: larger y and heading weights buy lateral precision.
    axis_weights: tuple[PositiveFloat, PositiveFloat, PositiveFloat] = (1.0, 1.0, 1.0)


def plan_brakes(plan: torch.Tensor, speed: torch.Tensor) -> torch.Tensor:
    """[B] whether each plan's last pose lies short of BRAKING_SHARE of the constant-speed distance.

    Braking for crossing traffic is a small share of the frames (a quarter at the intersection, under 2%
    on highway and merge), and it is what the teacher fits worst; this picks those frames out."""
    return plan[:, -1, :2].norm(dim=-1) < BRAKING_SHARE * speed * PLAN_STEPS * PLAN_DT


def plan_launches(plan: torch.Tensor, speed: torch.Tensor) -> torch.Tensor:
    """[B] whether each plan drives off from standing: speed under LAUNCH_SPEED, last pose at least
    LAUNCH_DISTANCE away. Never a braking frame too (that needs under 0.8 x 0.5 m/s x 4 s = 1.6 m).

    Standing at a crossing, the round-12 teacher stays put in 65% (intersection) and 84% (sumo-intersection)
    of the frames of DAgger rounds 11-12 where the expert drives off, its own training data: it copies
    its own standstill, and waits long after the crossing has cleared."""
    return (speed < LAUNCH_SPEED) & (plan[:, -1, :2].norm(dim=-1) >= LAUNCH_DISTANCE)


def frame_weights(plan: torch.Tensor, speed: torch.Tensor, cfg: LossConfig) -> torch.Tensor:
    """[B] weights (summing to 1) of the trajectory and mode terms: `braking_frame_weight` on the frames
    where the expert's plan brakes, `launch_frame_weight` where it drives off, 1 elsewhere."""
    weight = (
        1.0
        + (cfg.braking_frame_weight - 1.0) * plan_brakes(plan, speed).float()
        + (cfg.launch_frame_weight - 1.0) * plan_launches(plan, speed).float()
    )
    return weight / weight.sum()


def target_modes(anchors: torch.Tensor, plan: torch.Tensor, command: torch.Tensor) -> torch.Tensor:
    """[B, 6] mode indices of the expert's command, nearest anchor (mean L2 over the poses) first."""
    distance = (anchors[None, ..., :2] - plan[:, None, :, :2]).norm(dim=-1).mean(-1)  # [B, 18]
    own = command[:, None] * MODES_PER_COMMAND + torch.arange(MODES_PER_COMMAND)[None]
    order = distance.gather(1, own).argsort(dim=1)
    return own.gather(1, order)


def command_logits(logits: torch.Tensor, command: torch.Tensor) -> torch.Tensor:
    """[B, 6] the logits of each frame's command modes. The mode losses are normalised over these six: over
    all 18 the mass outside the command is learnt from the command alone (the shipped teacher put 0.9997
    on the command's modes), and a distillation target over 18 would mostly teach the command."""
    own = command[:, None] * MODES_PER_COMMAND + torch.arange(MODES_PER_COMMAND)[None]
    return logits.gather(1, own)


def soft_labels(modes: torch.Tensor, command: torch.Tensor) -> torch.Tensor:
    """[B, 6] over the command's modes: 0.9 on the nearest, 0.05 on the next two, ~0 elsewhere (DistillDrive)."""
    local = modes - command[:, None] * MODES_PER_COMMAND
    labels = torch.full((len(modes), MODES_PER_COMMAND), 1e-6)
    labels.scatter_(1, local[:, :1], 0.9)
    labels.scatter_(1, local[:, 1:3], 0.05)
    return labels / labels.sum(1, keepdim=True)


def focal_loss(logits: torch.Tensor, target: torch.Tensor, gamma: float = 2.0) -> torch.Tensor:
    """[B] focal loss of each frame's hard label."""
    log_p = F.log_softmax(logits, -1).gather(1, target[:, None])[:, 0]
    return -((1 - log_p.exp()) ** gamma) * log_p


def imitation_loss(
    out: dict, batch: dict, anchors: torch.Tensor, cfg: LossConfig
) -> tuple[torch.Tensor, torch.Tensor, dict[str, float]]:
    """IL = 2 L1(best mode's trajectory; x, y and heading errors weighted by `axis_weights`) + 3 L1(status)
    + 0.5 KL(soft labels || softmax over the command's six modes); also the best modes.

    The trajectory and mode terms are means over frames weighted by `frame_weights` (weights of 1: the
    paper's plain mean)."""
    plan = batch["expert_plan"]
    modes = target_modes(anchors, plan, batch["command"])
    best = modes[:, 0]
    weight = frame_weights(plan, batch["status"][:, STATUS_SPEED], cfg)
    chosen = out["trajectories"][torch.arange(len(best)), best]
    # multiplying by 1.0 is exact, so the default (1, 1, 1) is the plain L1 bit for bit
    errors = (chosen - plan).abs() * torch.tensor(cfg.axis_weights, dtype=plan.dtype)
    trajectory = (errors.mean((1, 2)) * weight).sum()
    status = F.l1_loss(out["status"], batch["status"] / STATUS_SCALE)
    logits = command_logits(out["logits"], batch["command"])
    if cfg.classification == "kl":
        labels = soft_labels(modes, batch["command"])
        per_frame = F.kl_div(F.log_softmax(logits, -1), labels, reduction="none").sum(-1)
    else:
        per_frame = focal_loss(logits, best - batch["command"] * MODES_PER_COMMAND)
    classification = (per_frame * weight).sum()
    total = cfg.trajectory_weight * trajectory + cfg.status_weight * status + cfg.classification_weight * classification
    return total, best, {"il_traj": trajectory.item(), "il_status": status.item(), "il_cls": classification.item()}


def speed_ranges(batch: dict, cfg: LossConfig) -> torch.Tensor:
    """[B, 2] each frame's speed range: its scenario's (``speed_range`` in the batch, set by the dataset) or
    the recipe's one range for data without it."""
    if "speed_range" in batch:
        return batch["speed_range"]
    return torch.tensor(cfg.speed_range, dtype=torch.float32).expand(len(batch["command"]), 2)


class StatusQNetworks(nn.Module):
    """RL status optimisation: main and target Q-networks on the 10-d status (left / straight / right),
    with learnable weights over the six e^-error rewards."""

    def __init__(self, hidden: int = 64) -> None:
        super().__init__()
        self.main = nn.Sequential(nn.Linear(STATUS_DIM, hidden), nn.ReLU(), nn.Linear(hidden, 3))
        self.target = nn.Sequential(nn.Linear(STATUS_DIM, hidden), nn.ReLU(), nn.Linear(hidden, 3))
        self.reward_logits = nn.Parameter(torch.zeros(6))

    def rewards(self, out: dict, batch: dict, cfg: LossConfig, best: torch.Tensor) -> torch.Tensor:
        """[B, 6]: status error, first-step consistency, speed in range, trajectory, first- and end-point."""
        with torch.no_grad():
            status = out["status"] * STATUS_SCALE
            chosen = out["trajectories"][torch.arange(len(best)), best, :, :2]
            plan = batch["expert_plan"][..., :2]
            speed = status[:, STATUS_SPEED]
            first_step = chosen[:, 0].norm(dim=-1)
            low, high = speed_ranges(batch, cfg).unbind(-1)
            terms = [
                torch.exp(-(out["status"] - batch["status"] / STATUS_SCALE).abs().mean(-1)),
                torch.exp(-(speed * 0.5 - first_step).abs()),
                ((speed > low) & (speed < high)).float(),
                torch.exp(-(chosen - plan).norm(dim=-1).mean(-1)),
                torch.exp(-(chosen[:, 0] - plan[:, 0]).norm(dim=-1)),
                torch.exp(-(chosen[:, -1] - plan[:, -1]).norm(dim=-1)),
            ]
        return torch.stack(terms, -1)

    def loss(self, out: dict, batch: dict, cfg: LossConfig, best: torch.Tensor) -> tuple[torch.Tensor, dict]:
        decision = batch["decision"]
        expert_status = batch["status"] / STATUS_SCALE
        target_fit = F.mse_loss(self.target(expert_status), F.one_hot(decision, 3).float())
        reward = (self.rewards(out, batch, cfg, best) * self.reward_logits.softmax(0)).sum(-1)
        y = reward + cfg.gamma * self.target(expert_status).max(-1).values.detach()
        q = self.main(out["status"]).gather(1, decision[:, None])[:, 0]
        main_fit = F.mse_loss(q, y)
        return main_fit + target_fit, {
            "rl_q": main_fit.item(),
            "rl_target": target_fit.item(),
            "rl_reward": reward.mean().item(),
        }
