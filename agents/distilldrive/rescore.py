"""Hierarchical planning selection with a collision-aware rescore, as in SparseDrive's planning decoder
(DistillDrive's released configs keep it on: ``use_rescore=True``), plus a drivable-area check.

Among the six modes of the driving command, take the one that stays on the lanes the observation shows
longest, then stays clear of the agents' forecast boxes longest (over 3 s), then has the highest logit.
SparseDrive forecasts agents with its motion head; the teacher has none, so the agents it sees are
extrapolated at constant speed and turn rate. Agents behind the ego are left out: a car closing in from
behind is not the ego's fault, and avoiding it would pull the ego into the car ahead. SparseDrive has no
map check; without one the rescore steers round the roundabout's cars off the road.

It is the ``teacher-rescore`` agent, not the shipped ``teacher``: on validation seeds it removes the
highway's at-fault collisions but costs more in comfort and on the roundabout than it gains (README).
"""

from __future__ import annotations

import numpy as np

from simbench.control import PLAN_DT, PLAN_STEPS
from simbench.geometry import box_corners, boxes_overlap, wrap_angle
from simbench.observe.structured import StructuredConfig, StructuredObservation
from simbench.scoring.collisions import REAR_ANGLE, bearing_from_ego

CHECK_DT = 0.1  # s between collision checks: 0.5 s plan steps would step over crossing traffic
EGO_LENGTH, EGO_WIDTH = 5.0, 2.0  # every simbench scenario's ego; SparseDrive too fixes the ego size
BOX_SCALE = 1.1  # SparseDrive's dim_scale: forecast boxes grown by 10%
CONTACT_HORIZON_S = 3.0  # SparseDrive's planning horizon; later contacts are left to the next replans
HISTORY_STRIDE_S = StructuredConfig().history_stride_s
KNOWN_RADIUS = 40.0  # m: poses farther out may lie beyond the lane chunks the observation carries


def densify(modes: np.ndarray, dt: float = CHECK_DT) -> np.ndarray:
    """[M, 8, 3] plan poses at PLAN_DT -> [M, T, 3] at dt, starting from the ego's pose at t=0."""
    m = modes.shape[0]
    poses = np.concatenate([np.zeros((m, 1, 3)), modes], axis=1)
    poses[..., 2] = np.unwrap(poses[..., 2], axis=1)
    t_plan = np.arange(PLAN_STEPS + 1) * PLAN_DT
    t = np.arange(1, round(PLAN_STEPS * PLAN_DT / dt) + 1) * dt
    return np.stack([[np.interp(t, t_plan, mode[:, k]) for k in range(3)] for mode in poses]).transpose(0, 2, 1)


def forecast(history: np.ndarray, n_steps: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Constant speed and turn rate from agents' structured histories [N, T_hist, 9] (the turn rate from the
    last two frames): positions [N, T, 2] and headings [N, T] at dt, 2 dt, ... A roundabout's circulating
    cars keep turning; at constant velocity they would be forecast to leave the ring across the ego's path."""
    now, before = history[:, -1], history[:, -2]
    heading_now = np.arctan2(now[:, 3], now[:, 2])
    turned = wrap_angle(heading_now - np.arctan2(before[:, 3], before[:, 2]))
    turn_rate = np.where(before[:, 8] > 0, turned / HISTORY_STRIDE_S, 0.0)
    t = np.arange(n_steps + 1) * dt
    rotation = turn_rate[:, None] * t  # [N, T + 1]
    cos, sin = np.cos(rotation), np.sin(rotation)
    velocity = np.stack(
        [cos * now[:, None, 4] - sin * now[:, None, 5], sin * now[:, None, 4] + cos * now[:, None, 5]], axis=-1
    )
    step = 0.5 * (velocity[:, 1:] + velocity[:, :-1]) * dt  # trapezoid rule
    return now[:, None, :2] + step.cumsum(axis=1), heading_now[:, None] + rotation[:, 1:]


def ego_boxes(poses: np.ndarray) -> np.ndarray:
    """Corners [M, T, 4, 2] of the ego box at dense plan poses [M, T, 3]."""
    return box_corners(poses[..., 0], poses[..., 1], poses[..., 2], EGO_LENGTH, EGO_WIDTH)


def first_contact(ego: np.ndarray, structured: StructuredObservation, dt: float = CHECK_DT) -> np.ndarray:
    """Index of the first dense step (spaced dt) at which the ego boxes [M, T, 4, 2] overlap an agent's
    forecast box (T if never) -> [M]."""
    n_steps = ego.shape[1]
    history = structured.agents[structured.agent_mask]  # [N, T_hist, 9]
    ahead = bearing_from_ego(np.zeros(2), 0.0, history[:, -1, :2]) <= REAR_ANGLE  # the ego frame
    history = history[ahead]
    if not len(history):
        return np.full(len(ego), n_steps)
    xy, heading = forecast(history, n_steps, dt)
    size = BOX_SCALE * history[:, -1, 6:8]
    agents = box_corners(xy[..., 0], xy[..., 1], heading, size[:, None, 0], size[:, None, 1])  # [N, T, 4, 2]
    hit = boxes_overlap(ego[:, :, None], agents.transpose(1, 0, 2, 3)[None]).any(axis=2)  # [M, T]
    return np.where(hit.any(axis=1), hit.argmax(axis=1), n_steps)


def lane_segments(mask: np.ndarray) -> np.ndarray:
    """[L, P-1] True where both end points of a lane chunk's segment are valid points (mask [L, P])."""
    return mask[:, :-1] & mask[:, 1:]


def open_lane_ends(structured: StructuredObservation) -> np.ndarray:
    """[L, P-1] True at each lane chunk's last segment where no chunk starts within 1 m of its end: the
    lane leaves the observation there (the map's edge, or the radius cut). Chunks of one lane share end
    points, and a successor lane starts where its predecessor ends."""
    lanes, mask = structured.lanes, structured.lane_mask
    segment = lane_segments(mask)
    last = segment & ~np.concatenate([segment[:, 1:], np.zeros((len(segment), 1), bool)], axis=1)
    starts = lanes[:, 0, :2][mask[:, 0]]
    if not len(starts):
        return last
    gap = np.linalg.norm(lanes[:, 1:, None, :2] - starts[None, None], axis=-1).min(axis=-1)
    return last & (gap > 1.0)


def first_off_road(ego: np.ndarray, structured: StructuredObservation, open_ends: bool = False) -> np.ndarray:
    """Index of the first dense step at which a corner of the ego boxes [M, T, 4, 2] lies farther than half
    a lane width from every lane centreline of the observation (T if none) -> [M]. Corners beyond
    KNOWN_RADIUS count as on the road: the observation's lane chunks may not reach them. With open_ends,
    lanes that leave the observation (open_lane_ends) extend straight on past their last point."""
    m, n_steps = ego.shape[:2]
    corners = ego.reshape(-1, 2)
    lanes = structured.lanes
    segment = lane_segments(structured.lane_mask)
    start, end = lanes[:, :-1, :2][segment], lanes[:, 1:, :2][segment]  # [S, 2]
    if not len(start):
        return np.full(m, n_steps)
    half_width = 0.5 * lanes[:, :-1, 4][segment]
    delta = end - start
    along = np.einsum("psd,sd->ps", corners[:, None] - start, delta) / np.maximum((delta**2).sum(-1), 1e-9)
    upper = np.where(open_lane_ends(structured)[segment], np.inf, 1.0) if open_ends else 1.0
    nearest = start + np.clip(along, 0.0, upper)[..., None] * delta  # [P, S, 2]
    inside = (np.linalg.norm(corners[:, None] - nearest, axis=-1) <= half_width).any(axis=1)
    unknown = np.linalg.norm(corners, axis=-1) > KNOWN_RADIUS
    off = ~(inside | unknown).reshape(m, n_steps, 4).all(axis=2)
    return np.where(off.any(axis=1), off.argmax(axis=1), n_steps)


def select_mode(
    modes: np.ndarray, logits: np.ndarray, candidates: np.ndarray, structured: StructuredObservation
) -> int:
    """The candidate mode (indices into modes) that stays on the road longest, then clear of the forecasts
    longest (up to CONTACT_HORIZON_S), then has the highest logit."""
    ego = ego_boxes(densify(modes[candidates]))
    contact = np.minimum(first_contact(ego, structured), round(CONTACT_HORIZON_S / CHECK_DT))
    order = np.lexsort((logits[candidates], contact, first_off_road(ego, structured)))  # last key sorts first
    return int(candidates[order[-1]])
