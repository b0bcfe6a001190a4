"""PDMS-style closed-loop scoring of recorded traces."""

from simbench.scoring.collisions import CollisionType, classify_collisions, lane_context
from simbench.scoring.pdms import EpisodeScore, score_trace

__all__ = ["CollisionType", "EpisodeScore", "classify_collisions", "lane_context", "score_trace"]
