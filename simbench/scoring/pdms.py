"""The PDM score of one episode, term by term as written in DESIGN.md (NAVSIM v1.1, closed loop).

PDMS = NC * DAC * TLC * (5 * TTC + 5 * EP + 2 * C) / 12, all terms in [0, 1]
(TLC, traffic-light compliance, is 1 on scenarios without signals).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from simbench.geometry import box_corners, boxes_overlap
from simbench.scoring import extended
from simbench.scoring.collisions import REAR_ANGLE, bearing_from_ego, classify_collisions, lane_context
from simbench.scoring.filters import ACCEL_FILTER, JERK_FILTER, YAW_ACCEL_FILTER, YAW_RATE_FILTER, savgol
from simbench.trace import EGO_XY, EgoField, Trace
from simbench.world import LaneType, Signal

TTC_HORIZONS_S = (0.0, 0.3, 0.6, 0.9)  # as NAVSIM; at 0 s a new overlap with an agent ahead counts
TTC_AHEAD_ANGLE = np.deg2rad(30.0)
TTC_MIN_SPEED = 5e-3
EP_MIN_REFERENCE_PROGRESS = 5.0  # metres
WEIGHTS = {"ttc": 5.0, "ep": 5.0, "comfort": 2.0}
COMFORT_BOUNDS = {  # nuPlan / NAVSIM
    "min_lon_accel": -4.05,
    "max_lon_accel": 2.40,
    "max_abs_lat_accel": 4.89,
    "max_abs_jerk": 8.37,
    "max_abs_lon_jerk": 4.13,
    "max_abs_yaw_accel": 1.93,
    "max_abs_yaw_rate": 0.95,
}


@dataclass
class EpisodeScore:
    """One episode's scores. A failed episode scores 0 in PDMS and EPDMS and has no sub-metrics (None):
    it did not run to its end, so its NC or comfort would say nothing about the agent."""

    nc: float | None = None
    dac: float | None = None
    ttc: float | None = None
    comfort: float | None = None
    ep: float | None = None
    tlc: float | None = None
    pdms: float = 0.0
    ec: float | None = None  # NAVSIM v2 extended comfort (simbench.scoring.extended)
    lane_keeping: float | None = None
    epdms: float = 0.0
    any_collision: bool | None = None
    at_fault_collision: bool | None = None
    collision_types: list[str] = field(default_factory=list)
    off_road: bool | None = None
    ttc_violation_s: float | None = None
    comfortable_fraction: float | None = None
    progress_m: float | None = None
    reference_progress_m: float | None = None
    mean_speed: float | None = None
    duration_s: float | None = None
    latency_ms: float | None = None
    # Open loop only (simbench.scoring.open_loop): L2 (m) to the expert's plan at 1 / 2 / 3 s, and the share of
    # plans whose poses overlap an agent's logged box.
    l2_1s: float | None = None
    l2_2s: float | None = None
    l2_3s: float | None = None
    plan_collision: float | None = None
    failure: str | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def no_collision(trace: Trace) -> tuple[float, list]:
    """NC: 0 for an at-fault collision with a vehicle or pedestrian, 0.5 with a static object; the minimum
    over the episode. Each agent's collision is judged at its first contact only."""
    speed = np.linalg.norm(trace.agent_velocity, axis=-1)
    seen: set[int] = set()
    collisions = []
    ego_corners = box_corners(*trace.ego_box())
    agent_corners = box_corners(*trace.agent_box())
    touching = trace.agent_valid & boxes_overlap(ego_corners[:, None], agent_corners)
    for step in np.nonzero(touching.any(axis=1))[0]:
        for c in classify_collisions(
            int(step),
            trace.ego[step],
            trace.agent_ids[step],
            trace.agent_xy[step],
            trace.agent_heading[step],
            speed[step],
            trace.agent_length[step],
            trace.agent_width[step],
            trace.agent_kind[step],
            trace.lanes,
        ):
            if c.agent_id not in seen:
                seen.add(c.agent_id)
                collisions.append(c)
    nc = min([0.5 if c.static_object else 0.0 for c in collisions if c.at_fault], default=1.0)
    return nc, collisions


def drivable_area_compliance(trace: Trace, off_road: np.ndarray) -> float:
    """DAC: 0 if any corner of the ego box leaves the drivable area at any step."""
    return 0.0 if off_road.any() else 1.0


def _first_contact_steps(agent_ids: np.ndarray, touching: np.ndarray) -> dict[int, int]:
    """Agent id -> the first step its box overlaps the ego's."""
    first: dict[int, int] = {}
    for step, slot in zip(*np.nonzero(touching)):
        first.setdefault(int(agent_ids[step, slot]), int(step))
    return first


def _already_collided(ids: np.ndarray, first_contact: dict[int, int], before: np.ndarray) -> np.ndarray:
    """[S, N]: whether the agent in each slot had touched the ego before step before[s]."""
    if not first_contact:
        return np.zeros(ids.shape, dtype=bool)
    steps = np.vectorize(lambda i: first_contact.get(int(i), np.iinfo(np.int64).max), otypes=[np.int64])(ids)
    return steps < before[:, None]


def ttc_overlap(
    x: np.ndarray,
    y: np.ndarray,
    heading: np.ndarray,
    travel: np.ndarray,
    length: np.ndarray,
    width: np.ndarray,
    agent_corners: np.ndarray,
) -> np.ndarray:
    """The TTC test that the scorer, the env's reward and PDM-Closed share: the ego box moved `travel` metres
    along its heading against agent boxes [..., N, 4, 2], whose agent axis follows the ego's axes -> [..., N]."""
    ego = box_corners(x + travel * np.cos(heading), y + travel * np.sin(heading), heading, length, width)
    return boxes_overlap(ego[..., None, :, :], agent_corners)


def time_to_collision(
    trace: Trace, multiple_lanes: np.ndarray, off_road: np.ndarray, in_junction: np.ndarray
) -> tuple[float, float | None]:
    """TTC: project the ego box along its heading at constant speed by 0, 0.3, 0.6, 0.9 s and intersect with
    the agents' recorded boxes then. Counts if the other is ahead (< 30 deg) or, while the ego spans lanes /
    is off-road / in a junction, if it is not behind. Returns (TTC, time of the first violation)."""
    x, y, heading, length, width = trace.ego_box()
    speed = trace.ego[:, EgoField.SPEED]
    relaxed = multiple_lanes | off_road | in_junction
    n_steps = len(trace)
    ego_now = box_corners(x, y, heading, length, width)
    agents_now = box_corners(*trace.agent_box())
    touching = trace.agent_valid & boxes_overlap(ego_now[:, None], agents_now)
    collided_ids = _first_contact_steps(trace.agent_ids, touching)
    violation_steps = []
    for horizon in TTC_HORIZONS_S:
        offset = int(round(horizon / trace.dt))
        if offset >= n_steps:
            break
        now = np.arange(n_steps - offset)
        later = now + offset
        moving = speed[now] >= TTC_MIN_SPEED
        corners = box_corners(*trace.agent_box(later))
        travel = speed[now] * horizon
        hit = trace.agent_valid[later] & ttc_overlap(
            x[now], y[now], heading[now], travel, length[now], width[now], corners
        )
        # As NAVSIM: an agent that has already collided with the ego is the collision metric's business. At the
        # 0 s horizon a first contact at this very step is still a new overlap and counts; later horizons skip
        # every agent in contact by now.
        hit &= ~_already_collided(trace.agent_ids[later], collided_ids, now + (offset > 0))
        ego_xy = np.stack([x[now], y[now]], -1)[:, None]
        bearing = bearing_from_ego(ego_xy, heading[now][:, None], trace.agent_xy[later])
        counts = hit & ((bearing < TTC_AHEAD_ANGLE) | (relaxed[now][:, None] & (bearing <= REAR_ANGLE)))
        violation_steps.extend(now[moving & counts.any(axis=1)].tolist())
    if not violation_steps:
        return 1.0, None
    return 0.0, float(trace.t[min(violation_steps)] - trace.t[0])


def traffic_light_compliance(trace: Trace) -> float:
    """TLC: 0 if the ego's front bumper crosses the stop line (the end) of its lane into a junction while that
    lane's signal is red; 1 otherwise, and on scenarios without signals."""
    if not (trace.signals == Signal.RED).any():
        return 1.0
    x, y, heading, length, _ = trace.ego_box()
    front = np.stack([x + 0.5 * length * np.cos(heading), y + 0.5 * length * np.sin(heading)], -1)
    member = trace.lanes.lane_membership(front)  # [T, L]
    junction = trace.lanes.types == LaneType.JUNCTION
    for step in range(len(trace) - 1):
        red_lanes = np.nonzero(member[step] & (trace.signals[step] == Signal.RED) & ~junction)[0]
        for lane in red_lanes:
            entered = [s for s in trace.lanes.successors[lane] if member[step + 1, s]]
            if entered and not member[step + 1, lane]:
                return 0.0
    return 1.0


# The episode starts with this many copies of the spawn state, as NAVSIM v2 prepends the history: the filters
# then see a car that was already driving, not an edge they must extrapolate.
COMFORT_PADDING = JERK_FILTER[0] + ACCEL_FILTER[0]


def _pad_with_spawn_state(trace: Trace, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(speed, lon accel, yaw rate, unwrapped heading) with n steps of the spawn state's motion before t = 0."""
    speed, accel, yaw_rate = (trace.ego[:, column] for column in (EgoField.SPEED, EgoField.ACCEL, EgoField.YAW_RATE))
    heading = np.unwrap(trace.ego[:, EgoField.HEADING])
    before = -np.arange(n, 0, -1) * trace.dt
    return (
        np.concatenate([np.full(n, speed[0]), speed]),
        np.concatenate([np.full(n, accel[0]), accel]),
        np.concatenate([np.full(n, yaw_rate[0]), yaw_rate]),
        np.concatenate([heading[0] + yaw_rate[0] * before, heading]),
    )


def comfort_signals(trace: Trace) -> dict[str, np.ndarray]:
    """The filtered signal that each comfort bound checks, one value per step of the episode.

    Lateral acceleration is speed x recorded yaw rate (the kinematic model's centripetal term), since
    the backends record no body-frame acceleration."""
    dt, n = trace.dt, COMFORT_PADDING
    speed, accel, yaw_rate, heading = _pad_with_spawn_state(trace, n)
    lon_accel = savgol(accel, dt, *ACCEL_FILTER)
    lat_accel = savgol(speed * yaw_rate, dt, *ACCEL_FILTER)
    signals = {
        "lon_accel": lon_accel,
        "lat_accel": lat_accel,
        "jerk": savgol(np.hypot(lon_accel, lat_accel), dt, *JERK_FILTER, deriv=1),
        "lon_jerk": savgol(lon_accel, dt, *JERK_FILTER, deriv=1),
        "yaw_rate": savgol(heading, dt, *YAW_RATE_FILTER, deriv=1),
        "yaw_accel": savgol(heading, dt, *YAW_ACCEL_FILTER, deriv=2),
    }
    return {name: values[n:] for name, values in signals.items()}


def comfortable_steps(trace: Trace) -> dict[str, np.ndarray]:
    """Per bound of COMFORT_BOUNDS, whether it holds at each step."""
    signals, b = comfort_signals(trace), COMFORT_BOUNDS
    return {
        "min_lon_accel": signals["lon_accel"] > b["min_lon_accel"],
        "max_lon_accel": signals["lon_accel"] < b["max_lon_accel"],
        "max_abs_lat_accel": np.abs(signals["lat_accel"]) < b["max_abs_lat_accel"],
        "max_abs_jerk": np.abs(signals["jerk"]) < b["max_abs_jerk"],
        "max_abs_lon_jerk": np.abs(signals["lon_jerk"]) < b["max_abs_lon_jerk"],
        "max_abs_yaw_accel": np.abs(signals["yaw_accel"]) < b["max_abs_yaw_accel"],
        "max_abs_yaw_rate": np.abs(signals["yaw_rate"]) < b["max_abs_yaw_rate"],
    }


def comfort(trace: Trace) -> tuple[float, float]:
    """C: 1 if at every step of the executed trajectory all six nuPlan comfort bounds hold (nuPlan's
    closed-loop rule, nuPlan's filters, the start padded with the spawn state). Returns (C, fraction)."""
    ok = np.logical_and.reduce(list(comfortable_steps(trace).values()))
    return (1.0 if ok.all() else 0.0), float(ok.mean()) if len(ok) else 1.0


def progress_along_route(trace: Trace) -> float:
    """Metres travelled along the route centreline from the first to the last step (never negative)."""
    start, end = trace.route.station(trace.ego[0, EGO_XY]), trace.route.station(trace.ego[-1, EGO_XY])
    return max(0.0, end - start)


def ego_progress(progress: float, reference_progress: float | None) -> float:
    """EP: progress over the reference planner's on the same scenario and seed, capped at 1; 1 when the
    reference makes less than 5 m."""
    if reference_progress is None or reference_progress < EP_MIN_REFERENCE_PROGRESS:
        return 1.0
    return float(np.clip(progress / reference_progress, 0.0, 1.0))


def combine(nc: float, dac: float, ttc: float, ep: float, c: float, tlc: float = 1.0) -> float:
    weighted = WEIGHTS["ttc"] * ttc + WEIGHTS["ep"] * ep + WEIGHTS["comfort"] * c
    return nc * dac * tlc * weighted / sum(WEIGHTS.values())


def score_trace(trace: Trace, reference_progress: float | None) -> EpisodeScore:
    """Score a finished episode. A failed episode (agent error, timeout, crash) scores 0 with its reason;
    what it measured before it failed (progress, speed, latency) is kept, its sub-metrics are None."""
    score = EpisodeScore(failure=trace.meta.get("failure"), reference_progress_m=reference_progress)
    if len(trace) < 2:
        score.failure = score.failure or "empty trace"
        return score
    score.duration_s = float(trace.t[-1] - trace.t[0])
    score.mean_speed = float(trace.ego[:, EgoField.SPEED].mean())
    score.progress_m = progress_along_route(trace)
    score.latency_ms = float(trace.plan_latency_ms.mean()) if len(trace.plan_latency_ms) else 0.0
    if score.failure:
        return score
    corners = box_corners(*trace.ego_box())
    multiple_lanes, off_road, in_junction = lane_context(trace.lanes, corners, trace.ego[:, EGO_XY])
    score.nc, collisions = no_collision(trace)
    score.any_collision = bool(collisions)
    score.at_fault_collision = any(c.at_fault for c in collisions)
    score.collision_types = [c.kind.value for c in collisions]
    score.dac = drivable_area_compliance(trace, off_road)
    score.off_road = bool(off_road.any())
    score.ttc, score.ttc_violation_s = time_to_collision(trace, multiple_lanes, off_road, in_junction)
    score.comfort, score.comfortable_fraction = comfort(trace)
    score.ep = ego_progress(score.progress_m, reference_progress)
    score.tlc = traffic_light_compliance(trace)
    score.pdms = combine(score.nc, score.dac, score.ttc, score.ep, score.comfort, score.tlc)
    score.ec = extended.extended_comfort(trace)
    score.lane_keeping = extended.lane_keeping(trace, in_junction)
    score.epdms = extended_pdms(score)
    return score


def extended_pdms(score: EpisodeScore) -> float:
    """EPDMS from a score's terms (NAVSIM v2, simbench.scoring.extended), HC being the comfort term C."""
    terms = {
        "ttc": score.ttc,
        "ep": score.ep,
        "lane_keeping": score.lane_keeping,
        "comfort": score.comfort,
        "ec": score.ec,
    }
    return extended.epdms(score.nc, score.dac, score.tlc, terms)
