"""NAVSIM v2's extended terms on hand-made traces: extended comfort, lane keeping and EPDMS."""

from __future__ import annotations

import numpy as np
import pytest
from test_scoring import make_trace, positions, score

from simbench.control import PLAN_DT, PLAN_STEPS
from simbench.scoring import extended
from simbench.trace import EGO_FIELDS, EgoField, Trace

PLAN_T = np.arange(1, PLAN_STEPS + 1) * PLAN_DT


def _with_plans(trace: Trace, every: int, plan) -> Trace:
    """Attach a plan every `every` steps; plan(k) gives plan k's poses in the ego frame."""
    trace.plan_steps = np.arange(0, len(trace) - 1, every)
    trace.plan_poses = np.stack([plan(k) for k in range(len(trace.plan_steps))])
    return trace


def _straight(speed: float, decel: float = 0.0) -> np.ndarray:
    x = speed * PLAN_T - 0.5 * decel * PLAN_T**2
    return np.stack([x, np.zeros(PLAN_STEPS), np.zeros(PLAN_STEPS)], -1)


def _cruise(n: int = 60) -> Trace:
    return make_trace(positions(0.0, 15.0, n), speed=15.0)


def test_consistent_plans_have_full_extended_comfort() -> None:
    trace = _with_plans(_cruise(), 5, lambda k: _straight(15.0))
    assert extended.consecutive_plans_agree(trace).all()
    assert extended.extended_comfort(trace) == 1.0


def test_a_plan_that_changes_its_mind_breaks_extended_comfort() -> None:
    """Every other plan brakes at 3 m/s2: each pair differs in acceleration by 3 m/s2 RMS (limit 0.7)."""
    trace = _with_plans(_cruise(), 5, lambda k: _straight(15.0, 3.0 * (k % 2)))
    assert not extended.consecutive_plans_agree(trace).any()
    assert extended.extended_comfort(trace) == 0.0


def test_one_inconsistent_pair_in_four() -> None:
    trace = _with_plans(_cruise(25), 5, lambda k: _straight(15.0, 3.0 * (k == 4)))  # plans 0..4: pair 3-4 differs
    assert extended.consecutive_plans_agree(trace).tolist() == [True, True, True, False]
    assert extended.extended_comfort(trace) == pytest.approx(0.75)


def test_extended_comfort_is_one_with_a_single_plan() -> None:
    trace = _with_plans(_cruise(5), 5, lambda k: _straight(15.0))
    assert extended.extended_comfort(trace) == 1.0


# -- two-frame EC of rollouts (open loop): two plans made 0.5 s apart, each driven 4 s at 10 Hz; they share
# the 36 steps from t = 0.5 s to t = 4.0 s, where t has mean 2.25 s and standard deviation
# 0.1 x sqrt((36^2 - 1) / 12) = 1.0388 s.
PREVIOUS_T, CURRENT_T = 0.1 * np.arange(41), 0.5 + 0.1 * np.arange(41)


def _states(t: np.ndarray, accel, heading=0.0) -> np.ndarray:
    """Ego states [T, 9] at the times t with the given acceleration and heading (scalars or per-step)."""
    states = np.zeros((len(t), len(EGO_FIELDS)))
    states[:, EgoField.ACCEL] = np.broadcast_to(accel, t.shape)
    states[:, EgoField.HEADING] = np.broadcast_to(heading, t.shape)
    return states


def _ec(previous: np.ndarray, current: np.ndarray, offset: int = 5) -> float | None:
    return extended.two_frame_extended_comfort(previous, current, offset, 0.1)


@pytest.mark.parametrize(
    ("previous_accel", "current_accel", "current_yaw_rate", "expected"),
    [
        # RMS of the differences: acceleration 0.6 (<= 0.7), jerk 0, yaw rate 0.05 (<= 0.1), yaw accel 0
        (0.4, 1.0, 0.05, 1.0),
        (0.2, 1.0, 0.0, 0.0),  # acceleration 0.8 > 0.7
        (2.0 + 0.6 * (PREVIOUS_T - 2.25), 2.0, 0.0, 0.0),  # acceleration 0.6 x 1.0388 = 0.62, jerk 0.6 > 0.5
        (2.0 + 0.4 * (PREVIOUS_T - 2.25), 2.0, 0.0, 1.0),  # acceleration 0.42, jerk 0.4
        (0.0, 0.0, 0.12, 0.0),  # yaw rate 0.12 > 0.1
        (-1.0, 1.0, 0.0, 1.0),  # NAVSIM compares the acceleration's magnitude: braking and speeding up agree
    ],
)
def test_two_frame_extended_comfort_by_hand(previous_accel, current_accel, current_yaw_rate, expected) -> None:
    """Savitzky-Golay filters of order 2 keep constants and ramps exactly, so every RMS is worked out by hand."""
    previous = _states(PREVIOUS_T, previous_accel)
    current = _states(CURRENT_T, current_accel, current_yaw_rate * CURRENT_T)
    assert _ec(previous, current) == expected


def test_two_frame_extended_comfort_compares_the_shared_steps_only() -> None:
    """The previous plan brakes hard during the 0.5 s before the current one is made, then both cruise:
    over the steps they share they agree. Comparing the first 36 steps of each, or filtering the whole
    rollout before cutting it, would see that braking."""
    previous = _states(PREVIOUS_T, np.where(PREVIOUS_T < 0.45, 3.0, 0.0))
    assert _ec(previous, _states(CURRENT_T, 0.0)) == 1.0


def test_two_frame_extended_comfort_needs_a_pair() -> None:
    previous, current = _states(PREVIOUS_T, 0.0), _states(CURRENT_T, 0.0)
    assert _ec(previous, current, offset=6) is None  # 0.6 s apart: NAVSIM's frames are at most 0.55 s apart
    assert _ec(previous, current[:9]) is None  # under 1 s of overlap (a rollout the log's end cuts short)
    assert _ec(previous, current[:10]) == 1.0


def test_epdms_without_ec_leaves_its_weight_out() -> None:
    terms = {"ttc": 1.0, "ep": 0.5, "lane_keeping": 0.0, "comfort": 1.0, "ec": None}
    assert extended.epdms(1.0, 1.0, 1.0, terms) == pytest.approx((5 + 2.5 + 0 + 2) / 14)


@pytest.mark.parametrize(("steps_off_centre", "expected"), [(0, 1.0), (19, 1.0), (20, 0.0)])
def test_lane_keeping_allows_under_two_seconds_off_centre(steps_off_centre: int, expected: float) -> None:
    """0.6 m beside lane 0's centreline for N steps at 10 Hz; 20 steps (2 s) break lane keeping."""
    n = 40
    y = np.where(np.arange(n) < steps_off_centre, 0.6, 0.0)
    trace = make_trace(positions(0.0, 15.0, n), y=y, speed=15.0)
    assert extended.lane_keeping(trace, np.zeros(n, dtype=bool)) == expected


def test_lane_keeping_skips_junctions_without_resetting() -> None:
    """Two 15-step runs off the centre with junction steps between them add up to one 30-step run."""
    n = 40
    y = np.where(np.arange(n) < 35, 0.6, 0.0)
    junction = (np.arange(n) >= 15) & (np.arange(n) < 20)
    trace = make_trace(positions(0.0, 15.0, n), y=y, speed=15.0)
    assert extended.lane_keeping(trace, junction) == 0.0
    assert extended.lane_keeping(trace, np.arange(n) < 35) == 1.0


def test_distance_to_nearest_centerline() -> None:
    trace = _cruise(3)
    points = np.array([[10.0, 0.3], [10.0, 2.5], [10.0, 5.0]])  # lanes at y = 0 and y = 4
    np.testing.assert_allclose(extended.distance_to_nearest_centerline(trace.lanes, points), [0.3, 1.5, 1.0])


def test_epdms_formula() -> None:
    terms = {"ttc": 1.0, "ep": 0.5, "lane_keeping": 0.0, "comfort": 1.0, "ec": 0.5}
    assert extended.epdms(1.0, 1.0, 1.0, terms) == pytest.approx((5 + 2.5 + 0 + 2 + 1) / 16)
    assert extended.epdms(1.0, 0.0, 1.0, terms) == 0.0
    assert extended.epdms(0.5, 1.0, 1.0, dict.fromkeys(terms, 1.0)) == pytest.approx(0.5)


def test_clean_drive_scores_one_in_epdms() -> None:
    trace = _with_plans(make_trace(positions(0.0, 15.0, 40), speed=15.0), 5, lambda k: _straight(15.0))
    result = score(trace, reference=50.0)
    assert (result.ec, result.lane_keeping, result.epdms) == (1.0, 1.0, pytest.approx(1.0))
