"""Structured (privileged) observation: agent histories and lane polylines in the ego frame.

Agents  [N_A, T, 9]: x, y, cos(dh), sin(dh), vx, vy, length, width, valid - positions,
                     headings and velocities relative to the ego's current pose.
Lanes   [N_L, N_P, 8]: x, y, cos, sin (direction), width, speed limit / 30, on-route, stop signal
                     (red or yellow: `simbench.world.STOP_SIGNALS`).
Ego     [T, 6]: the ego's own past poses x, y, cos, sin, speed, valid in its current frame.
Lanes are cut into fixed-length chunks once per episode; each frame takes the N_L
chunks nearest the ego, so the cost does not grow with the map.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from simbench.geometry import resample_polyline, to_local
from simbench.world import STOP_SIGNALS, World

AGENT_FEATURES = 9
LANE_FEATURES = 8
STATUS_DIM = 10
STATUS_ACCEL = 0  # index of the forward acceleration (m/s^2) in the ego status
STATUS_YAW_RATE = 5  # index of the yaw rate (rad/s, counter-clockwise positive)
STATUS_SPEED = 6  # index of the forward speed (m/s)
EGO_HISTORY_FEATURES = 6


@dataclass(frozen=True)
class StructuredConfig:
    max_agents: int = 32
    history: int = 4  # frames, the last one is now
    history_stride_s: float = 0.5
    max_lanes: int = 32
    lane_points: int = 20
    lane_spacing: float = 2.0  # metres between polyline points
    radius: float = 60.0  # agents and lanes farther than this are left out


@dataclass(frozen=True)
class StructuredObservation:
    agents: np.ndarray  # [N_A, T, 9] float32
    agent_mask: np.ndarray  # [N_A] bool: agent present now
    agent_ids: np.ndarray  # [N_A] int64, -1 padding
    lanes: np.ndarray  # [N_L, N_P, 8] float32
    lane_mask: np.ndarray  # [N_L, N_P] bool
    lane_types: np.ndarray  # [N_L] int64 LaneType
    command: int
    status: np.ndarray  # [10] float32
    ego_history: np.ndarray  # [T, 6] float32


def ego_status(world: World) -> np.ndarray:
    """The 10-d ego status of SparseDrive / DistillDrive (ego frame): accel (3), angular rate (3),
    velocity (3), steering (1). Planar simulation: z terms and roll/pitch rates are zero."""
    ego = world.ego
    return np.array(
        [ego.accel, ego.speed * ego.yaw_rate, 0.0, 0.0, 0.0, ego.yaw_rate, ego.speed, 0.0, 0.0, ego.steer],
        dtype=np.float32,
    )


class _LaneChunks:
    """Lane polylines split into chunks of lane_points points, computed once per LaneMap."""

    def __init__(self, world: World, config: StructuredConfig) -> None:
        points, headings, masks, lane_index = [], [], [], []
        n = config.lane_points
        for lane, line in enumerate(world.lanes.centerlines):
            dense = resample_polyline(line, config.lane_spacing)
            if len(dense) < 2:
                continue
            delta = np.diff(dense, axis=0)
            dense_heading = np.arctan2(delta[:, 1], delta[:, 0])
            dense_heading = np.append(dense_heading, dense_heading[-1])
            for start in range(0, len(dense) - 1, n - 1):  # chunks share their end points
                chunk = dense[start : start + n]
                valid = len(chunk)
                mask = np.arange(n) < valid
                points.append(np.concatenate([chunk, np.repeat(chunk[-1:], n - valid, axis=0)]))
                headings.append(np.pad(dense_heading[start : start + n], (0, n - valid), mode="edge"))
                masks.append(mask)
                lane_index.append(lane)
        self.points = np.array(points)  # [C, N_P, 2]
        self.heading = np.array(headings)  # [C, N_P]
        self.mask = np.array(masks)
        self.lane = np.array(lane_index, dtype=np.int64)
        lanes = world.lanes
        route = np.isin(self.lane, np.array(world.route.lanes))
        self.static = np.stack(
            np.broadcast_arrays(
                lanes.widths[self.lane][:, None], lanes.speed_limits[self.lane][:, None] / 30.0, route[:, None]
            ),
            axis=-1,
        ).astype(np.float32)  # [C, 1 or N_P, 3]
        self.types = lanes.types[self.lane].astype(np.int64)


class StructuredObserver:
    """Builds StructuredObservations from the current World and the runner's World history."""

    def __init__(self, config: StructuredConfig = StructuredConfig()) -> None:
        self.config = config
        self._chunks: _LaneChunks | None = None
        self._chunks_for: tuple | None = None

    def history_frames(self, history: Sequence[World], physics_hz: float) -> list[World | None]:
        """The T Worlds at history_stride_s spacing ending now (None before the episode began)."""
        stride = max(1, int(round(self.config.history_stride_s * physics_hz)))
        frames: list[World | None] = []
        for k in range(self.config.history - 1, -1, -1):
            index = len(history) - 1 - k * stride
            frames.append(history[index] if index >= 0 else None)
        return frames

    def __call__(self, history: Sequence[World], physics_hz: float = 10.0) -> StructuredObservation:
        world = history[-1]
        frames = self.history_frames(history, physics_hz)
        return StructuredObservation(
            *self._agents(world, frames),
            *self._lanes(world),
            command=int(world.route.command),
            status=ego_status(world),
            ego_history=self._ego_history(world, frames),
        )

    @staticmethod
    def _ego_history(world: World, frames: list[World | None]) -> np.ndarray:
        out = np.zeros((len(frames), EGO_HISTORY_FEATURES), dtype=np.float32)
        ego = world.ego
        for k, frame in enumerate(frames):
            if frame is not None:
                (x, y), dh = to_local(frame.ego.xy, ego.xy, ego.heading), frame.ego.heading - ego.heading
                out[k] = (x, y, np.cos(dh), np.sin(dh), frame.ego.speed, 1.0)
        return out

    def _agents(self, world: World, frames: list[World | None]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        cfg = self.config
        out = np.zeros((cfg.max_agents, cfg.history, AGENT_FEATURES), dtype=np.float32)
        ids = np.full(cfg.max_agents, -1, dtype=np.int64)
        agents = world.agents
        if len(agents):
            distance = np.linalg.norm(agents.xy - world.ego.xy, axis=-1)
            order = np.argsort(distance, kind="stable")
            order = order[distance[order] <= cfg.radius][: cfg.max_agents]
            ids[: len(order)] = agents.ids[order]
        selected = ids[ids >= 0]
        ego = world.ego
        cos, sin = np.cos(ego.heading), np.sin(ego.heading)
        for k, frame in enumerate(frames):
            if frame is None or not len(frame.agents) or not len(selected):
                continue
            present = frame.agents
            order = np.argsort(present.ids)
            pos = np.searchsorted(present.ids[order], selected)
            pos = np.minimum(pos, len(order) - 1)
            found = present.ids[order][pos] == selected
            rows = order[pos[found]]
            slots = np.nonzero(found)[0]
            xy = to_local(present.xy[rows], ego.xy, ego.heading)
            dh = present.heading[rows] - ego.heading
            vel = present.velocity[rows]
            out[slots, k] = np.stack(
                [
                    xy[:, 0],
                    xy[:, 1],
                    np.cos(dh),
                    np.sin(dh),
                    cos * vel[:, 0] + sin * vel[:, 1],
                    -sin * vel[:, 0] + cos * vel[:, 1],
                    present.length[rows],
                    present.width[rows],
                    np.ones(len(rows)),
                ],
                axis=-1,
            )
        return out, ids >= 0, ids

    def _lanes(self, world: World) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        cfg = self.config
        if not (self._chunks_for and self._chunks_for[0] is world.lanes and self._chunks_for[1] is world.route):
            self._chunks = _LaneChunks(world, cfg)
            self._chunks_for = (world.lanes, world.route)  # the chunks mark the route's lanes as well
        chunks = self._chunks
        out = np.zeros((cfg.max_lanes, cfg.lane_points, LANE_FEATURES), dtype=np.float32)
        mask = np.zeros((cfg.max_lanes, cfg.lane_points), dtype=bool)
        types = np.zeros(cfg.max_lanes, dtype=np.int64)
        ego = world.ego
        distance = np.linalg.norm(chunks.points - ego.xy, axis=-1)
        distance = np.where(chunks.mask, distance, np.inf).min(axis=1)
        order = np.argsort(distance, kind="stable")
        order = order[distance[order] <= cfg.radius][: cfg.max_lanes]
        n = len(order)
        if n:
            local = to_local(chunks.points[order], ego.xy, ego.heading)
            heading = chunks.heading[order] - ego.heading
            stop = np.isin(world.signals[chunks.lane[order]], STOP_SIGNALS).astype(np.float32)
            static = np.broadcast_to(chunks.static[order], (n, cfg.lane_points, 3))
            out[:n] = np.concatenate(
                [
                    local,
                    np.cos(heading)[..., None],
                    np.sin(heading)[..., None],
                    static,
                    np.broadcast_to(stop[:, None, None], (n, cfg.lane_points, 1)),
                ],
                axis=-1,
            )
            out[:n] *= chunks.mask[order][..., None]
            mask[:n] = chunks.mask[order]
            types[:n] = chunks.types[order]
        return out, mask, types
