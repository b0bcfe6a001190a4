"""The backend-neutral world snapshot that every other part of simbench reads.

Backends produce a :class:`World` after each physics step; observations, the
tracker, the scorer and the renderer consume only this type.  The static road
(:class:`LaneMap`) is built once per episode and shared by all snapshots.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from functools import cached_property

import numpy as np

from simbench.geometry import PolylineProjector, box_corners, polyline_arclength, resample_polyline


class LaneType(IntEnum):
    """Road element a lane belongs to; an embedding index for the teacher's lane encoder."""

    ROAD = 0
    JUNCTION = 1  # inside an intersection or roundabout connector
    RAMP = 2  # on/off-ramp or acceleration lane


class AgentKind(IntEnum):
    VEHICLE = 0
    PEDESTRIAN = 1
    STATIC = 2


class Signal(IntEnum):
    """Traffic-light state controlling the end (stop line) of a lane."""

    NONE = -1
    GREEN = 0
    YELLOW = 1
    RED = 2


# lane_membership's broad phase: runs of this many segments (or vertices) share a box, grown by the slack (m) so
# that rounding never puts a point in a lane outside its box
PIECE_LENGTH, MEMBERSHIP_SLACK = 16, 1e-3

# The lights the expert (agents/planning.py) stops for. The learners' observations (structured lanes, BEV) read
# this one set, so a learner sees every light the expert brakes for.
STOP_SIGNALS = (Signal.RED, Signal.YELLOW)


class Command(IntEnum):
    """Navigation command given to planners, as in nuScenes / DistillDrive."""

    LEFT = 0
    STRAIGHT = 1
    RIGHT = 2


@dataclass(frozen=True)
class LaneMap:
    """Static lane geometry of an episode: centre polylines with widths and links.

    The drivable area is the union over lanes of, per centreline segment, the
    rectangle of the lane's width, plus a disc at every interior vertex so curved
    lanes have no gaps on the outside of a bend.
    """

    ids: tuple[str, ...]
    centerlines: tuple[np.ndarray, ...]  # each [P, 2], metres
    widths: np.ndarray  # [L]
    types: np.ndarray  # [L] LaneType
    speed_limits: np.ndarray  # [L] m/s
    successors: tuple[tuple[int, ...], ...]
    predecessors: tuple[tuple[int, ...], ...] = field(init=False)
    # Flattened segments for vectorised point queries.
    seg_start: np.ndarray = field(init=False, repr=False)
    seg_dir: np.ndarray = field(init=False, repr=False)
    seg_len: np.ndarray = field(init=False, repr=False)
    seg_lane: np.ndarray = field(init=False, repr=False)
    vertices: np.ndarray = field(init=False, repr=False)
    vertex_lane: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        preds: list[list[int]] = [[] for _ in self.ids]
        for lane, succs in enumerate(self.successors):
            for succ in succs:
                preds[succ].append(lane)
        starts, dirs, lens, seg_lane, verts, vert_lane = [], [], [], [], [], []
        for lane, line in enumerate(self.centerlines):
            delta = np.diff(line, axis=0)
            length = np.linalg.norm(delta, axis=-1)
            keep = length > 1e-6
            starts.append(line[:-1][keep])
            dirs.append(delta[keep] / length[keep, None])
            lens.append(length[keep])
            seg_lane.append(np.full(keep.sum(), lane))
            verts.append(line[1:-1])
            vert_lane.append(np.full(len(line) - 2, lane))
        object.__setattr__(self, "predecessors", tuple(tuple(p) for p in preds))
        for name, parts in [("seg_start", starts), ("seg_dir", dirs), ("vertices", verts)]:
            object.__setattr__(self, name, np.concatenate(parts).reshape(-1, 2))
        object.__setattr__(self, "seg_len", np.concatenate(lens))
        object.__setattr__(self, "seg_lane", np.concatenate(seg_lane).astype(np.int64))
        object.__setattr__(self, "vertex_lane", np.concatenate(vert_lane).astype(np.int64))

    def __len__(self) -> int:
        return len(self.ids)

    def lane_membership(self, points: np.ndarray) -> np.ndarray:
        """Boolean [N, L]: which lanes contain each point [N, 2].

        The exact tests (segment rectangles, vertex discs) run only on the runs of a lane's segments and
        vertices whose bounding box holds the point, element by element as on every pair: the same answers
        without the [N, all segments] arrays, which made this a third of the expert's planning time."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        member = np.zeros((len(points), len(self)), dtype=bool)
        point, seg = self._segment_pieces.candidates(points)
        rel = points[point] - self.seg_start[seg]
        along = np.einsum("pd,pd->p", rel, self.seg_dir[seg])
        across = rel[:, 0] * self.seg_dir[seg, 1] - rel[:, 1] * self.seg_dir[seg, 0]
        half_width = 0.5 * self.widths[self.seg_lane[seg]]
        in_segment = (along >= 0) & (along <= self.seg_len[seg]) & (np.abs(across) <= half_width)
        member[point[in_segment], self.seg_lane[seg[in_segment]]] = True
        point, vertex = self._vertex_pieces.candidates(points)
        vert_dist = np.linalg.norm(points[point] - self.vertices[vertex], axis=-1)
        in_disc = vert_dist <= 0.5 * self.widths[self.vertex_lane[vertex]]
        member[point[in_disc], self.vertex_lane[vertex[in_disc]]] = True
        return member

    @cached_property
    def _segment_pieces(self) -> _Pieces:
        reach = 0.5 * self.widths[self.seg_lane, None]
        ends = self.seg_start + self.seg_len[:, None] * self.seg_dir
        low, high = np.minimum(self.seg_start, ends) - reach, np.maximum(self.seg_start, ends) + reach
        return _Pieces.of(self.seg_lane, low, high)

    @cached_property
    def _vertex_pieces(self) -> _Pieces:
        reach = 0.5 * self.widths[self.vertex_lane, None]
        return _Pieces.of(self.vertex_lane, self.vertices - reach, self.vertices + reach)

    def on_drivable_area(self, points: np.ndarray) -> np.ndarray:
        """Boolean [N]: whether each point lies on any lane."""
        return self.lane_membership(points).any(axis=1)

    def connected(self, lane: int) -> set[int]:
        """A lane with its direct successors and predecessors (one continuous lane)."""
        return {lane, *self.successors[lane], *self.predecessors[lane]}

    @cached_property
    def _projectors(self) -> list[PolylineProjector | None]:
        return [None] * len(self.ids)

    def projector(self, lane: int) -> PolylineProjector:
        """The lane's centreline, its segments computed once per map (planners project onto it every plan)."""
        projector = self._projectors[lane]
        if projector is None:
            projector = self._projectors[lane] = PolylineProjector(self.centerlines[lane])
        return projector


@dataclass(frozen=True)
class _Pieces:
    """Runs of up to PIECE_LENGTH consecutive elements (segments or vertices) of one lane, with their boxes:
    the broad phase of LaneMap.lane_membership."""

    offsets: np.ndarray  # [P + 1]: piece p holds elements offsets[p]:offsets[p + 1]
    low: np.ndarray  # [P, 2], grown by MEMBERSHIP_SLACK
    high: np.ndarray

    @staticmethod
    def of(element_lane: np.ndarray, low: np.ndarray, high: np.ndarray) -> _Pieces:
        """element_lane: [E] the lane of each element, lane by lane; low, high: [E, 2] each element's box."""
        index = np.arange(len(element_lane))
        lane_start = np.searchsorted(element_lane, element_lane)  # the lane's first element
        starts = np.flatnonzero((index - lane_start) % PIECE_LENGTH == 0)
        offsets = np.append(starts, len(element_lane))
        if not len(starts):
            return _Pieces(offsets, np.zeros((0, 2)), np.zeros((0, 2)))
        low = np.minimum.reduceat(low, starts) - MEMBERSHIP_SLACK
        high = np.maximum.reduceat(high, starts) + MEMBERSHIP_SLACK
        return _Pieces(offsets, low, high)

    def candidates(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every (point, element) pair whose piece's box holds the point: two index arrays."""
        inside = ((points[:, None] >= self.low[None]) & (points[:, None] <= self.high[None])).all(axis=-1)
        rows, pieces = np.nonzero(inside)
        counts = self.offsets[pieces + 1] - self.offsets[pieces]
        first = np.repeat(self.offsets[pieces] - (np.cumsum(counts) - counts), counts)
        return np.repeat(rows, counts), first + np.arange(int(counts.sum()))


@dataclass(frozen=True)
class Route:
    """The ego's intended path: lane indices in driving order and their joined centreline."""

    lanes: tuple[int, ...]
    centerline: np.ndarray  # [P, 2]
    command: Command
    arclength: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "arclength", polyline_arclength(self.centerline))

    @classmethod
    def from_lanes(cls, lane_map: LaneMap, lanes: tuple[int, ...], command: Command, spacing: float = 2.0) -> Route:
        points = np.concatenate([lane_map.centerlines[i] for i in lanes])
        keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=-1) > 1e-3])
        return cls(lanes, resample_polyline(points[keep], spacing), command)

    @cached_property
    def projector(self) -> PolylineProjector:
        """The centreline, its segments computed once (the runner asks for the ego's station every step)."""
        return PolylineProjector(self.centerline)

    def station(self, xy: np.ndarray) -> float:
        """Arc length along the route of the point nearest to xy."""
        xy = np.asarray(xy, dtype=float)
        return self.projector.project_near(float(xy[0]), float(xy[1]))[0]


@dataclass(frozen=True)
class EgoState:
    """Ego pose and motion; (x, y) is the box centre, heading in radians from +x."""

    x: float
    y: float
    heading: float
    speed: float
    accel: float = 0.0
    yaw_rate: float = 0.0
    steer: float = 0.0
    length: float = 5.0
    width: float = 2.0

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    def corners(self) -> np.ndarray:
        return box_corners(self.x, self.y, self.heading, self.length, self.width)


@dataclass(frozen=True)
class Agents:
    """Other road users at one instant, as columns (N may be 0)."""

    ids: np.ndarray  # [N] int64, stable within an episode
    xy: np.ndarray  # [N, 2]
    heading: np.ndarray  # [N]
    velocity: np.ndarray  # [N, 2] world frame
    length: np.ndarray  # [N]
    width: np.ndarray  # [N]
    kind: np.ndarray  # [N] AgentKind

    @classmethod
    def empty(cls) -> Agents:
        zeros = np.zeros(0)
        return cls(np.zeros(0, np.int64), np.zeros((0, 2)), zeros, np.zeros((0, 2)), zeros, zeros, np.zeros(0, np.int8))

    def __len__(self) -> int:
        return len(self.ids)

    @property
    def speed(self) -> np.ndarray:
        return np.linalg.norm(self.velocity, axis=-1)

    def corners(self) -> np.ndarray:
        return box_corners(self.xy[:, 0], self.xy[:, 1], self.heading, self.length, self.width)


@dataclass(frozen=True)
class World:
    """A frozen snapshot of the scene at time t."""

    t: float
    step: int
    ego: EgoState
    agents: Agents
    lanes: LaneMap
    route: Route
    signals: np.ndarray  # [L] Signal of each lane's stop line
    speed_range: tuple[float, float] = (0.0, 30.0)
