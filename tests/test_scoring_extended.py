"""NAVSIM v2's extended terms on hand-made traces: extended comfort, lane keeping and EPDMS."""

from __future__ import annotations

import numpy as np
import pytest
from test_scoring import make_trace, positions, score

from simbench.control import PLAN_DT, PLAN_STEPS
from simbench.scoring import extended
from simbench.trace import Trace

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
