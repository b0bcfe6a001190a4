"""Vectorised planar geometry: oriented boxes, rigid transforms and polylines.

Every function works on stacked numpy arrays so the scorer and the observation
builders can test hundreds of boxes per call without Python loops.
"""

from __future__ import annotations

import bisect
import math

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
    if corners_a[..., 0, 0].size < BROAD_PHASE_MIN_PAIRS:
        return _separating_axis_overlap(corners_a, corners_b)
    # Broad phase: boxes whose circumscribed circles are apart cannot overlap. Planners test every proposal
    # against every agent at every step, and most pairs are far apart; the exact test runs on the rest only,
    # pair by pair the same operations, so the same answers.
    centre_a, centre_b = corners_a.mean(axis=-2), corners_b.mean(axis=-2)
    reach = np.linalg.norm(corners_a - centre_a[..., None, :], axis=-1).max(axis=-1)
    reach += np.linalg.norm(corners_b - centre_b[..., None, :], axis=-1).max(axis=-1)
    near = np.linalg.norm(centre_a - centre_b, axis=-1) <= reach + BROAD_PHASE_MARGIN
    overlap = np.zeros(near.shape, dtype=bool)
    overlap[near] = _separating_axis_overlap(corners_a[near], corners_b[near])
    return overlap


BROAD_PHASE_MIN_PAIRS = 64  # below this many pairs the exact test alone is the faster
BROAD_PHASE_MARGIN = 1e-6  # metres: far above the rounding of the circle test, far below any real gap


def _separating_axis_overlap(corners_a: np.ndarray, corners_b: np.ndarray) -> np.ndarray:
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
    positions, _, seg = _interpolate(polyline, polyline_arclength(polyline), stations)
    return positions, np.arctan2(seg[..., 1], seg[..., 0])


def _interpolate(
    polyline: np.ndarray, arclength: np.ndarray, stations: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions at the stations, and the index and vector of the segment each lies on."""
    stations = np.asarray(stations, dtype=float)
    index = np.clip(np.searchsorted(arclength, stations, side="right") - 1, 0, len(polyline) - 2)
    seg = polyline[index + 1] - polyline[index]
    seg_len = np.maximum(arclength[index + 1] - arclength[index], 1e-9)
    fraction = (stations - arclength[index]) / seg_len
    return polyline[index] + fraction[..., None] * seg, index, seg


# -- exact fast paths ------------------------------------------------------------------------------
# The closed loop calls the functions above on tiny arrays (one point, a 9-point plan) thousands of times
# per episode, where numpy's per-call overhead is most of the cost.  The helpers below give the same bits
# as the numpy code they stand for (tests/test_geometry.py compares them on random and edge cases): Python
# floats for + - * / and sqrt (IEEE-exact in both), numpy's own ufuncs for everything else (this machine's
# numpy vectorises arctan2, pow, tan... with results that differ from the math module's in the last bit).


def clip_float(x: float, low: float, high: float) -> float:
    """``np.clip(x, low, high)`` of a Python float: a value equal to a bound is returned itself (-0.0 stays
    -0.0), NaN stays NaN, and low > high gives high, as numpy's clip loop does."""
    if x < low:
        x = low
    return high if x > high else x


def maximum_float(a: float, b: float) -> float:
    """``np.maximum(a, b)`` of Python floats: NaN wins, and of equal values (0.0 and -0.0) b."""
    return a if (a > b or a != a) else b


def minimum_float(a: float, b: float) -> float:
    """``np.minimum(a, b)`` of Python floats: NaN wins, and of equal values (0.0 and -0.0) b."""
    return a if (a < b or a != a) else b


def interp_float(x: float, xp: list[float], fp: list[float]) -> float:
    """``np.interp(x, xp, fp)`` of one Python float on lists (len(xp) >= 2, xp non-decreasing): numpy's
    search (the last xp[j] <= x) and its formula, ``slope * (x - xp[j]) + fp[j]``, with its special cases."""
    if x != x:
        return x
    last = len(xp) - 1
    if x > xp[last]:
        return fp[last]
    if x < xp[0]:
        return fp[0]
    j = bisect.bisect_right(xp, x) - 1
    if j == last or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    result = slope * (x - xp[j]) + fp[j]
    if result != result:  # numpy's second try from the other end (inf - inf)
        result = slope * (x - xp[j + 1]) + fp[j + 1]
        if result != result and fp[j] == fp[j + 1]:
            result = fp[j]
    return result


# Metres by which project_near's lower bounds must exceed a measured distance before a segment is skipped:
# far above the rounding of either (coordinates of a few km carry errors of ~1e-12 m).
PROJECTION_SLACK = 1e-6


class PolylineProjector:
    """:func:`project_on_polyline` and :func:`interpolate_polyline` on one polyline, its segments
    computed once: the same operations element by element, so the same bits.

    ``project`` takes points [N, 2] (numpy, for long polylines or many points), ``project_point`` one
    point as floats (a Python loop: faster on short polylines).
    """

    def __init__(self, polyline: np.ndarray) -> None:
        polyline = np.asarray(polyline, dtype=float)
        self.polyline = polyline
        seg = polyline[1:] - polyline[:-1]
        steps = np.linalg.norm(seg, axis=-1)
        self.arclength = np.concatenate([[0.0], np.cumsum(steps)])  # polyline_arclength(polyline)
        seg_len = np.maximum(steps, 1e-9)
        self.start_x, self.start_y = polyline[:-1, 0].copy(), polyline[:-1, 1].copy()
        self.seg_x, self.seg_y = seg[:, 0].copy(), seg[:, 1].copy()
        self.seg_len = seg_len
        self.seg_len_sq = seg_len**2
        self.headings = np.arctan2(seg[:, 1], seg[:, 0])  # interpolate_polyline's heading of each segment
        self._lists: tuple[list[float], ...] | None = None
        self._bounds: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def __len__(self) -> int:
        return len(self.polyline)

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``project_on_polyline(points, polyline)``."""
        points = np.atleast_2d(points)
        rel_x = points[:, 0, None] - self.start_x
        rel_y = points[:, 1, None] - self.start_y
        along = np.clip((rel_x * self.seg_x + rel_y * self.seg_y) / self.seg_len_sq, 0.0, 1.0)
        gap_x = points[:, 0, None] - (self.start_x + along * self.seg_x)
        gap_y = points[:, 1, None] - (self.start_y + along * self.seg_y)
        dist = np.sqrt(gap_x * gap_x + gap_y * gap_y)
        best = dist.argmin(axis=1)
        rows = np.arange(len(points))
        station = self.arclength[best] + along[rows, best] * self.seg_len[best]
        cross = self.seg_x[best] * rel_y[rows, best] - self.seg_y[best] * rel_x[rows, best]
        return station, np.sign(cross) * dist[rows, best]

    def _as_lists(self) -> tuple[list[float], ...]:
        if self._lists is None:
            self._lists = tuple(
                a.tolist() for a in (self.start_x, self.start_y, self.seg_x, self.seg_y, self.seg_len, self.seg_len_sq)
            ) + (self.arclength.tolist(), self.polyline[:, 0].tolist(), self.polyline[:, 1].tolist())
        return self._lists

    def project_point(self, x: float, y: float) -> tuple[float, float]:
        """``project_on_polyline([[x, y]], polyline)`` as (station, lateral) floats."""
        start_x, start_y, seg_x, seg_y, _, seg_len_sq, _, _, _ = self._as_lists()
        best, best_dist, best_along, best_rx, best_ry = -1, math.inf, 0.0, 0.0, 0.0
        for i in range(len(seg_x)):
            rx, ry = x - start_x[i], y - start_y[i]
            along = clip_float((rx * seg_x[i] + ry * seg_y[i]) / seg_len_sq[i], 0.0, 1.0)
            gx, gy = x - (start_x[i] + along * seg_x[i]), y - (start_y[i] + along * seg_y[i])
            dist = math.sqrt(gx * gx + gy * gy)
            if dist < best_dist or (dist != dist and best_dist == best_dist):  # argmin: first minimum, NaN first
                best, best_dist, best_along, best_rx, best_ry = i, dist, along, rx, ry
                if dist != dist:
                    break
        if best < 0:  # every distance is inf: argmin's first
            best = 0
            best_dist, best_along, best_rx, best_ry = self._segment(x, y, 0)
        return self._station_lateral(best, best_dist, best_along, best_rx, best_ry)

    def project_near(self, x: float, y: float) -> tuple[float, float]:
        """:meth:`project_point`, the faster way on a long polyline: each segment's distance is bounded from
        below by the distance to its midpoint less its half length; one segment's exact distance d bounds
        the nearest's, so only the segments whose bound is under d (plus a margin far above rounding) are
        measured, in order, exactly as project_point measures them (the first nearest wins, as argmin's)."""
        if not (math.isfinite(x) and math.isfinite(y)):
            station, lateral = self.project(np.array([[x, y]]))
            return float(station[0]), float(lateral[0])
        if self._bounds is None:
            self._bounds = (
                self.start_x + 0.5 * self.seg_x,
                self.start_y + 0.5 * self.seg_y,
                0.5 * np.sqrt(self.seg_x * self.seg_x + self.seg_y * self.seg_y),
            )
        mid_x, mid_y, half = self._bounds
        dx, dy = mid_x - x, mid_y - y
        bound = np.sqrt(dx * dx + dy * dy) - half
        first = int(bound.argmin())
        reach = self._segment(x, y, first)[0] + PROJECTION_SLACK
        candidates = np.flatnonzero(bound <= reach).tolist()
        best, best_dist, best_along, best_rx, best_ry = -1, math.inf, 0.0, 0.0, 0.0
        for i in candidates:
            dist, along, rx, ry = self._segment(x, y, i)
            if dist < best_dist or (dist != dist and best_dist == best_dist):
                best, best_dist, best_along, best_rx, best_ry = i, dist, along, rx, ry
                if dist != dist:
                    break
        if best < 0:  # no finite distance: let the full projection decide
            station, lateral = self.project(np.array([[x, y]]))
            return float(station[0]), float(lateral[0])
        return self._station_lateral(best, best_dist, best_along, best_rx, best_ry)

    def _station_lateral(self, i: int, dist: float, along: float, rx: float, ry: float) -> tuple[float, float]:
        """The projection on segment i as (station, signed lateral), its sign as numpy's of the cross product."""
        _, _, seg_x, seg_y, seg_len, _, arclength, _, _ = self._as_lists()
        station = arclength[i] + along * seg_len[i]
        cross = seg_x[i] * ry - seg_y[i] * rx
        sign = 1.0 if cross > 0 else -1.0 if cross < 0 else 0.0 if cross == 0 else cross
        return station, sign * dist

    def _segment(self, x: float, y: float, i: int) -> tuple[float, float, float, float]:
        """project_point's distance, fraction along and offset from the start, for segment i."""
        start_x, start_y, seg_x, seg_y, _, seg_len_sq, _, _, _ = self._as_lists()
        rx, ry = x - start_x[i], y - start_y[i]
        along = clip_float((rx * seg_x[i] + ry * seg_y[i]) / seg_len_sq[i], 0.0, 1.0)
        gx, gy = x - (start_x[i] + along * seg_x[i]), y - (start_y[i] + along * seg_y[i])
        return math.sqrt(gx * gx + gy * gy), along, rx, ry

    def interpolate(self, stations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``interpolate_polyline(polyline, stations)``, its headings looked up."""
        positions, index, _ = _interpolate(self.polyline, self.arclength, stations)
        return positions, self.headings[index]

    def segment_at(self, station: float) -> int:
        """The segment :meth:`interpolate` uses for one station."""
        return min(max(bisect.bisect_right(self._as_lists()[6], station) - 1, 0), len(self.polyline) - 2)

    def point_at(self, station: float) -> tuple[float, float]:
        """``interpolate_polyline(polyline, [station])[0][0]`` as floats."""
        _, _, _, _, _, _, arclength, xs, ys = self._as_lists()
        i = self.segment_at(station)
        seg_len = maximum_float(arclength[i + 1] - arclength[i], 1e-9)
        fraction = (station - arclength[i]) / seg_len
        return xs[i] + fraction * (xs[i + 1] - xs[i]), ys[i] + fraction * (ys[i + 1] - ys[i])

    def heading_at(self, station: float) -> float:
        """``interpolate_polyline(polyline, [station])[1][0]`` as a float."""
        return float(self.headings[self.segment_at(station)])
