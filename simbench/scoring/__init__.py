"""PDMS-style closed-loop scoring of recorded traces, and open-loop scoring of plans against a log."""

from simbench.scoring.collisions import CollisionType, classify_collisions, lane_context
from simbench.scoring.open_loop import score_open_loop
from simbench.scoring.pdms import EpisodeScore, score_trace

__all__ = ["CollisionType", "EpisodeScore", "classify_collisions", "lane_context", "score_open_loop", "score_trace"]
