"""NAVSIM v2's extended terms, adapted to closed loop: extended comfort (EC), lane keeping (LK) and EPDMS.

EPDMS = NC * DAC * TLC * (5 TTC + 5 EP + 2 LK + 2 HC + 2 EC) / 16, with HC (history comfort) the
episode's comfort term C. Adaptations from NAVSIM v2 (which scores one 4 s plan per scene):
- EC compares every pair of consecutive plans of the episode over their overlap in time, not one pair per
  scene; the episode's EC is the fraction of pairs that agree (NAVSIM's mean over scenes).
- The plans are poses at 0.5 s, not a tracker's 10 Hz rollout: each is resampled at 0.1 s along a cubic
  spline through the planning-time pose and its eight poses, and its acceleration is the spline's.
  Open loop has NAVSIM's rollouts (every plan driven from a logged state): there
  :func:`two_frame_extended_comfort` is NAVSIM's definition itself, one 0 / 1 value per plan.
- LK measures the ego centre's distance to the nearest lane centreline (closed loop has no single
  per-scene centreline to follow), and skips junction steps as NAVSIM skips intersections.
- Driving-direction compliance (DDC) is left out: the highway-env maps have no oncoming lanes to drive in.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from simbench.control import PLAN_DT, PLAN_STEPS
from simbench.geometry import to_world
from simbench.scoring.filters import ACCEL_FILTER, JERK_FILTER, YAW_RATE_FILTER, savgol
from simbench.trace import EGO_POSE, EGO_XY, EgoField, Trace
from simbench.world import LaneMap

# NAVSIM v2 (pdm_comfort_metrics.py): the RMS of each difference between two consecutive plans must not
# exceed these.
EC_THRESHOLDS = {"acceleration": 0.7, "jerk": 0.5, "yaw_rate": 0.1, "yaw_accel": 0.1}
EC_DT = 0.1
EC_MIN_OVERLAP_S = 1.0  # a pair of plans that overlaps less is no pair (closed loop; open loop near the log's end)
EC_MAX_GAP_S = 0.55  # NAVSIM v2 infer_start_adjacent_mapping: frames at most this far apart make a pair
LANE_KEEPING_DEVIATION_M = 0.5  # NAVSIM v2 PDMScorerConfig.lane_keeping_deviation_limit
LANE_KEEPING_WINDOW_S = 2.0  # ... lane_keeping_horizon_window
EPDMS_WEIGHTS = {"ttc": 5.0, "ep": 5.0, "lane_keeping": 2.0, "comfort": 2.0, "ec": 2.0}


def _motion_features(acceleration: np.ndarray, heading: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """Acceleration, jerk, yaw rate and yaw acceleration from a sampled acceleration magnitude and heading,
    with the filters NAVSIM v2's extract_features applies (its rounding to 8 decimals is left out)."""
    acceleration = savgol(acceleration, dt, *ACCEL_FILTER)
    return {
        "acceleration": acceleration,
        "jerk": savgol(acceleration, dt, *JERK_FILTER, deriv=1),
        "yaw_rate": savgol(heading, dt, *YAW_RATE_FILTER, deriv=1),
        "yaw_accel": savgol(heading, dt, *YAW_RATE_FILTER, deriv=2),  # NAVSIM v2 keeps order 2 here
    }


def _plan_features(times: np.ndarray, poses: np.ndarray, at: np.ndarray) -> dict[str, np.ndarray]:
    """The motion features of a world-frame plan, sampled at `at` along cubic splines through its poses."""
    x, y = CubicSpline(times, poses[:, 0]), CubicSpline(times, poses[:, 1])
    heading_at = CubicSpline(times, np.unwrap(poses[:, 2]))(at)
    return _motion_features(np.hypot(x(at, 2), y(at, 2)), heading_at, EC_DT)


def _agree(first: dict[str, np.ndarray], second: dict[str, np.ndarray]) -> bool:
    """Whether the RMS of every feature's difference is within its EC threshold."""
    rms = {name: float(np.sqrt(np.mean((first[name] - second[name]) ** 2))) for name in EC_THRESHOLDS}
    return all(rms[name] <= limit for name, limit in EC_THRESHOLDS.items())


def _world_plan(trace: Trace, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(times [9], world poses [9, 3]) of plan k, starting with the ego's pose when it was made."""
    step = int(trace.plan_steps[k])
    x, y, heading = trace.ego[step, EGO_POSE]
    poses = np.asarray(trace.plan_poses[k], dtype=float)
    xy = to_world(poses[:, :2], np.array([x, y]), heading)
    world = np.concatenate([[[x, y, heading]], np.column_stack([xy, heading + poses[:, 2]])])
    return trace.t[step] + np.arange(PLAN_STEPS + 1) * PLAN_DT, world


def consecutive_plans_agree(trace: Trace) -> np.ndarray:
    """Per pair of consecutive plans with at least 1 s of overlap: whether their motion agrees (NAVSIM v2's
    two-frame extended comfort)."""
    agree = []
    for k in range(len(trace.plan_steps) - 1):
        (t0, first), (t1, second) = _world_plan(trace, k), _world_plan(trace, k + 1)
        overlap = np.arange(t1[0], t0[-1] + 1e-9, EC_DT)
        if len(overlap) < int(round(EC_MIN_OVERLAP_S / EC_DT)):
            continue
        agree.append(_agree(_plan_features(t0, first, overlap), _plan_features(t1, second, overlap)))
    return np.array(agree, dtype=bool)


def extended_comfort(trace: Trace) -> float:
    """EC: the fraction of consecutive plan pairs that agree; 1 with fewer than two plans."""
    agree = consecutive_plans_agree(trace)
    return float(agree.mean()) if len(agree) else 1.0


def _state_features(states: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """The motion features of ego states [T, 9] (EGO_FIELDS) at the step dt. NAVSIM takes the magnitude of
    the state's acceleration vector; its bicycle model's states have no lateral component, and neither do
    these, so that is |longitudinal acceleration|."""
    return _motion_features(np.abs(states[:, EgoField.ACCEL]), np.unwrap(states[:, EgoField.HEADING]), dt)


def two_frame_extended_comfort(previous: np.ndarray, current: np.ndarray, offset: int, dt: float) -> float | None:
    """NAVSIM v2's two-frame EC of one plan (SceneAggregator._compute_two_frame_comfort and
    ego_is_two_frame_extended_comfort): `previous` and `current` are the ego states [T, 9] of two plans, each
    driven from the logged state where it was made, `offset` steps of dt apart. Over the steps both cover
    (previous[offset:] against current[:n]), the features are extracted from each cut and compared: 1.0 if
    the RMS of every difference is within its threshold, else 0.0. None when they are no pair: made more
    than 0.55 s apart (NAVSIM's adjacency), or overlapping less than 1 s (a plan near the log's end, whose
    rollout the log cuts short; NAVSIM's always overlap 3.5 s)."""
    if not 0 < offset * dt <= EC_MAX_GAP_S:
        return None
    n = min(len(previous) - offset, len(current))
    if n < int(round(EC_MIN_OVERLAP_S / dt)):
        return None
    return float(_agree(_state_features(previous[offset : offset + n], dt), _state_features(current[:n], dt)))


def distance_to_nearest_centerline(lanes: LaneMap, points: np.ndarray) -> np.ndarray:
    """[N]: each point's distance to the closest point of any lane centreline."""
    rel = points[:, None, :] - lanes.seg_start[None]
    along = np.clip(np.einsum("nsd,sd->ns", rel, lanes.seg_dir), 0.0, lanes.seg_len[None])
    closest = lanes.seg_start[None] + along[..., None] * lanes.seg_dir[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=-1).min(axis=1)


def lane_keeping(trace: Trace, in_junction: np.ndarray) -> float:
    """LK: 0 if the ego centre stays more than 0.5 m from every lane centreline for 2 s in a row; junction
    steps neither count nor break a run (as NAVSIM v2 treats intersections)."""
    deviation = distance_to_nearest_centerline(trace.lanes, trace.ego[:, EGO_XY])
    needed, run = int(np.ceil(LANE_KEEPING_WINDOW_S / trace.dt - 1e-9)), 0
    for deviates, junction in zip(deviation > LANE_KEEPING_DEVIATION_M, in_junction):
        if junction:
            continue
        run = run + 1 if deviates else 0
        if run >= needed:
            return 0.0
    return 1.0


def epdms(nc: float, dac: float, tlc: float, terms: dict[str, float | None]) -> float:
    """NAVSIM v2's extended PDMS from the multipliers and the weighted terms named in EPDMS_WEIGHTS. An EC of
    None (a plan with no previous one) drops EC and its weight, as NAVSIM's compute_final_scores does."""
    weights = {name: w for name, w in EPDMS_WEIGHTS.items() if not (name == "ec" and terms["ec"] is None)}
    weighted = sum(weight * terms[name] for name, weight in weights.items())
    return nc * dac * tlc * weighted / sum(weights.values())
