"""NAVSIM v2's extended terms, adapted to closed loop: extended comfort (EC), lane keeping (LK) and EPDMS.

EPDMS = NC * DAC * TLC * (5 TTC + 5 EP + 2 LK + 2 HC + 2 EC) / 16, with HC (history comfort) the
episode's comfort term C. Adaptations from NAVSIM v2 (which scores one 4 s plan per scene):
- EC compares every pair of consecutive plans of the episode over their overlap in time, not one pair per
  scene; the episode's EC is the fraction of pairs that agree (NAVSIM's mean over scenes).
- The plans are poses at 0.5 s, not a tracker's 10 Hz rollout: each is resampled at 0.1 s along a cubic
  spline through the planning-time pose and its eight poses, and its acceleration is the spline's.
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
from simbench.trace import EGO_POSE, EGO_XY, Trace
from simbench.world import LaneMap

# NAVSIM v2 (pdm_comfort_metrics.py): the RMS of each difference between two consecutive plans must not
# exceed these.
EC_THRESHOLDS = {"acceleration": 0.7, "jerk": 0.5, "yaw_rate": 0.1, "yaw_accel": 0.1}
EC_DT = 0.1
LANE_KEEPING_DEVIATION_M = 0.5  # NAVSIM v2 PDMScorerConfig.lane_keeping_deviation_limit
LANE_KEEPING_WINDOW_S = 2.0  # ... lane_keeping_horizon_window
EPDMS_WEIGHTS = {"ttc": 5.0, "ep": 5.0, "lane_keeping": 2.0, "comfort": 2.0, "ec": 2.0}


def _plan_features(times: np.ndarray, poses: np.ndarray, at: np.ndarray) -> dict[str, np.ndarray]:
    """Acceleration magnitude, jerk, yaw rate and yaw acceleration of a world-frame plan, sampled at `at`,
    with the filters NAVSIM v2's extract_features applies."""
    x, y = CubicSpline(times, poses[:, 0]), CubicSpline(times, poses[:, 1])
    heading = np.unwrap(poses[:, 2])
    acceleration = savgol(np.hypot(x(at, 2), y(at, 2)), EC_DT, *ACCEL_FILTER)
    heading_at = CubicSpline(times, heading)(at)
    return {
        "acceleration": acceleration,
        "jerk": savgol(acceleration, EC_DT, *JERK_FILTER, deriv=1),
        "yaw_rate": savgol(heading_at, EC_DT, *YAW_RATE_FILTER, deriv=1),
        "yaw_accel": savgol(heading_at, EC_DT, *YAW_RATE_FILTER, deriv=2),  # NAVSIM v2 keeps order 2 here
    }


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
        if len(overlap) < int(round(1.0 / EC_DT)):
            continue
        a, b = _plan_features(t0, first, overlap), _plan_features(t1, second, overlap)
        rms = {name: float(np.sqrt(np.mean((a[name] - b[name]) ** 2))) for name in EC_THRESHOLDS}
        agree.append(all(rms[name] <= limit for name, limit in EC_THRESHOLDS.items()))
    return np.array(agree, dtype=bool)


def extended_comfort(trace: Trace) -> float:
    """EC: the fraction of consecutive plan pairs that agree; 1 with fewer than two plans."""
    agree = consecutive_plans_agree(trace)
    return float(agree.mean()) if len(agree) else 1.0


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


def epdms(nc: float, dac: float, tlc: float, terms: dict[str, float]) -> float:
    """NAVSIM v2's extended PDMS from the multipliers and the weighted terms named in EPDMS_WEIGHTS."""
    weighted = sum(weight * terms[name] for name, weight in EPDMS_WEIGHTS.items())
    return nc * dac * tlc * weighted / sum(EPDMS_WEIGHTS.values())
