"""Bird's-eye-view raster for the student: uint8 [C, H, W], ego-centred, heading-aligned.

The ego looks up the image (+x of the ego frame is up, +y is left).  Static layers
(drivable area, centrelines, route) are drawn once per episode into a north-up map
image and cut out with one affine warp per frame; moving things are drawn per frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from simbench.geometry import to_local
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
)
STATIC = 3  # the first three channels come from the map image


@dataclass(frozen=True)
class BevConfig:
    size: int = 128  # pixels, square
    resolution: float = 0.5  # metres per pixel
    ego_offset: float = 0.0  # fraction of the image height the ego sits below the centre
    history_stride_s: float = 0.5  # spacing of the past agent / ego frames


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
        self.image = np.zeros((height, width, STATIC), dtype=np.uint8)
        drivable, center, route = (np.ascontiguousarray(self.image[..., i]) for i in range(STATIC))
        quads = []
        for start, direction, length, lane in zip(lanes.seg_start, lanes.seg_dir, lanes.seg_len, lanes.seg_lane):
            normal = np.array([-direction[1], direction[0]]) * 0.5 * lanes.widths[lane]
            end = start + direction * length
            quads.append([start + normal, end + normal, end - normal, start - normal])
        cv2.fillPoly(drivable, list(self._pixels(np.array(quads))), 255)
        for vertex, lane in zip(lanes.vertices, lanes.vertex_lane):
            centre = tuple(int(v) for v in self._pixels(vertex[None])[0])
            cv2.circle(drivable, centre, int(round(0.5 * lanes.widths[lane] / res)), 255, -1)
        cv2.polylines(center, [self._pixels(line) for line in lanes.centerlines], False, 255, 1)
        cv2.polylines(route, [self._pixels(world.route.centerline)], False, 255, max(1, int(round(2.0 / res))))
        self.image = np.stack([drivable, center, route], axis=-1)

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
        ego = world.ego
        ego_boxes = []
        for k in range(4):
            index = len(history) - 1 - k * stride
            if index < 0:
                break
            frame = history[index]
            if len(frame.agents):
                corners = frame.agents.corners()
                self._fill(raster[3 + k], corners, ego)
            ego_boxes.append(frame.ego.corners())
        self._fill(raster[7], np.array(ego_boxes), ego)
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
        raster[:STATIC] = crop.transpose(2, 0, 1)

    def _fill(self, channel: np.ndarray, corners: np.ndarray, ego) -> None:
        local = to_local(corners.reshape(-1, 2), ego.xy, ego.heading)
        pixels = np.round(self.to_pixels(local)).astype(np.int32).reshape(-1, 4, 2)
        cv2.fillPoly(channel, list(pixels), 255)
