"""Where the other agents may go near a junction: one prediction along each lane sequence they can take.

PDM-Closed predicts the other agents at constant velocity, which cannot see a turn: on intersection-dense
seed 1005 a car driving straight at the junction turned into the ego's path, and the expert, predicting it
straight on, accelerated into the junction 0.5 s before the two met. An agent whose lanes ahead enter a
junction is therefore predicted along every lane sequence it may take there instead, at its current
speed, and a proposal must stay clear of all of them (on a roundabout's ring this also replaces the
tangent that constant velocity draws off the ring). Away from junctions nothing changes, so motorway and
merge plans are those of constant velocity alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simbench.geometry import PolylineProjector, wrap_angle
from simbench.world import LaneMap, LaneType, World

MAX_BRANCHES = 4  # lane sequences per agent (a crossing offers three: left, straight, right)
MIN_SPEED = 0.5  # m/s: a car standing still is predicted where it stands
ALIGNED = np.pi / 4  # rad: an agent drives along a lane it is this well aligned with


@dataclass(frozen=True)
class Hypotheses:
    """Predicted boxes of some agents along lanes: row h belongs to agent ``owner[h]`` (an index into the
    agents the caller passed), at poses ``xy[h, t]``, ``heading[h, t]``."""

    owner: np.ndarray  # [H] int
    xy: np.ndarray  # [H, T, 2]
    heading: np.ndarray  # [H, T]


class _ChainCache:
    """Per lane map (the map does not change): whether it has junctions, and the projectors of lane sequences."""

    def __init__(self, lanes: LaneMap) -> None:
        self.lanes = lanes
        self.has_junctions = bool((lanes.types == LaneType.JUNCTION).any())
        self.projectors: dict[tuple[int, ...], PolylineProjector] = {}

    def projector(self, chain: tuple[int, ...]) -> PolylineProjector:
        known = self.projectors.get(chain)
        if known is None:
            raw = np.concatenate([self.lanes.centerlines[i] for i in chain])
            keep = np.concatenate([[True], np.linalg.norm(np.diff(raw, axis=0), axis=-1) > 1e-3])
            known = self.projectors[chain] = PolylineProjector(raw[keep])
        return known


_CACHE: _ChainCache | None = None


def _cache(lanes: LaneMap) -> _ChainCache:
    global _CACHE
    if _CACHE is None or _CACHE.lanes is not lanes:
        _CACHE = _ChainCache(lanes)
    return _CACHE


def _lane_sequences(lanes: LaneMap, lane: int, reach: float) -> list[tuple[int, ...]]:
    """Every lane sequence from `lane` that covers `reach` metres past its start (or ends), depth first,
    at most MAX_BRANCHES of them."""
    sequences: list[tuple[int, ...]] = []
    stack: list[tuple[tuple[int, ...], float]] = [((lane,), reach - _length(lanes, lane))]
    while stack and len(sequences) < MAX_BRANCHES:
        chain, left = stack.pop()
        successors = [s for s in lanes.successors[chain[-1]] if s not in chain]
        if left <= 0.0 or not successors:
            sequences.append(chain)
            continue
        stack.extend((chain + (s,), left - _length(lanes, s)) for s in reversed(successors))
    return sequences


def _length(lanes: LaneMap, lane: int) -> float:
    return float(lanes.projector(lane).arclength[-1])


def junction_hypotheses(world: World, agent_rows: np.ndarray, times: np.ndarray) -> Hypotheses:
    """Lane-following predictions at `times` (s) of the agents `agent_rows` (indices into world.agents)
    whose lanes ahead, within 1 s more than their travel in `times[-1]`, enter a junction."""
    lanes, agents = world.lanes, world.agents
    cache = _cache(lanes)
    owners, xys, headings = [], [], []
    if not cache.has_junctions:  # a motorway: nothing to forecast
        agent_rows = agent_rows[:0]
    membership = lanes.lane_membership(agents.xy[agent_rows])
    for row, (index, member) in enumerate(zip(agent_rows.tolist(), membership)):
        speed = float(agents.speed[index])
        if speed < MIN_SPEED:
            continue
        lane, station = _aligned_lane(lanes, np.flatnonzero(member), agents.xy[index], float(agents.heading[index]))
        if lane is None:
            continue
        reach = station + speed * (float(times[-1]) + 1.0)
        sequences = _lane_sequences(lanes, lane, reach)
        if not any((lanes.types[list(chain)] == LaneType.JUNCTION).any() for chain in sequences):
            continue
        first = len(xys)
        for chain in sequences:
            projector = cache.projector(chain)
            xy, heading = projector.interpolate(station + speed * times)
            if any(np.array_equal(xy, a) and np.array_equal(heading, b) for a, b in zip(xys[first:], headings[first:])):
                continue  # the sequences part only beyond its reach (two ring lanes to one exit...)
            owners.append(row)
            xys.append(xy)
            headings.append(heading)
    if not owners:
        return Hypotheses(np.zeros(0, dtype=int), np.zeros((0, len(times), 2)), np.zeros((0, len(times))))
    return Hypotheses(np.array(owners), np.stack(xys), np.stack(headings))


def _aligned_lane(lanes: LaneMap, candidates: np.ndarray, xy: np.ndarray, heading: float) -> tuple[int | None, float]:
    """The lane under the agent best aligned with its heading, and the agent's station on it."""
    best, best_cost, best_station = None, np.inf, 0.0
    for lane in candidates.tolist():
        projector = lanes.projector(lane)
        station, lateral = projector.project_point(float(xy[0]), float(xy[1]))
        misalignment = abs(float(wrap_angle(projector.heading_at(station) - heading)))
        cost = abs(lateral) + 10.0 * misalignment
        if misalignment < ALIGNED and cost < best_cost:
            best, best_cost, best_station = lane, cost, station
    return best, best_station
