"""bev-rules on hand-drawn rasters: it follows the route band, keeps its gap to what occupies it, reads the
leader's speed from the previous agent frame and the speed limit from its channel, and brakes smoothly."""

from __future__ import annotations

import numpy as np
import pytest

from agents.bev_rules import COMFORT_DECEL, MAX_DECEL, BevRulesAgent, idm_acceleration
from simbench.agent import AgentInput
from simbench.observe.bev import CHANNELS, SPEED_LIMIT_SCALE, BevConfig
from simbench.observe.structured import STATUS_DIM, STATUS_SPEED
from simbench.scenario import load_scenario
from simbench.world import Command

CONFIG = BevConfig()  # 128 px at 0.5 m/px, the ego at the centre looking up
CENTRE = CONFIG.size // 2


def raster(
    band_shift_px: int = 0,
    car_ahead_m: float | None = None,
    car_before_m: float | None = None,
    speed_limit: float | None = None,
) -> np.ndarray:
    """A straight route band 4 m wide (shifted left by band_shift_px pixels ahead of the ego), a car in it
    car_ahead_m metres ahead now and car_before_m metres ahead in the previous agent frame, and the lane's
    speed limit (m/s) in its channel."""
    bev = np.zeros((len(CHANNELS), CONFIG.size, CONFIG.size), np.uint8)
    route = bev[CHANNELS.index("route")]
    route[CENTRE:, CENTRE - 4 : CENTRE + 4] = 255
    route[:CENTRE, CENTRE - 4 - band_shift_px : CENTRE + 4 - band_shift_px] = 255
    for channel, distance in (("agents_t0", car_ahead_m), ("agents_t-1", car_before_m)):
        if distance is not None:
            row = int(CENTRE - distance / CONFIG.resolution)
            bev[CHANNELS.index(channel), max(0, row - 9) : row + 1, CENTRE - 4 : CENTRE + 4] = 255
    if speed_limit is not None:
        bev[CHANNELS.index("speed_limit"), :, CENTRE - 4 : CENTRE + 4] = round(speed_limit / SPEED_LIMIT_SCALE * 255)
    return bev


def plan(bev: np.ndarray, speed: float) -> np.ndarray:
    agent = BevRulesAgent(CONFIG)
    agent.reset(load_scenario("highway"), 0)
    status = np.zeros(STATUS_DIM)
    status[STATUS_SPEED] = speed
    return agent.act(AgentInput(t=0.0, command=Command.STRAIGHT, status=status, bev=bev)).poses


def test_free_band_speeds_up_toward_the_speed_limit() -> None:
    poses = plan(raster(), 20.0)
    steps = np.diff(np.concatenate([[0.0], poses[:, 0]]))
    assert np.all(np.diff(steps) > 0)  # accelerating
    assert np.abs(poses[:, 1]).max() < 0.3


def test_a_car_close_ahead_makes_it_brake_and_a_far_one_does_not() -> None:
    near = plan(raster(car_ahead_m=12.0, car_before_m=12.0), 15.0)  # stopped: in the same place a frame ago
    far = plan(raster(car_ahead_m=30.0, car_before_m=30.0), 5.0)
    assert near[-1, 0] < 15.0 * 4.0 * 0.5  # braking hard: less than half the constant-speed distance
    assert np.linalg.norm(far[0, :2]) > 5.0 * 0.5  # not braking


def test_it_follows_a_band_that_moves_left() -> None:
    poses = plan(raster(band_shift_px=6), 10.0)  # 3 m to the left from the ego's row on
    assert poses[-1, 1] == pytest.approx(3.0, abs=0.6)


def test_a_leader_driving_at_our_speed_is_followed_where_a_stopped_one_is_braked_for() -> None:
    moving = plan(raster(car_ahead_m=28.0, car_before_m=23.0), 10.0)  # 5 m in 0.5 s: 10 m/s, like the ego
    stopped = plan(raster(car_ahead_m=28.0, car_before_m=28.0), 10.0)
    assert moving[-1, 0] > 10.0 * 4.0 * 0.9  # keeps about its speed
    assert stopped[-1, 0] < 28.0  # stops short of the stopped car


def test_the_speed_limit_channel_caps_the_cruise_speed() -> None:
    limited = plan(raster(speed_limit=10.0), 10.0)
    free = plan(raster(), 10.0)
    assert limited[-1, 0] == pytest.approx(10.0 * 4.0, rel=0.02)  # holds the 10 m/s limit
    assert free[-1, 0] > 10.0 * 4.0 * 1.05  # accelerates toward the scenario's top speed


def test_a_slower_leader_coming_into_view_is_braked_for_comfortably_and_a_stopped_one_in_earnest() -> None:
    # 26.6 m/s, a 16.4 m/s leader 49.5 m ahead: plain IDM asks for about -7.5 m/s^2, 1.1 m/s^2 would do.
    assert idm_acceleration(26.6, 30.0, 49.5, 16.4) == pytest.approx(-COMFORT_DECEL)
    # 15 m/s, a stopped car 9.5 m ahead: stopping needs 20 m/s^2; IDM brakes as hard as it can.
    assert idm_acceleration(15.0, 30.0, 9.5, 0.0) == pytest.approx(-MAX_DECEL)
    assert idm_acceleration(10.0, 30.0, np.inf, 0.0) > 0.0  # a free road: toward the target speed
    assert -COMFORT_DECEL <= idm_acceleration(20.0, 10.0, np.inf, 0.0) < -1.0  # above it: brake, gently
