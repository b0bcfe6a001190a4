"""The DistillDrive teacher: agent / lane encoders, a planning decoder over 18 anchor queries, and heads.

Shapes (B = batch): agents [B, N_A, T, 9], lanes [B, N_L, N_P, 8], ego history [B, T, 6]
-> mode logits [B, 18], trajectories [B, 18, 8, 3] (ego frame), ego status [B, 10].
"""

from __future__ import annotations

import math

import torch
from pydantic import ConfigDict, PositiveInt
from pydantic.dataclasses import dataclass
from torch import nn

from simbench.observe.structured import AGENT_FEATURES, EGO_HISTORY_FEATURES, LANE_FEATURES, STATUS_DIM

# Fixed input scales so every feature is O(1): metres / 50, speeds / 30, sizes / 5.
AGENT_SCALE = torch.tensor([1 / 50, 1 / 50, 1, 1, 1 / 30, 1 / 30, 1 / 5, 1 / 5, 1])
LANE_SCALE = torch.tensor([1 / 50, 1 / 50, 1, 1, 1 / 4, 1, 1, 1])
EGO_SCALE = torch.tensor([1 / 50, 1 / 50, 1, 1, 1 / 30, 1])
STATUS_SCALE = torch.tensor([3.0, 3.0, 1, 1, 1, 0.5, 30.0, 1, 1, 0.5])  # targets are predicted / these


@dataclass(frozen=True, config=ConfigDict(extra="forbid"))
class TeacherConfig:
    """The `model` section of a teacher recipe; stored in the weights file to rebuild the network."""

    dim: PositiveInt = 64
    heads: PositiveInt = 4
    decoder_layers: PositiveInt = 2
    agent_layers: PositiveInt = 1
    lane_types: PositiveInt = 3
    modes: PositiveInt = 18
    steps: PositiveInt = 8
    sine_frequencies: PositiveInt = 8

    def __post_init__(self) -> None:
        if self.dim % self.heads:
            raise ValueError(f"dim ({self.dim}) must be a multiple of heads ({self.heads})")


def sine_embedding(x: torch.Tensor, frequencies: int) -> torch.Tensor:
    """[..., F] -> [..., F * 2 * frequencies] sinusoidal features at octave-spaced frequencies."""
    scales = 2.0 ** torch.arange(frequencies, device=x.device, dtype=x.dtype) * (math.pi / 32.0)
    angles = x[..., None] * scales
    return torch.cat([angles.sin(), angles.cos()], -1).flatten(-2)


def mlp(inputs: int, hidden: int, outputs: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(), nn.Linear(hidden, outputs))


class AgentEncoder(nn.Module):
    """Per-step MLP + sinusoidal time encoding, a transformer over the T steps, the last valid step out."""

    def __init__(self, cfg: TeacherConfig, history: int = 4) -> None:
        super().__init__()
        self.embed = mlp(AGENT_FEATURES, cfg.dim, cfg.dim)
        self.register_buffer(
            "time",
            sine_embedding(torch.arange(history, dtype=torch.float32)[:, None] * 8, cfg.dim // 2),
            persistent=False,
        )
        layer = nn.TransformerEncoderLayer(cfg.dim, cfg.heads, 2 * cfg.dim, dropout=0.0, batch_first=True)
        self.temporal = nn.TransformerEncoder(layer, cfg.agent_layers, enable_nested_tensor=False)

    def forward(self, agents: torch.Tensor) -> torch.Tensor:
        b, n, t, _ = agents.shape
        valid = agents[..., -1] > 0.5  # [B, N, T]
        x = self.embed(agents) + self.time[:t]
        x = x.reshape(b * n, t, -1)
        padding = ~valid.reshape(b * n, t)
        padding[:, -1] = False  # keep one key per row so attention is defined even for empty slots
        x = self.temporal(x, src_key_padding_mask=padding)
        return x[:, -1].reshape(b, n, -1)


class LaneEncoder(nn.Module):
    """PointNet over polyline points: segment vector, orientation, offset to the lane's centre point, plus the
    raw point features; max-pooled, plus a lane-type embedding."""

    def __init__(self, cfg: TeacherConfig) -> None:
        super().__init__()
        self.point = mlp(LANE_FEATURES + 4, cfg.dim, cfg.dim)
        self.out = mlp(2 * cfg.dim, cfg.dim, cfg.dim)
        self.type_embedding = nn.Embedding(cfg.lane_types, cfg.dim)

    def forward(self, lanes: torch.Tensor, mask: torch.Tensor, types: torch.Tensor) -> torch.Tensor:
        xy = lanes[..., :2]
        next_valid = torch.cat([mask[..., 1:], torch.zeros_like(mask[..., :1])], -1) & mask
        segment = torch.diff(xy, dim=2, append=xy[:, :, -1:]) * next_valid[..., None]
        count = mask.sum(-1, keepdim=True).clamp(min=1)
        centre = (xy * mask[..., None]).sum(2, keepdim=True) / count[..., None]
        x = self.point(torch.cat([lanes, segment, xy - centre], -1))
        pooled = x.masked_fill(~mask[..., None], -1e4).max(dim=2).values
        x = self.out(torch.cat([x, pooled[:, :, None].expand_as(x)], -1))
        x = x.masked_fill(~mask[..., None], -1e4).max(dim=2).values
        x = x.masked_fill(~mask.any(-1, keepdim=True), 0.0)  # an empty slot is zero, not -1e4 (it may be unpadded)
        return x + self.type_embedding(types.clamp(0, self.type_embedding.num_embeddings - 1))


class DecoderLayer(nn.Module):
    """[temporal attention over the ego's recent frames, ego-agent self-attention, lane cross-attention, FFN]."""

    def __init__(self, cfg: TeacherConfig) -> None:
        super().__init__()
        self.attn = nn.ModuleList(nn.MultiheadAttention(cfg.dim, cfg.heads, batch_first=True) for _ in range(3))
        self.norms = nn.ModuleList(nn.LayerNorm(cfg.dim) for _ in range(4))
        self.ffn = mlp(cfg.dim, 2 * cfg.dim, cfg.dim)

    def forward(self, q, memory, memory_pad, agents, agent_pad, lanes, lane_pad) -> torch.Tensor:
        h = self.norms[0](q)
        q = q + self.attn[0](h, memory, memory, key_padding_mask=memory_pad, need_weights=False)[0]
        h = self.norms[1](q)
        keys = torch.cat([h, agents], 1)
        pad = torch.cat([torch.zeros_like(q[..., 0], dtype=torch.bool), agent_pad], 1)
        q = q + self.attn[1](h, keys, keys, key_padding_mask=pad, need_weights=False)[0]
        h = self.norms[2](q)
        q = q + self.attn[2](h, lanes, lanes, key_padding_mask=lane_pad, need_weights=False)[0]
        return q + self.ffn(self.norms[3](q))


class PlanningHead(nn.Module):
    """Anchor queries, the decoder and the three heads; shared by the teacher and the student (isomorphic)."""

    def __init__(self, cfg: TeacherConfig, anchors: torch.Tensor) -> None:
        super().__init__()
        self.cfg = cfg
        self.register_buffer("anchors", anchors.clone())  # [18, 8, 3]
        deltas = cfg.steps * 2 * 2 * cfg.sine_frequencies
        self.query_embed = mlp(deltas, cfg.dim, cfg.dim)
        self.endpoint_embed = mlp(2 * 2 * cfg.sine_frequencies, cfg.dim, cfg.dim)
        self.memory_embed = mlp(EGO_HISTORY_FEATURES, cfg.dim, cfg.dim)
        self.layers = nn.ModuleList(DecoderLayer(cfg) for _ in range(cfg.decoder_layers))
        self.cls = nn.Linear(cfg.dim, 1)
        self.reg = mlp(cfg.dim, cfg.dim, cfg.steps * 3)
        self.status = mlp(cfg.dim, cfg.dim, STATUS_DIM)

    def queries(self, batch: int) -> torch.Tensor:
        xy = self.anchors[..., :2]
        deltas = torch.diff(xy, dim=1, prepend=torch.zeros_like(xy[:, :1]))
        q = self.query_embed(sine_embedding(deltas, self.cfg.sine_frequencies).flatten(1))
        q = q + self.endpoint_embed(sine_embedding(xy[:, -1], self.cfg.sine_frequencies))
        return q[None].expand(batch, -1, -1)

    def forward(self, ego_history, agents, agent_pad, lanes, lane_pad, refine=None) -> dict[str, torch.Tensor]:
        """refine: an optional callable on the decoded mode queries [B, 18, D] before the heads (the student's
        generative module); the decoder features for distillation are taken before it."""
        q = self.queries(agents.shape[0])
        memory = self.memory_embed(ego_history)
        memory_pad = ego_history[..., -1] < 0.5
        memory_pad[:, -1] = False
        features = []
        for layer in self.layers:
            q = layer(q, memory, memory_pad, agents, agent_pad, lanes, lane_pad)
            features.append(q)
        if refine is not None:
            q = refine(q)
        offsets = self.reg(q).reshape(q.shape[0], -1, self.cfg.steps, 3)
        return {
            "logits": self.cls(q)[..., 0],
            "trajectories": self.anchors[None] + offsets,
            "status": self.status(q.max(dim=1).values),
            "decoder_features": torch.stack(features, 1),  # [B, layers, 18, D] for distillation
        }


def _keep_one_key(padding: torch.Tensor) -> torch.Tensor:
    """Attention needs one unpadded key per row: unpad slot 0 (a zero token) where a scene has none."""
    padding = padding.clone()
    padding[:, 0] &= ~padding.all(dim=1)
    return padding


class Teacher(nn.Module):
    def __init__(self, cfg: TeacherConfig, anchors: torch.Tensor) -> None:
        super().__init__()
        self.cfg = cfg
        self.agent_encoder = AgentEncoder(cfg)
        self.lane_encoder = LaneEncoder(cfg)
        self.planner = PlanningHead(cfg, anchors)

    def forward(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        agents = self.agent_encoder(batch["agents"] * AGENT_SCALE)
        lanes = self.lane_encoder(batch["lanes"] * LANE_SCALE, batch["lane_mask"], batch["lane_types"])
        agent_pad = ~batch["agent_mask"]
        lane_pad = _keep_one_key(~batch["lane_mask"].any(-1))
        out = self.planner(batch["ego_history"] * EGO_SCALE, agents, agent_pad, lanes, lane_pad)
        out["agent_tokens"], out["lane_tokens"] = agents, lanes
        return out


class EgoMLP(nn.Module):
    """Ego status + command -> one trajectory: the blind baseline of the paper's tables."""

    def __init__(self, hidden: int = 128, steps: int = 8) -> None:
        super().__init__()
        self.steps = steps
        self.net = nn.Sequential(
            nn.Linear(STATUS_DIM + 3, hidden),
            nn.ReLU(),
            nn.Linear(hidden, hidden),
            nn.ReLU(),
            nn.Linear(hidden, steps * 3),
        )

    def forward(self, status: torch.Tensor, command: torch.Tensor) -> torch.Tensor:
        x = torch.cat([status, nn.functional.one_hot(command, 3).float()], -1)
        return self.net(x).reshape(-1, self.steps, 3)
