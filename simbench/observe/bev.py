"""Bird's-eye-view raster for the student: uint8 [C, H, W], ego-centred, heading-aligned.

The ego looks up the image (+x of the ego frame is up, +y is left).  Static layers
(drivable area, centrelines, route, speed limit, lane direction) are drawn once per
episode into a north-up map image and cut out with one affine warp per frame; moving
things are drawn per frame.  Every channel is 0 / 255 except two grey-value ones:
``speed_limit`` (the lane's limit, 255 = SPEED_LIMIT_SCALE m/s) and ``lane_direction``
(the lane's travel direction relative to the ego's heading, see `heading_code`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from simbench.geometry import box_corners, to_local
from simbench.world import STOP_SIGNALS, World

CHANNELS = (
    "drivable",
    "centerlines",
    "route",
    "agents_t0",
    "agents_t-1",
    "agents_t-2",
    "agents_t-3",
    "ego_history",
    "stop_signals",
    "speed_limit",
    "lane_direction",
)
MAP_LAYERS = ("drivable", "centerlines", "route", "speed_limit", "lane_direction")  # drawn in the map image
GREY_CHANNELS = ("speed_limit", "lane_direction")  # the channels whose values are not just 0 / 255
SPEED_LIMIT_SCALE = 40.0  # m/s drawn as 255


def heading_code(relative_heading: np.ndarray) -> np.ndarray:
    """Lane direction relative to the ego -> 1..255 (0 is no lane): 128 is the ego's own direction, 1 and
    255 are opposite, 64 points to the ego's right and 192 to its left (counter-clockwise grows)."""
    wrapped = np.mod(np.asarray(relative_heading) + np.pi, 2 * np.pi)
    return (1 + np.round(wrapped / (2 * np.pi) * 254)).astype(np.uint8)


def _decode_heading(code: np.ndarray) -> np.ndarray:
    return (code.astype(np.float64) - 1) / 254 * 2 * np.pi - np.pi


_CODED_HEADINGS = _decode_heading(np.arange(1, 256))  # the north-up heading of each map code 1..255
_MAP_CHANNELS = [CHANNELS.index(name) for name in MAP_LAYERS]  # where each map-image layer goes
_DIRECTION = CHANNELS.index("lane_direction"), MAP_LAYERS.index("lane_direction")  # raster channel, map layer


@dataclass(frozen=True)
class BevConfig:
    size: int = 128  # pixels, square
    resolution: float = 0.5  # metres per pixel
    ego_offset: float = 0.0  # fraction of the image height the ego sits below the centre
    history_stride_s: float = 0.5  # spacing of the past agent / ego frames

    @property
    def metres_ahead(self) -> float:
        return (self.size / 2.0 + self.ego_offset * self.size) * self.resolution

    @property
    def metres_behind(self) -> float:
        return self.size * self.resolution - self.metres_ahead


class _MapImage:
    """North-up raster of the static layers of one LaneMap at the BEV resolution."""

    def __init__(self, world: World, config: BevConfig) -> None:
        lanes = world.lanes
        res = self.resolution = config.resolution
        margin = config.size * res  # a frame near the map edge still finds map pixels around it
        all_points = np.concatenate(lanes.centerlines)
        self.x0, self.y0 = all_points.min(axis=0) - margin
        x1, self.y1 = all_points.max(axis=0) + margin
        width, height = int(np.ceil((x1 - self.x0) / res)), int(np.ceil((self.y1 - self.y0) / res))
        layers = {name: np.zeros((height, width), dtype=np.uint8) for name in MAP_LAYERS}
        # Per lane: its rectangles and vertex discs, filled with 255 (drivable), its speed limit and, per
        # segment, its heading (north-up, decoded and turned into the ego's frame at every frame).
        limits = np.clip(np.round(lanes.speed_limits / SPEED_LIMIT_SCALE * 255), 1, 255).astype(int)
        headings = heading_code(np.arctan2(lanes.seg_dir[:, 1], lanes.seg_dir[:, 0]))
        for segment, (start, direction, length, lane) in enumerate(
            zip(lanes.seg_start, lanes.seg_dir, lanes.seg_len, lanes.seg_lane)
        ):
            normal = np.array([-direction[1], direction[0]]) * 0.5 * lanes.widths[lane]
            end = start + direction * length
            quad = [self._pixels(np.array([start + normal, end + normal, end - normal, start - normal]))]
            cv2.fillPoly(layers["drivable"], quad, 255)
            cv2.fillPoly(layers["speed_limit"], quad, int(limits[lane]))
            cv2.fillPoly(layers["lane_direction"], quad, int(headings[segment]))
        for vertex, lane in zip(lanes.vertices, lanes.vertex_lane):
            centre = tuple(int(v) for v in self._pixels(vertex[None])[0])
            cv2.circle(layers["drivable"], centre, int(round(0.5 * lanes.widths[lane] / res)), 255, -1)
        cv2.polylines(layers["centerlines"], [self._pixels(line) for line in lanes.centerlines], False, 255, 1)
        route_width = max(1, int(round(2.0 / res)))
        cv2.polylines(layers["route"], [self._pixels(world.route.centerline)], False, 255, route_width)
        self.image = np.stack([layers[name] for name in MAP_LAYERS], axis=-1)

    def _pixels(self, points: np.ndarray) -> np.ndarray:
        u = (points[..., 0] - self.x0) / self.resolution
        v = (self.y1 - points[..., 1]) / self.resolution
        return np.round(np.stack([u, v], axis=-1)).astype(np.int32)


class BevRenderer:
    """Rasterises a World (plus the runner's history) into the student's BEV tensor."""

    channels = CHANNELS

    def __init__(self, config: BevConfig = BevConfig()) -> None:
        self.config = config
        self._map: _MapImage | None = None
        self._map_for: tuple | None = None
        self.centre = np.array([config.size / 2.0, config.size / 2.0 + config.ego_offset * config.size])

    def to_pixels(self, local_xy: np.ndarray) -> np.ndarray:
        """Ego-frame metres -> BEV pixel coordinates (u right, v down), float."""
        res = self.config.resolution
        return np.stack([self.centre[0] - local_xy[..., 1] / res, self.centre[1] - local_xy[..., 0] / res], axis=-1)

    def __call__(self, history: Sequence[World], physics_hz: float = 10.0) -> np.ndarray:
        world = history[-1]
        cfg = self.config
        if not (self._map_for and self._map_for[0] is world.lanes and self._map_for[1] is world.route):
            self._map = _MapImage(world, cfg)
            self._map_for = (world.lanes, world.route)  # the image draws the route as well as the lanes
        raster = np.zeros((len(CHANNELS), cfg.size, cfg.size), dtype=np.uint8)
        self._static(world, raster)
        stride = max(1, int(round(cfg.history_stride_s * physics_hz)))
        frames = [history[i] for i in range(len(history) - 1, -1, -stride)][:4]  # now, 0.5 s ago, ...
        # Every box of every frame (the agents', then the ego's) through one corner, frame and pixel
        # transform: the same arithmetic per box as one call per frame, without its per-call overhead.
        boxes = [(frame.agents.xy, frame.agents.heading, frame.agents.length, frame.agents.width) for frame in frames]
        boxes.append(
            (
                np.array([[frame.ego.x, frame.ego.y] for frame in frames]),
                np.array([frame.ego.heading for frame in frames]),
                np.array([frame.ego.length for frame in frames]),
                np.array([frame.ego.width for frame in frames]),
            )
        )
        xy, heading, length, width = (np.concatenate(column) for column in zip(*boxes))
        corners = box_corners(xy[:, 0], xy[:, 1], heading, length, width)
        ego = world.ego
        pixels = self._box_pixels(corners, ego)
        ends = np.cumsum([len(frame.agents) for frame in frames])
        for k, (start, end) in enumerate(zip([0, *ends[:-1]], ends)):
            if end > start:
                cv2.fillPoly(raster[3 + k], list(pixels[start:end]), 255)
        cv2.fillPoly(raster[7], list(pixels[ends[-1] :]), 255)
        stopping = np.nonzero(np.isin(world.signals, STOP_SIGNALS))[0]
        if len(stopping):
            stop_lines = [world.lanes.centerlines[i][-2:] for i in stopping]
            pixels = [
                np.round(self.to_pixels(to_local(line, ego.xy, ego.heading))).astype(np.int32) for line in stop_lines
            ]
            cv2.polylines(raster[8], pixels, False, 255, max(1, int(round(2.0 / cfg.resolution))))
        return raster

    def _static(self, world: World, raster: np.ndarray) -> None:
        ego, cfg, m = world.ego, self.config, self._map
        res = cfg.resolution
        c, s = np.cos(ego.heading), np.sin(ego.heading)
        dx, dy = m.x0 - ego.x, m.y1 - ego.y
        u0 = self.centre[0] + (s * dx - c * dy) / res
        v0 = self.centre[1] - (c * dx + s * dy) / res
        affine = np.array([[s, c, u0], [-c, s, v0]])
        crop = cv2.warpAffine(m.image, affine, (cfg.size, cfg.size), flags=cv2.INTER_NEAREST)
        raster[_MAP_CHANNELS] = crop.transpose(2, 0, 1)
        # The map stores north-up headings; turn them into the ego's frame with one 256-entry lookup table.
        lut = np.zeros(256, np.uint8)
        lut[1:] = heading_code(_CODED_HEADINGS - ego.heading)
        raster[_DIRECTION[0]] = cv2.LUT(crop[..., _DIRECTION[1]], lut)

    def _box_pixels(self, corners: np.ndarray, ego) -> np.ndarray:
        """[N, 4, 2] world corners -> [N, 4, 2] int32 pixel corners of the current ego frame."""
        local = to_local(corners.reshape(-1, 2), ego.xy, ego.heading)
        return np.round(self.to_pixels(local)).astype(np.int32).reshape(-1, 4, 2)
