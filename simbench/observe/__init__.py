"""Observation builders: structured scene tensors for the teacher, BEV rasters for the student."""

from simbench.observe.bev import BevConfig, BevRenderer
from simbench.observe.structured import StructuredConfig, StructuredObservation, StructuredObserver, ego_status

__all__ = ["BevConfig", "BevRenderer", "StructuredConfig", "StructuredObservation", "StructuredObserver", "ego_status"]
