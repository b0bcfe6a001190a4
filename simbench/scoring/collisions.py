"""Collision detection and nuPlan-style at-fault classification, and the lane context they need."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from simbench.geometry import box_corners, boxes_overlap, segment_intersects_box, wrap_angle
from simbench.trace import EGO_BOX, EgoField
from simbench.world import AgentKind, LaneMap, LaneType

STOPPED_SPEED = 0.05  # m/s: below this a vehicle counts as stopped
REAR_ANGLE = np.deg2rad(150.0)  # the other is behind the ego beyond this bearing


class CollisionType(str, Enum):
    STOPPED_EGO = "stopped_ego"
    STOPPED_TRACK = "stopped_track"
    REAR = "rear"
    FRONT = "front"
    LATERAL = "lateral"


@dataclass(frozen=True)
class Collision:
    step: int
    agent_id: int
    kind: CollisionType
    at_fault: bool
    static_object: bool


def lane_context(lanes: LaneMap, corners: np.ndarray, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per step: (ego spans several lanes, ego box off the drivable area, ego centre in a junction).

    Spanning: the box is on the road but no single lane - with the lanes directly continuing
    it - holds all four corners, i.e. the ego straddles a lane boundary.
    """
    corners = np.asarray(corners).reshape(-1, 4, 2)
    centres = np.asarray(centres).reshape(-1, 2)
    n_steps = len(centres)
    corner_member = lanes.lane_membership(corners.reshape(-1, 2)).reshape(n_steps, 4, len(lanes))
    centre_member = lanes.lane_membership(centres)
    adjacency = np.eye(len(lanes), dtype=np.int32)
    for lane in range(len(lanes)):
        adjacency[lane, list(lanes.connected(lane))] = 1
    in_lane_group = (corner_member.astype(np.int32) @ adjacency) > 0  # [T, 4, L]: corner on L or its neighbours
    corner_on_road = corner_member.any(axis=-1)
    grouped = in_lane_group | ~corner_on_road[..., None]  # off-road corners are DAC's business
    multiple_lanes = corner_on_road.any(axis=-1) & ~grouped.all(axis=1).any(axis=-1)
    off_road = ~corner_on_road.all(axis=-1)
    in_junction = (centre_member & (lanes.types == LaneType.JUNCTION)[None]).any(axis=-1)
    return multiple_lanes, off_road, in_junction


def bearing_from_ego(ego_xy: np.ndarray, ego_heading: float, other_xy: np.ndarray) -> np.ndarray:
    """Absolute angle between the ego's heading and the direction to each other agent."""
    delta = np.asarray(other_xy) - ego_xy
    return np.abs(wrap_angle(np.arctan2(delta[..., 1], delta[..., 0]) - ego_heading))


def classify_collisions(
    step: int,
    ego: np.ndarray,
    agent_ids: np.ndarray,
    agent_xy: np.ndarray,
    agent_heading: np.ndarray,
    agent_speed: np.ndarray,
    agent_length: np.ndarray,
    agent_width: np.ndarray,
    agent_kind: np.ndarray,
    lanes: LaneMap,
) -> list[Collision]:
    """Collisions of the ego (row of EGO_FIELDS) with agents at one step, classified in DESIGN order:
    stopped ego, stopped track, rear, front, lateral."""
    x, y, heading, length, width = (ego[column] for column in EGO_BOX)
    speed = ego[EgoField.SPEED]
    ego_corners = box_corners(x, y, heading, length, width)
    valid = agent_ids >= 0
    corners = box_corners(agent_xy[:, 0], agent_xy[:, 1], agent_heading, agent_length, agent_width)
    hits = np.nonzero(valid & boxes_overlap(ego_corners[None], corners))[0]
    if not len(hits):
        return []
    multiple_lanes, off_road, _ = lane_context(lanes, ego_corners[None], np.array([[x, y]]))
    lateral_at_fault = bool(multiple_lanes[0] or off_road[0])
    bearings = bearing_from_ego(np.array([x, y]), heading, agent_xy[hits])
    front_hit = segment_intersects_box(ego_corners[0], ego_corners[1], corners[hits])
    collisions = []
    for index, bearing, front in zip(hits, bearings, front_hit):
        static = agent_kind[index] == AgentKind.STATIC
        if speed <= STOPPED_SPEED:
            kind, fault = CollisionType.STOPPED_EGO, False
        elif static or agent_speed[index] <= STOPPED_SPEED:
            kind, fault = CollisionType.STOPPED_TRACK, True
        elif bearing > REAR_ANGLE:
            kind, fault = CollisionType.REAR, False
        elif front:
            kind, fault = CollisionType.FRONT, True
        else:
            kind, fault = CollisionType.LATERAL, lateral_at_fault
        collisions.append(Collision(step, int(agent_ids[index]), kind, fault, bool(static)))
    return collisions
