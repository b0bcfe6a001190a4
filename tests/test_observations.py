"""Structured observations and the BEV raster on the real highway backend (highway-env, seed 0)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from simbench.backends import make_backend
from simbench.control import Control
from simbench.geometry import to_local
from simbench.observe.bev import CHANNELS, GREY_CHANNELS, SPEED_LIMIT_SCALE, BevConfig, BevRenderer, heading_code
from simbench.observe.structured import STATUS_SPEED, StructuredObserver
from simbench.scenario import load_scenario
from simbench.world import Signal, World

N_STEPS = 5  # after reset: 6 Worlds, 0.5 s


def rollout(seed: int = 0, n_steps: int = N_STEPS) -> list[World]:
    backend = make_backend(load_scenario("highway"))
    try:
        history = [backend.reset(seed)]
        for _ in range(n_steps):
            history.append(backend.step(Control(0.0, 0.0)))
    finally:
        backend.close()
    return history


@pytest.fixture(scope="module")
def history() -> list[World]:
    return rollout()


@pytest.fixture(scope="module")
def structured(history):
    return StructuredObserver()(history, 10.0)


@pytest.fixture(scope="module")
def bev(history) -> np.ndarray:
    return BevRenderer()(history, 10.0)


def local_agents(world: World) -> np.ndarray:
    return to_local(world.agents.xy, world.ego.xy, world.ego.heading)


# -- structured ----------------------------------------------------------------------------------------


def test_structured_shapes_and_dtypes(structured) -> None:
    obs = structured
    assert obs.agents.shape == (32, 4, 9) and obs.agents.dtype == np.float32
    assert obs.agent_mask.shape == (32,) and obs.agent_mask.dtype == np.bool_
    assert obs.agent_ids.shape == (32,) and obs.agent_ids.dtype == np.int64
    assert obs.lanes.shape == (32, 20, 8) and obs.lanes.dtype == np.float32
    assert obs.lane_mask.shape == (32, 20) and obs.lane_mask.dtype == np.bool_
    assert obs.lane_types.shape == (32,) and obs.lane_types.dtype == np.int64
    assert obs.status.shape == (10,) and obs.status.dtype == np.float32
    assert obs.agent_mask.any() and obs.lane_mask.any()
    np.testing.assert_array_equal(obs.agent_mask, obs.agent_ids >= 0)
    assert np.isfinite(obs.agents).all() and np.isfinite(obs.lanes).all()


def test_structured_padding_is_zero(structured) -> None:
    obs = structured
    assert (obs.agents[~obs.agent_mask] == 0).all()
    assert (obs.lanes[~obs.lane_mask] == 0).all()
    assert (obs.agent_ids[~obs.agent_mask] == -1).all()
    # Agents are packed first; lane chunks are masked by a prefix of points.
    n_agents = int(obs.agent_mask.sum())
    assert obs.agent_mask[:n_agents].all()
    for mask in obs.lane_mask:
        valid = int(mask.sum())
        assert mask[:valid].all()


def test_structured_agents_within_radius_sorted_by_distance(history, structured) -> None:
    world, obs = history[-1], structured
    current = obs.agents[obs.agent_mask, -1]
    assert (current[:, 8] == 1.0).all()  # present now
    distance = np.hypot(current[:, 0], current[:, 1])
    assert (distance <= 60.0 + 1e-3).all()
    assert (np.diff(distance) >= -1e-4).all()
    near = np.linalg.norm(world.agents.xy - world.ego.xy, axis=-1) <= 60.0
    assert obs.agent_mask.sum() == min(32, near.sum())


def test_structured_agent_in_ego_frame(history, structured) -> None:
    world, obs = history[-1], structured
    local = local_agents(world)
    same_lane_ahead = (local[:, 0] > 0) & (np.abs(local[:, 1]) < 2.0) & (local[:, 0] < 60.0)
    assert same_lane_ahead.any(), "seed 0 should have a car ahead of the ego in its lane"
    index = np.nonzero(same_lane_ahead)[0][np.argmin(local[same_lane_ahead, 0])]
    slot = np.nonzero(obs.agent_ids == world.agents.ids[index])[0]
    assert len(slot) == 1
    features = obs.agents[slot[0], -1]
    assert features[0] > 0 and abs(features[1]) < 2.0
    np.testing.assert_allclose(features[:2], local[index], atol=1e-3)
    dh = world.agents.heading[index] - world.ego.heading
    np.testing.assert_allclose(features[2:4], [np.cos(dh), np.sin(dh)], atol=1e-5)
    np.testing.assert_allclose(features[6:8], [world.agents.length[index], world.agents.width[index]], atol=1e-5)
    # Velocity in the ego frame: the ego heads along +x here, so it is the world velocity rotated by -heading.
    c, s = np.cos(world.ego.heading), np.sin(world.ego.heading)
    vx, vy = world.agents.velocity[index]
    np.testing.assert_allclose(features[4:6], [c * vx + s * vy, -s * vx + c * vy], atol=1e-4)


def test_structured_history_frames(history, structured) -> None:
    observer = StructuredObserver()
    frames = observer.history_frames(history, 10.0)
    assert len(frames) == 4
    # 6 Worlds at 10 Hz with a 0.5 s stride: indices -10, -5, 0, 5 -> the first two predate the episode.
    assert frames[0] is None and frames[1] is None
    assert frames[2] is history[0] and frames[3] is history[-1]
    obs = structured
    assert (obs.agents[:, :2] == 0).all()
    assert (obs.agents[obs.agent_mask, 2, 8] == 1.0).all()  # the cars near the ego now were there at reset
    assert (obs.agents[obs.agent_mask, 3, 8] == 1.0).all()


def test_structured_history_frames_long_episode() -> None:
    observer = StructuredObserver()
    worlds = list(range(40))  # history_frames only indexes the sequence
    assert observer.history_frames(worlds, 10.0) == [24, 29, 34, 39]
    assert observer.history_frames(worlds[:1], 10.0) == [None, None, None, 0]


def test_structured_lanes_in_ego_frame(history, structured) -> None:
    world, obs = history[-1], structured
    valid = obs.lanes[obs.lane_mask]
    # Points are within the radius (chunks are picked by their nearest point; allow a chunk length on top).
    assert (np.hypot(valid[:, 0], valid[:, 1]) <= 60.0 + 40.0).all()
    # Straight lanes along the ego's heading: direction cos ~ 1, sin ~ 0; width 4 m.
    np.testing.assert_allclose(valid[:, 2], 1.0, atol=1e-5)
    np.testing.assert_allclose(valid[:, 3], 0.0, atol=1e-5)
    np.testing.assert_allclose(valid[:, 4], 4.0)
    # The ego drives on its route lane: a chunk through the ego's position is on route.
    on_ego_lane = (np.abs(obs.lanes[..., 1]) < 0.5) & obs.lane_mask
    assert (obs.lanes[..., 6][on_ego_lane] == 1.0).all()
    assert on_ego_lane.any()
    assert world.route.lanes  # route lanes exist


def test_structured_status(history, structured) -> None:
    ego = history[-1].ego
    np.testing.assert_allclose(structured.status[STATUS_SPEED], ego.speed, rtol=1e-6)
    assert structured.command == int(history[-1].route.command)


def test_structured_deterministic(structured) -> None:
    again = StructuredObserver()(rollout(), 10.0)
    for name in ("agents", "agent_mask", "agent_ids", "lanes", "lane_mask", "lane_types", "status"):
        np.testing.assert_array_equal(getattr(again, name), getattr(structured, name), err_msg=name)
    assert again.command == structured.command
    other_seed = StructuredObserver()(rollout(seed=1), 10.0)
    assert not np.array_equal(other_seed.agents, structured.agents)


# -- BEV -----------------------------------------------------------------------------------------------


def test_bev_shape_and_dtype(bev) -> None:
    assert bev.shape == (len(CHANNELS), 128, 128) == (11, 128, 128)
    assert bev.dtype == np.uint8
    binary = [i for i, name in enumerate(CHANNELS) if name not in GREY_CHANNELS]
    assert set(np.unique(bev[binary])) <= {0, 255}


def test_bev_speed_limit_and_lane_direction_of_the_ego_lane(history, bev) -> None:
    """The two grey channels carry what the teacher reads from its lanes and a 0/255 raster cannot show: the
    lane's speed limit, and its travel direction relative to the ego (128: the ego's own direction)."""
    world = history[-1]
    limits = set(np.round(world.lanes.speed_limits / SPEED_LIMIT_SCALE * 255).astype(int))
    under_ego = bev[CHANNELS.index("speed_limit"), 62:67, 63:66]
    assert set(np.unique(under_ego)) <= limits and under_ego.all()
    direction = bev[CHANNELS.index("lane_direction")]
    assert abs(int(direction[64, 64]) - int(heading_code(0.0))) <= 2  # the ego drives along its lane
    assert (direction[bev[CHANNELS.index("drivable")] == 0] == 0).all()  # off the road: no lane


def test_heading_code_round_trip_and_landmarks() -> None:
    assert heading_code(0.0) == 128
    assert heading_code(np.pi / 2) in (191, 192) and heading_code(-np.pi / 2) in (64, 65)  # left grows
    assert heading_code(np.pi) in (1, 255) and heading_code(-np.pi) in (1, 255)
    angles = np.linspace(-3.1, 3.1, 50)
    decoded = (heading_code(angles).astype(float) - 1) / 254 * 2 * np.pi - np.pi
    assert np.abs(decoded - angles).max() < 2 * np.pi / 254


def test_student_raster_sees_55_m_ahead_and_a_car_two_pixels_wide(history) -> None:
    config = BevConfig(96, 0.75, 0.27)
    assert config.metres_ahead >= 55.0 and config.metres_behind >= 15.0
    assert 2.0 / config.resolution >= 2.0
    renderer = BevRenderer(config)
    bev = renderer(history, 10.0)
    assert bev.shape == (len(CHANNELS), 96, 96)
    u, v = np.round(renderer.to_pixels(np.zeros(2))).astype(int)
    assert bev[CHANNELS.index("ego_history"), v, u] == 255 and v == 74
    local = local_agents(history[-1])
    far = (local[:, 0] > 33.0) & (local[:, 0] < 54.0) & (np.abs(local[:, 1]) < 30.0)
    assert far.any(), "seed 0 should have a car 33-54 m ahead: beyond the default raster, inside this one"
    for point in local[far]:
        pu, pv = np.round(renderer.to_pixels(point)).astype(int)
        assert bev[CHANNELS.index("agents_t0"), pv, pu] == 255


def test_bev_drivable_around_ego(bev) -> None:
    drivable = bev[CHANNELS.index("drivable")]
    assert drivable.any()
    assert drivable[60:68, 60:68].all()  # the ego stands on the road


def test_bev_ego_history_at_centre(history, bev) -> None:
    renderer = BevRenderer()
    channel = bev[CHANNELS.index("ego_history")]
    assert channel[64, 64] == 255
    # The current ego box (5 m x 2 m at 0.5 m/px) spans ~10 rows and ~4 columns around the centre.
    assert channel[60:69, 63:66].all()
    centre = renderer.to_pixels(np.zeros(2))
    np.testing.assert_allclose(centre, [64.0, 64.0])
    # The ego 0.5 s ago (12.5 m back at 25 m/s) is drawn below the centre: the ego looks up.
    back = renderer.to_pixels(to_local(history[0].ego.xy, history[-1].ego.xy, history[-1].ego.heading))
    u, v = np.round(back).astype(int)
    assert v > 64 and channel[v, u] == 255
    assert not channel[:58].any()  # nothing of the ego ahead of its front bumper


def test_bev_agent_ahead_in_upper_half(history, bev) -> None:
    renderer = BevRenderer()
    world = history[-1]
    local = local_agents(world)
    visible_ahead = (local[:, 0] > 3.0) & (local[:, 0] < 30.0) & (np.abs(local[:, 1]) < 30.0)
    assert visible_ahead.any(), "seed 0 should have a car within 30 m ahead"
    channel = bev[CHANNELS.index("agents_t0")]
    for point in local[visible_ahead]:
        u, v = np.round(renderer.to_pixels(point)).astype(int)
        assert v < 64
        assert channel[v, u] == 255


def test_bev_left_is_smaller_column(history, bev) -> None:
    renderer = BevRenderer()
    u_left, _ = renderer.to_pixels(np.array([0.0, 10.0]))
    u_right, _ = renderer.to_pixels(np.array([0.0, -10.0]))
    assert u_left < 64 < u_right
    _, v_ahead = renderer.to_pixels(np.array([10.0, 0.0]))
    assert v_ahead < 64
    # The ego is in the leftmost lane (the highest y): the road extends only 2 m to its left (+y)
    # and 14 m to its right, so drivable pixels sit mostly at larger column indices.
    world = history[-1]
    centres_y = [line[:, 1].mean() for line in world.lanes.centerlines]
    assert world.ego.y == pytest.approx(max(centres_y))
    drivable = bev[CHANNELS.index("drivable")]
    columns = np.nonzero(drivable.any(axis=0))[0]
    assert columns.min() >= 64 - 2.0 / 0.5 - 1
    assert columns.max() >= 64 + 14.0 / 0.5 - 1


def test_bev_history_channels(history, bev) -> None:
    # 6 Worlds with a 5-step stride: frames t0 (now) and t-1 (reset) exist, t-2 and t-3 do not.
    assert bev[CHANNELS.index("agents_t0")].any()
    assert bev[CHANNELS.index("agents_t-1")].any()
    assert not bev[CHANNELS.index("agents_t-2")].any()
    assert not bev[CHANNELS.index("agents_t-3")].any()
    assert not bev[CHANNELS.index("stop_signals")].any()  # the highway has no signals


@pytest.fixture(scope="module")
def at_stop_line() -> World:
    """The ego of sumo-intersection 27 m before its signalled stop line (it departs 102 m before it at 10 m/s)."""
    backend = make_backend(load_scenario("sumo-intersection"))
    try:
        world = backend.reset(0)
        for _ in range(75):
            world = backend.step(Control(0.0, 0.0))
    finally:
        backend.close()
    return world


@pytest.mark.parametrize(("signal", "stops"), [(Signal.GREEN, False), (Signal.YELLOW, True), (Signal.RED, True)])
def test_learners_see_every_light_the_expert_stops_for(at_stop_line: World, signal: Signal, stops: bool) -> None:
    # The expert stops for red and yellow; a learner shown only red would see it brake at yellow for no reason.
    signalled = at_stop_line.signals != Signal.NONE
    lit = dataclasses.replace(at_stop_line, signals=np.where(signalled, signal, Signal.NONE).astype(np.int8))
    lanes = StructuredObserver()([lit], 10.0).lanes
    assert lanes[..., 7].any() == stops
    assert ((lanes[..., 7] == 0) | (lanes[..., 7] == 1)).all()
    assert BevRenderer()([lit], 10.0)[CHANNELS.index("stop_signals")].any() == stops


def test_bev_deterministic(bev) -> None:
    np.testing.assert_array_equal(BevRenderer()(rollout(), 10.0), bev)


def test_observers_redraw_the_route_when_only_the_route_changes(history) -> None:
    """A SUMO backend keeps one LaneMap for every episode while the route changes per seed: the observers'
    per-map caches must follow the route as well as the lanes."""
    structured_observer, renderer = StructuredObserver(), BevRenderer()
    world = history[-1]
    route_feature = structured_observer(history).lanes[..., -2]  # 1 on the route's lanes
    route_pixels = renderer(history)[CHANNELS.index("route")]
    other = [lane for lane in range(len(world.lanes)) if lane not in world.route.lanes][:1]
    rerouted = dataclasses.replace(
        world, route=type(world.route).from_lanes(world.lanes, tuple(other), world.route.command)
    )
    again = [*history[:-1], rerouted]
    assert not np.array_equal(structured_observer(again).lanes[..., -2], route_feature)
    assert not np.array_equal(renderer(again)[CHANNELS.index("route")], route_pixels)
