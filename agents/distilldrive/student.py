"""The DistillDrive student: a BEV raster in, the teacher's planning decoder and heads on BEV tokens out.

BEV uint8 [B, C, H, W] -> CNN -> tokens [B, (H/8)(W/8), D] with a learned position embedding
-> agent queries [B, Q, D] decoded from the tokens (detection and motion heads, trained against the
stored agent boxes and futures) -> the teacher's PlanningHead class with the agent queries in the agents'
place and the BEV tokens in the lanes' place -> mode logits [B, 18], trajectories [B, 18, 8, 3], status.

The student's own motion reaches it through the ego memory, built from its 10-d status alone (never its
recorded past poses): it sees the raster, the command and its status, nothing the simulator knows privately.
"""

from __future__ import annotations

from typing import Literal

import torch
from pydantic import ConfigDict, Field, PositiveInt
from pydantic.dataclasses import dataclass
from torch import nn

from agents.distilldrive.model import EGO_SCALE, PlanningHead, TeacherConfig, mlp
from simbench.control import PLAN_STEPS
from simbench.observe.bev import CHANNELS
from simbench.observe.structured import EGO_HISTORY_FEATURES, STATUS_ACCEL, STATUS_SPEED, STATUS_YAW_RATE

DETECTION_FEATURES = 6  # x / 50, y / 50, cos, sin, length / 5, width / 5 (the teacher's agent scales)
HISTORY = 4  # ego memory frames, as the teacher's
HISTORY_STRIDE_S = 0.5  # their spacing, as the teacher's


@dataclass(frozen=True, config=ConfigDict(extra="forbid"))
class StudentConfig:
    """The `model` section of a student recipe; stored in the weights file to rebuild the network."""

    planner: TeacherConfig = TeacherConfig()  # must equal the teacher's for the decoder distillation
    channels: PositiveInt = len(CHANNELS)
    stem_channels: PositiveInt = 32
    agent_queries: PositiveInt = 16
    agent_layers: PositiveInt = 2
    generative: bool = True  # the Gaussian generative module (off: the paper's "none" row)
    zeta: float = Field(0.5, ge=0.0)  # scale of the future branch's noise in training
    # The ego memory: "speed" holds only the current frame (the speed); "status" adds the past frames
    # dead-reckoned from the status's speed, acceleration and yaw rate, so the planner sees how it turns.
    # The default is "speed" because weights files written before this field existed were trained so.
    ego_memory: Literal["speed", "status"] = "speed"


class BevEncoder(nn.Module):
    """A small CNN, stride 8: a 4x4 patch stem, then 3x3 convolutions; tokens plus a position embedding."""

    def __init__(self, cfg: StudentConfig, size: int) -> None:
        super().__init__()
        dim, stem = cfg.planner.dim, cfg.stem_channels
        self.net = nn.Sequential(
            nn.Conv2d(cfg.channels, stem, 4, stride=4),
            nn.ReLU(),
            nn.Conv2d(stem, dim, 3, padding=1),
            nn.ReLU(),
            nn.Conv2d(dim, dim, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(dim, dim, 3, padding=1),
        )
        self.position = nn.Parameter(torch.randn(1, (size // 8) ** 2, dim) * 0.02)

    def forward(self, bev: torch.Tensor) -> torch.Tensor:
        x = self.net(bev.float() / 255.0)
        return x.flatten(2).transpose(1, 2) + self.position


class GenerativeModule(nn.Module):
    """DistillDrive's Gaussian generative module on instance features x [B, N, D].

    Present branch N(mu_p, var_p) from x alone; future branch N(mu_f, var_f) from x and an encoding of the
    instance's future (the expert's plan for the ego's mode queries, the matched agent's recorded future
    for an agent query). Training samples z = mu_f + zeta sigma_f eps; inference takes z = mu_p, no noise,
    so episodes stay bit-exact. z is fused back with a GRU cell and a residual: x + GRU(z, x)."""

    def __init__(self, dim: int, steps: int = PLAN_STEPS) -> None:
        super().__init__()
        self.present = mlp(dim, dim, 2 * dim)
        self.future_encoder = mlp(2 * steps, dim, dim)
        self.future = mlp(2 * dim, dim, 2 * dim)
        self.fuse = nn.GRUCell(dim, dim)

    def forward(
        self, x: torch.Tensor, future: torch.Tensor | None, valid: torch.Tensor | None, zeta: float
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """x [B, N, D], future [B, N, 8, 2] metres (or None at inference), valid [B, N] -> (x', KL or None)."""
        mu_p, logvar_p = self.present(x).chunk(2, -1)
        kl = None
        if future is None:
            z = mu_p
        else:
            encoded = self.future_encoder(future.flatten(-2) / 50.0)
            mu_f, logvar_f = self.future(torch.cat([x, encoded], -1)).chunk(2, -1)
            z = mu_f + zeta * (0.5 * logvar_f).exp() * torch.randn_like(mu_f)
            kl_per = gaussian_kl(mu_f, logvar_f, mu_p, logvar_p)  # [B, N]
            z = torch.where(valid[..., None], z, mu_p)  # no future recorded: the present branch
            kl = (kl_per * valid).sum() / valid.sum().clamp(min=1)
        out = self.fuse(z.reshape(-1, z.shape[-1]), x.reshape(-1, x.shape[-1])).reshape(x.shape)
        return x + out, kl


def gaussian_kl(mu_q: torch.Tensor, logvar_q: torch.Tensor, mu_p: torch.Tensor, logvar_p: torch.Tensor) -> torch.Tensor:
    """KL(N(mu_q, var_q) || N(mu_p, var_p)) of diagonal Gaussians, summed over the last dimension."""
    var_q, var_p = logvar_q.exp(), logvar_p.exp()
    return 0.5 * (logvar_p - logvar_q + (var_q + (mu_q - mu_p) ** 2) / var_p - 1.0).sum(-1)


def current_frame_memory(status: torch.Tensor) -> torch.Tensor:
    """[B, 10] status -> the ego memory [B, 4, 6] with only the current frame valid (x, y, cos, sin, speed,
    valid = 0, 0, 1, 0, speed, 1): the teacher's ego memory under its past-motion dropout."""
    memory = torch.zeros(len(status), HISTORY, EGO_HISTORY_FEATURES)
    memory[:, -1, 2] = 1.0
    memory[:, -1, 4] = status[:, STATUS_SPEED]
    memory[:, -1, 5] = 1.0
    return memory


def status_memory(status: torch.Tensor) -> torch.Tensor:
    """[B, 10] status -> the ego memory [B, 4, 6] in the teacher's format, every frame valid: the past poses
    dead-reckoned backwards at the current speed and yaw rate (a constant turn, in the current ego frame),
    the past speeds from the current acceleration. The yaw rate is what damps a lateral oscillation, and
    the raster's ego boxes, 0.5 s apart at 0.75 m per pixel, are too coarse to show it."""
    speed, yaw_rate = status[:, STATUS_SPEED, None], status[:, STATUS_YAW_RATE, None]
    t = -HISTORY_STRIDE_S * torch.arange(HISTORY - 1, -1, -1, dtype=status.dtype)  # [-1.5, -1, -0.5, 0] s
    heading = yaw_rate * t
    # arc of a constant turn: x = v sin(w t) / w, y = v (1 - cos(w t)) / w, with the straight line as w -> 0
    small = yaw_rate.abs() < 1e-4
    safe = torch.where(small, torch.ones_like(yaw_rate), yaw_rate)
    x = torch.where(small, speed * t, speed * torch.sin(heading) / safe)
    y = torch.where(small, 0.5 * speed * yaw_rate * t**2, speed * (1 - torch.cos(heading)) / safe)
    past_speed = (speed + status[:, STATUS_ACCEL, None] * t).clamp(min=0.0)
    valid = torch.ones_like(x)
    return torch.stack([x, y, torch.cos(heading), torch.sin(heading), past_speed, valid], -1)


EGO_MEMORY = {"speed": current_frame_memory, "status": status_memory}


class Student(nn.Module):
    def __init__(self, cfg: StudentConfig, anchors: torch.Tensor, bev_size: int) -> None:
        super().__init__()
        self.cfg = cfg
        dim = cfg.planner.dim
        self.encoder = BevEncoder(cfg, bev_size)
        self.agent_queries = nn.Parameter(torch.randn(cfg.agent_queries, dim) * 0.02)
        layer = nn.TransformerDecoderLayer(dim, cfg.planner.heads, 2 * dim, dropout=0.0, batch_first=True)
        self.agent_decoder = nn.TransformerDecoder(layer, cfg.agent_layers)
        self.detection = mlp(dim, dim, 1 + DETECTION_FEATURES)  # objectness logit and box
        self.motion = mlp(dim, dim, PLAN_STEPS * 2)  # future xy / 50 in the current ego frame
        self.planner = PlanningHead(cfg.planner, anchors)
        if cfg.generative:
            self.agent_generative = GenerativeModule(dim)
            self.ego_generative = GenerativeModule(dim)

    def perceive(self, bev: torch.Tensor) -> dict[str, torch.Tensor]:
        """BEV tokens, agent queries and their detection and motion outputs (matched before planning)."""
        tokens = self.encoder(bev)
        b = tokens.shape[0]
        instances = self.agent_decoder(self.agent_queries[None].expand(b, -1, -1), tokens)
        detection = self.detection(instances)
        return {
            "bev_tokens": tokens,
            "agent_features": instances,  # before the generative module: what L_en distils
            "objectness": detection[..., 0],
            "boxes": detection[..., 1:],
            "motion": self.motion(instances).reshape(b, -1, PLAN_STEPS, 2) * 50.0,
        }

    def plan(self, perception: dict, status: torch.Tensor, targets: dict | None = None) -> dict:
        """The planning decoder on the perception's tokens and agent queries. targets (training, for the
        generative module's future branch): the expert's plan [B, 8, 3] and, per agent query, its matched
        agent's future [B, Q, 8, 2] and whether it has one [B, Q]."""
        tokens, instances = perception["bev_tokens"], perception["agent_features"]
        b = tokens.shape[0]
        kls: list[torch.Tensor] = []
        refine = None
        if self.cfg.generative:
            train = targets is not None and self.training
            future = targets["agent_future"] if train else None
            valid = targets["agent_future_valid"] if train else None
            instances, kl = self.agent_generative(instances, future, valid, self.cfg.zeta)
            plan_future = (
                targets["expert_plan"][:, None, :, :2].expand(-1, self.cfg.planner.modes, -1, -1) if train else None
            )

            def refine(q: torch.Tensor) -> torch.Tensor:
                every = torch.ones(q.shape[:2], dtype=torch.bool)
                refined, ego_kl = self.ego_generative(q, plan_future, every, self.cfg.zeta)
                kls.extend(k for k in (kl, ego_kl) if k is not None)
                return refined

        memory = EGO_MEMORY[self.cfg.ego_memory](status) * EGO_SCALE
        token_pad = torch.zeros(b, tokens.shape[1], dtype=torch.bool)
        agent_pad = torch.zeros(b, instances.shape[1], dtype=torch.bool)
        out = perception | self.planner(memory, instances, agent_pad, tokens, token_pad, refine=refine)
        if kls:
            out["generative_kl"] = torch.stack(kls).mean()
        return out

    def forward(self, batch: dict[str, torch.Tensor], targets: dict | None = None) -> dict:
        return self.plan(self.perceive(batch["bev"]), batch["status"], targets)
