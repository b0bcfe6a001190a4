"""bev-rules on hand-drawn rasters: it follows the route band and keeps its gap to what occupies it."""

from __future__ import annotations

import numpy as np
import pytest

from agents.bev_rules import BevRulesAgent
from simbench.agent import AgentInput
from simbench.observe.bev import CHANNELS, BevConfig
from simbench.observe.structured import STATUS_DIM, STATUS_SPEED
from simbench.scenario import load_scenario
from simbench.world import Command

CONFIG = BevConfig()  # 128 px at 0.5 m/px, the ego at the centre looking up
CENTRE = CONFIG.size // 2


def raster(band_shift_px: int = 0, car_ahead_m: float | None = None) -> np.ndarray:
    """A straight route band 4 m wide (shifted left by band_shift_px pixels ahead of the ego), and a car
    in it car_ahead_m metres ahead."""
    bev = np.zeros((len(CHANNELS), CONFIG.size, CONFIG.size), np.uint8)
    route = bev[CHANNELS.index("route")]
    route[CENTRE:, CENTRE - 4 : CENTRE + 4] = 255
    route[:CENTRE, CENTRE - 4 - band_shift_px : CENTRE + 4 - band_shift_px] = 255
    if car_ahead_m is not None:
        row = int(CENTRE - car_ahead_m / CONFIG.resolution)
        bev[CHANNELS.index("agents_t0"), row - 9 : row + 1, CENTRE - 4 : CENTRE + 4] = 255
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
    near, far = plan(raster(car_ahead_m=12.0), 15.0), plan(raster(car_ahead_m=25.0), 5.0)
    assert near[-1, 0] < 15.0 * 4.0 * 0.5  # braking hard: less than half the constant-speed distance
    assert far[0, 0] > 5.0 * 0.5  # not braking


def test_it_follows_a_band_that_moves_left() -> None:
    poses = plan(raster(band_shift_px=6), 10.0)  # 3 m to the left from the ego's row on
    assert poses[-1, 1] == pytest.approx(3.0, abs=0.6)
