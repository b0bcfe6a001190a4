"""Traces: everything recorded in one closed-loop episode, as arrays, saveable and re-scorable."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path
from typing import Any

import numpy as np

from simbench.control import Plan
from simbench.world import Command, LaneMap, Route, World


class EgoField(IntEnum):
    """The column of each ego field in Trace.ego (a row is one step's EgoState)."""

    X = 0
    Y = 1
    HEADING = 2
    SPEED = 3
    ACCEL = 4
    YAW_RATE = 5
    STEER = 6
    LENGTH = 7
    WIDTH = 8


EGO_FIELDS = tuple(column.name.lower() for column in EgoField)  # EgoState's field names, in column order
EGO_XY = slice(EgoField.X.value, EgoField.Y.value + 1)  # the columns (x, y)
EGO_POSE = slice(EgoField.X.value, EgoField.HEADING.value + 1)  # the columns (x, y, heading)
EGO_BOX = (EgoField.X, EgoField.Y, EgoField.HEADING, EgoField.LENGTH, EgoField.WIDTH)  # box_corners' arguments
# The arrays with one row per step, and those with one row per plan.
STEP_FIELDS = (
    "t",
    "ego",
    "agent_ids",
    "agent_xy",
    "agent_heading",
    "agent_velocity",
    "agent_length",
    "agent_width",
    "agent_kind",
    "signals",
)
PLAN_FIELDS = ("plan_steps", "plan_poses", "plan_latency_ms")


@dataclass
class Trace:
    """One episode at the physics rate. Agent arrays are padded to the most agents seen (id -1 = empty)."""

    meta: dict[str, Any]  # agent, scenario name, seed, dt, termination, failure
    t: np.ndarray  # [T]
    ego: np.ndarray  # [T, 9] EGO_FIELDS
    agent_ids: np.ndarray  # [T, N]
    agent_xy: np.ndarray  # [T, N, 2]
    agent_heading: np.ndarray  # [T, N]
    agent_velocity: np.ndarray  # [T, N, 2]
    agent_length: np.ndarray  # [T, N]
    agent_width: np.ndarray  # [T, N]
    agent_kind: np.ndarray  # [T, N]
    signals: np.ndarray  # [T, L]
    lanes: LaneMap
    route: Route
    plan_steps: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # [K] step index of each plan
    plan_poses: np.ndarray = field(default_factory=lambda: np.zeros((0, 8, 3)))  # [K, 8, 3] ego frame
    plan_modes: np.ndarray | None = None  # [K, M, 8, 3]
    plan_mode_scores: np.ndarray | None = None  # [K, M]
    plan_latency_ms: np.ndarray = field(default_factory=lambda: np.zeros(0))  # [K]
    plan_expert_poses: np.ndarray | None = None  # [K, 8, 3] open loop: the log's own plan at each plan's step

    def __len__(self) -> int:
        return len(self.t)

    @property
    def dt(self) -> float:
        return float(self.meta["dt"])

    @property
    def agent_valid(self) -> np.ndarray:
        return self.agent_ids >= 0

    def ego_box(self, steps: int | slice | np.ndarray = slice(None)) -> tuple[np.ndarray, ...]:
        """(x, y, heading, length, width) of the ego at the given steps (all by default): box_corners' arguments."""
        return tuple(self.ego[steps, column] for column in EGO_BOX)

    def agent_box(self, steps: int | slice | np.ndarray = slice(None)) -> tuple[np.ndarray, ...]:
        """(x, y, heading, length, width) of every agent slot at the given steps (all by default): box_corners'
        arguments, [T, N] each for all steps."""
        xy = self.agent_xy[steps]
        return xy[..., 0], xy[..., 1], self.agent_heading[steps], self.agent_length[steps], self.agent_width[steps]

    @classmethod
    def from_worlds(cls, worlds: list[World], plans: list[tuple[int, Plan, float]], meta: dict[str, Any]) -> Trace:
        n_steps = len(worlds)
        n_agents = max((len(w.agents) for w in worlds), default=0)
        ids = np.full((n_steps, n_agents), -1, np.int64)
        xy = np.zeros((n_steps, n_agents, 2))
        heading = np.zeros((n_steps, n_agents))
        velocity = np.zeros((n_steps, n_agents, 2))
        length = np.zeros((n_steps, n_agents))
        width = np.zeros((n_steps, n_agents))
        kind = np.zeros((n_steps, n_agents), np.int8)
        for k, world in enumerate(worlds):
            a, n = world.agents, len(world.agents)
            ids[k, :n], xy[k, :n], heading[k, :n], velocity[k, :n] = a.ids, a.xy, a.heading, a.velocity
            length[k, :n], width[k, :n], kind[k, :n] = a.length, a.width, a.kind
        ego = np.array([[getattr(w.ego, f) for f in EGO_FIELDS] for w in worlds], dtype=float)
        trace = cls(
            meta=dict(meta, dt=float(worlds[1].t - worlds[0].t) if n_steps > 1 else meta.get("dt", 0.1)),
            t=np.array([w.t for w in worlds]),
            ego=ego,
            agent_ids=ids,
            agent_xy=xy,
            agent_heading=heading,
            agent_velocity=velocity,
            agent_length=length,
            agent_width=width,
            agent_kind=kind,
            signals=np.stack([w.signals for w in worlds]) if n_steps else np.zeros((0, 0), np.int8),
            lanes=worlds[0].lanes,
            route=worlds[0].route,
        )
        if plans:
            trace.plan_steps = np.array([step for step, _, _ in plans], np.int64)
            trace.plan_poses = np.stack([np.asarray(plan.poses, float) for _, plan, _ in plans])
            trace.plan_latency_ms = np.array([latency for _, _, latency in plans])
            if all(plan.modes is not None for _, plan, _ in plans):  # pad to the most modes (NaN = none)
                n_modes = max(len(plan.modes) for _, plan, _ in plans)
                trace.plan_modes = np.full((len(plans), n_modes, 8, 3), np.nan)
                trace.plan_mode_scores = np.full((len(plans), n_modes), np.nan)
                for k, (_, plan, _) in enumerate(plans):
                    trace.plan_modes[k, : len(plan.modes)] = plan.modes
                    trace.plan_mode_scores[k, : len(plan.modes)] = plan.mode_scores
        return trace

    def window(self, start: int, stop: int) -> Trace:
        """Steps start .. stop - 1 as a trace of their own, without plans (e.g. the logged scene of one plan)."""
        steps = slice(start, stop)
        arrays = {name: getattr(self, name)[steps] for name in STEP_FIELDS}
        return Trace(meta=dict(self.meta), lanes=self.lanes, route=self.route, **arrays)

    # -- persistence ---------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Compressed .npz; the lane map is stored as flat arrays so loading needs no pickle."""
        lanes = self.lanes
        arrays: dict[str, np.ndarray] = {name: getattr(self, name) for name in STEP_FIELDS + PLAN_FIELDS}
        if self.plan_modes is not None:
            arrays["plan_modes"], arrays["plan_mode_scores"] = self.plan_modes, self.plan_mode_scores
        if self.plan_expert_poses is not None:
            arrays["plan_expert_poses"] = self.plan_expert_poses
        arrays["lane_points"] = np.concatenate(lanes.centerlines)
        arrays["lane_offsets"] = np.cumsum([0] + [len(c) for c in lanes.centerlines])
        arrays["lane_widths"], arrays["lane_types"], arrays["lane_speed_limits"] = (
            lanes.widths,
            lanes.types,
            lanes.speed_limits,
        )
        header = {
            "meta": self.meta,
            "lane_ids": list(lanes.ids),
            "successors": [list(s) for s in lanes.successors],
            "route_lanes": list(self.route.lanes),
            "route_command": int(self.route.command),
        }
        arrays["route_centerline"] = self.route.centerline
        arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(f"{path}.tmp")
        tmp.write_bytes(buffer.getvalue())
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path) -> Trace:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
        header = json.loads(arrays.pop("header").tobytes().decode())
        offsets = arrays.pop("lane_offsets")
        points = arrays.pop("lane_points")
        lanes = LaneMap(
            ids=tuple(header["lane_ids"]),
            centerlines=tuple(points[a:b] for a, b in zip(offsets[:-1], offsets[1:])),
            widths=arrays.pop("lane_widths"),
            types=arrays.pop("lane_types"),
            speed_limits=arrays.pop("lane_speed_limits"),
            successors=tuple(tuple(s) for s in header["successors"]),
        )
        route = Route(tuple(header["route_lanes"]), arrays.pop("route_centerline"), Command(header["route_command"]))
        return cls(meta=header["meta"], lanes=lanes, route=route, **arrays)
