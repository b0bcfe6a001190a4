"""Agent ids: each vehicle keeps one id for its lifetime and no id is reused within an episode."""

from __future__ import annotations

import gc
import itertools

import libsumo
import pytest

from simbench.backends.highway import HighwayBackend
from simbench.backends.sumo import SumoBackend
from simbench.control import Control
from simbench.scenario import load_scenario
from simbench.world import World

STEPS = 200


class IdBook:
    """What a scorer sees: which vehicle each agent id named at every step. A vehicle is told apart by a key
    of the test's own (a tag set on the object, or SUMO's name), never by an id the backend gave it."""

    def __init__(self) -> None:
        self.id_of: dict[object, int] = {}
        self.vehicle_of: dict[int, object] = {}

    def record(self, keys: list[object], world: World) -> None:
        assert len(keys) == len(world.agents)
        for key, agent_id in zip(keys, world.agents.ids.tolist()):
            assert self.id_of.setdefault(key, agent_id) == agent_id, f"vehicle {key} changed its id"
            assert self.vehicle_of.setdefault(agent_id, key) == key, f"id {agent_id} reused for another vehicle"


def _highway_keys(backend: HighwayBackend, tags: itertools.count) -> list[object]:
    """The test's tag of every vehicle and object in the World's order (a new one gets the next tag)."""
    others = [v for v in backend.road.vehicles if v is not backend.ego_vehicle] + list(backend.road.objects)
    for vehicle in others:
        if not hasattr(vehicle, "test_tag"):
            vehicle.test_tag = next(tags)
    return [vehicle.test_tag for vehicle in others]


def _clear_one_and_spawn(backend: HighwayBackend, step: int) -> None:
    """One vehicle leaves and one is spawned, as the intersection's clear-then-spawn does; the test keeps no
    reference to the vehicle it drops, so Python may give its address to the next vehicle it makes."""
    leaving = [i for i, v in enumerate(backend.road.vehicles) if v is not backend.ego_vehicle]
    if leaving:
        backend.road.vehicles.pop(leaving[step % len(leaving)])
    gc.collect()
    env = backend.env.unwrapped
    env._spawn_vehicle(spawn_probability=1.0)


def test_highway_intersection_ids_survive_clears_and_spawns() -> None:
    backend = HighwayBackend(load_scenario("intersection"))
    book, tags = IdBook(), itertools.count()
    world = backend.reset(1)
    book.record(_highway_keys(backend, tags), world)
    for step in range(STEPS):
        _clear_one_and_spawn(backend, step)
        world = backend.step(Control(0.0, 0.0))
        book.record(_highway_keys(backend, tags), world)
    backend.close()
    assert len(book.id_of) > STEPS // 2  # the test did churn the traffic


@pytest.fixture()
def sumo_cache(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path))


def test_sumo_ids_follow_vehicle_names(sumo_cache: None) -> None:
    backend = SumoBackend(load_scenario("sumo-intersection"))
    book = IdBook()
    world = backend.reset(2)
    for _ in range(STEPS):
        book.record(list(libsumo.vehicle.getAllSubscriptionResults()), world)  # the World's rows, by name
        world = backend.step(Control(0.0, 0.0))
    arrived = len(book.id_of) - len(libsumo.vehicle.getIDList())
    backend.close()
    assert arrived > 0  # vehicles left the network, others entered after them
