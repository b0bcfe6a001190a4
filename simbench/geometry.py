"""Vectorised planar geometry: oriented boxes, rigid transforms and polylines.

Every function works on stacked numpy arrays so the scorer and the observation
builders can test hundreds of boxes per call without Python loops.
"""

from __future__ import annotations

import numpy as np

# Corner order of every box: front-left, front-right, rear-right, rear-left.
_CORNER_SIGNS = np.array([[0.5, 0.5], [0.5, -0.5], [-0.5, -0.5], [-0.5, 0.5]])


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Wrap angles to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def box_corners(x: np.ndarray, y: np.ndarray, heading: np.ndarray, length: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Corners of oriented boxes centred at (x, y); inputs broadcast, output [..., 4, 2]."""
    x, y, heading, length, width = np.broadcast_arrays(x, y, heading, length, width)
    cos, sin = np.cos(heading)[..., None], np.sin(heading)[..., None]
    local_x = _CORNER_SIGNS[:, 0] * length[..., None]
    local_y = _CORNER_SIGNS[:, 1] * width[..., None]
    corners_x = x[..., None] + cos * local_x - sin * local_y
    corners_y = y[..., None] + sin * local_x + cos * local_y
    return np.stack([corners_x, corners_y], axis=-1)


def _project(corners: np.ndarray, axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Min / max of the projections of [..., 4, 2] corners on [..., K, 2] axes -> [..., K]."""
    projections = np.einsum("...cd,...kd->...kc", corners, axes)
    return projections.min(axis=-1), projections.max(axis=-1)


CONTACT_TOLERANCE = 1e-6  # metres of overlap below which boxes only touch


def _edge_normals(corners: np.ndarray) -> np.ndarray:
    """The two edge normals of each rectangle [..., 4, 2] -> [..., 2, 2]."""
    edges = np.stack([corners[..., 1, :] - corners[..., 0, :], corners[..., 3, :] - corners[..., 0, :]], -2)
    return np.stack([-edges[..., 1], edges[..., 0]], axis=-1)


def boxes_overlap(corners_a: np.ndarray, corners_b: np.ndarray) -> np.ndarray:
    """Separating-axis test for rectangles [..., 4, 2] (broadcast); True where they overlap.

    Touching boxes (zero-area contact) do not count as overlapping, and neither does an overlap
    thinner than CONTACT_TOLERANCE: otherwise rounding decides whether two touching boxes collide,
    and a rigid transform of the world could turn a touch into a collision.
    """
    corners_a, corners_b = np.broadcast_arrays(corners_a, corners_b)
    axes = np.concatenate([_edge_normals(corners_a), _edge_normals(corners_b)], axis=-2)
    min_a, max_a = _project(corners_a, axes)
    min_b, max_b = _project(corners_b, axes)
    tolerance = CONTACT_TOLERANCE * np.linalg.norm(axes, axis=-1)  # the axes are not unit vectors
    separated = (max_a <= min_b + tolerance) | (max_b <= min_a + tolerance)
    return ~separated.any(axis=-1)


def segment_intersects_box(seg_start: np.ndarray, seg_end: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Whether segments [..., 2] -> [..., 2] touch rectangles [..., 4, 2] (SAT with a degenerate box).

    A segment that touches a box up to CONTACT_TOLERANCE counts, whatever the rounding."""
    seg_start, seg_end, corners = np.broadcast_arrays(seg_start[..., None, :], seg_end[..., None, :], corners)
    seg_start, seg_end = seg_start[..., 0, :], seg_end[..., 0, :]
    direction = seg_end - seg_start
    seg_normal = np.stack([-direction[..., 1], direction[..., 0]], axis=-1)[..., None, :]
    axes = np.concatenate([_edge_normals(corners), seg_normal], axis=-2)
    segment = np.stack([seg_start, seg_end, seg_end, seg_start], axis=-2)
    min_s, max_s = _project(segment, axes)
    min_b, max_b = _project(corners, axes)
    tolerance = CONTACT_TOLERANCE * np.linalg.norm(axes, axis=-1)  # a touch within it still counts
    separated = (max_s < min_b - tolerance) | (max_b < min_s - tolerance)
    return ~separated.any(axis=-1)


def to_local(points: np.ndarray, origin_xy: np.ndarray, origin_heading: float) -> np.ndarray:
    """World points [..., 2] into the frame at origin_xy rotated by origin_heading (x forward, y left)."""
    cos, sin = np.cos(origin_heading), np.sin(origin_heading)
    delta = np.asarray(points) - origin_xy
    return np.stack([cos * delta[..., 0] + sin * delta[..., 1], -sin * delta[..., 0] + cos * delta[..., 1]], -1)


def to_world(points: np.ndarray, origin_xy: np.ndarray, origin_heading: float) -> np.ndarray:
    """Inverse of :func:`to_local`."""
    cos, sin = np.cos(origin_heading), np.sin(origin_heading)
    points = np.asarray(points)
    x = cos * points[..., 0] - sin * points[..., 1] + origin_xy[0]
    y = sin * points[..., 0] + cos * points[..., 1] + origin_xy[1]
    return np.stack([x, y], axis=-1)


def polyline_arclength(points: np.ndarray) -> np.ndarray:
    """Cumulative arc length [P] of a polyline [P, 2], starting at 0."""
    steps = np.linalg.norm(np.diff(points, axis=0), axis=-1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def resample_polyline(points: np.ndarray, spacing: float) -> np.ndarray:
    """Points every `spacing` metres along a polyline (the last point kept)."""
    arclength = polyline_arclength(points)
    if arclength[-1] <= 0:
        return points[:1].copy()
    stations = np.append(np.arange(0.0, arclength[-1], spacing), arclength[-1])
    return np.stack([np.interp(stations, arclength, points[:, i]) for i in range(2)], axis=-1)


def project_on_polyline(points: np.ndarray, polyline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arc-length station and signed lateral offset (left positive) of points [N, 2] on a polyline [P, 2]."""
    points = np.atleast_2d(points)
    starts, ends = polyline[:-1], polyline[1:]
    seg = ends - starts
    seg_len = np.maximum(np.linalg.norm(seg, axis=-1), 1e-9)
    rel = points[:, None, :] - starts[None]
    along = np.clip(np.einsum("nsd,sd->ns", rel, seg) / seg_len**2, 0.0, 1.0)
    nearest = starts[None] + along[..., None] * seg[None]
    dist = np.linalg.norm(points[:, None, :] - nearest, axis=-1)
    best = dist.argmin(axis=1)
    rows = np.arange(len(points))
    station = polyline_arclength(polyline)[best] + along[rows, best] * seg_len[best]
    cross = seg[best, 0] * rel[rows, best, 1] - seg[best, 1] * rel[rows, best, 0]
    return station, np.sign(cross) * dist[rows, best]


def interpolate_polyline(polyline: np.ndarray, stations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions [N, 2] and headings [N] at arc-length stations (clamped, extrapolated linearly past the end)."""
    arclength = polyline_arclength(polyline)
    stations = np.asarray(stations, dtype=float)
    index = np.clip(np.searchsorted(arclength, stations, side="right") - 1, 0, len(polyline) - 2)
    seg = polyline[index + 1] - polyline[index]
    seg_len = np.maximum(arclength[index + 1] - arclength[index], 1e-9)
    fraction = (stations - arclength[index]) / seg_len
    positions = polyline[index] + fraction[..., None] * seg
    return positions, np.arctan2(seg[..., 1], seg[..., 0])
