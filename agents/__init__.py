"""Policies wrapped as simbench agents: baselines, rule-based experts and learned planners."""
