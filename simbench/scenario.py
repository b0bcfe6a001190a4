"""Scenario specifications: YAML files in ``scenarios/`` (or a user's own path), validated on load."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from simbench.config import load_yaml
from simbench.errors import UserError, is_number

# The top-level `scenarios` package, installed with simbench (a folder on disk: netconvert reads its files).
SCENARIO_DIR = Path(str(resources.files("scenarios")))
BACKENDS = ("highway", "sumo")
COMMANDS = ("left", "straight", "right", "random")


@dataclass(frozen=True)
class ScenarioSpec:
    """Everything that defines an episode except its seed.

    ``road`` and ``traffic`` go to the backend as given (for highway-env they
    are merged into the environment config); the rest is read by the harness.
    """

    name: str
    backend: str
    map: str  # backend-specific scene builder, e.g. "highway", "merge", a SUMO network name
    duration_s: float = 40.0
    physics_hz: float = 10.0
    replan_period_s: float = 0.5
    speed_range: tuple[float, float] = (0.0, 30.0)
    command: str = "straight"
    ego_speed: float | None = None
    road: dict[str, Any] = field(default_factory=dict)
    traffic: dict[str, Any] = field(default_factory=dict)
    description: str = ""
    source: str = ""  # file it was loaded from

    @property
    def dt(self) -> float:
        return 1.0 / self.physics_hz

    @property
    def n_steps(self) -> int:
        return int(round(self.duration_s * self.physics_hz))

    @property
    def replan_every(self) -> int:
        return max(1, int(round(self.replan_period_s * self.physics_hz)))

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["speed_range"] = list(self.speed_range)
        data.pop("source")
        return data


def _check(condition: bool, source: str, field_name: str, message: str) -> None:
    if not condition:
        raise UserError(f"{source}: field '{field_name}': {message}")


def spec_from_dict(data: Any, source: str) -> ScenarioSpec:
    """Validate a parsed YAML mapping; errors name the file and the field."""
    _check(isinstance(data, dict), source, "<top level>", "expected a mapping of fields")
    known = {f.name for f in dataclasses.fields(ScenarioSpec)} - {"source"}
    unknown = sorted(set(data) - known)
    _check(not unknown, source, ", ".join(unknown), f"unknown key(s); valid keys are: {', '.join(sorted(known))}")
    for required in ("name", "backend", "map"):
        _check(required in data, source, required, "missing (required)")
        _check(isinstance(data[required], str) and data[required], source, required, "must be a non-empty string")
    _check(data["backend"] in BACKENDS, source, "backend", f"must be one of {', '.join(BACKENDS)}")
    values = dict(data)
    for name, low, high in [("duration_s", 1.0, 3600.0), ("physics_hz", 5.0, 20.0), ("replan_period_s", 0.05, 4.0)]:
        if name in values:
            value = values[name]
            _check(is_number(value), source, name, "must be a number")
            _check(low <= value <= high, source, name, f"must be in [{low}, {high}], got {value}")
            values[name] = float(value)
    if "speed_range" in values:
        rng = values["speed_range"]
        _check(
            isinstance(rng, list) and len(rng) == 2 and all(is_number(v) for v in rng) and 0 <= rng[0] < rng[1],
            source,
            "speed_range",
            "must be [min, max] m/s with 0 <= min < max",
        )
        values["speed_range"] = (float(rng[0]), float(rng[1]))
    if "command" in values:
        _check(values["command"] in COMMANDS, source, "command", f"must be one of {', '.join(COMMANDS)}")
    if values.get("ego_speed") is not None:
        _check(
            is_number(values["ego_speed"]) and values["ego_speed"] >= 0,
            source,
            "ego_speed",
            "must be >= 0",
        )
    for name in ("road", "traffic"):
        _check(isinstance(values.get(name, {}), dict), source, name, "must be a mapping")
    return ScenarioSpec(**values, source=source)


def builtin_scenarios() -> dict[str, Path]:
    """Names of the shipped scenarios and their files."""
    return {path.stem: path for path in sorted(SCENARIO_DIR.glob("*.yaml"))}


def load_scenario(name_or_path: str) -> ScenarioSpec:
    """A shipped scenario by name, or a user's YAML file by path."""
    builtin = builtin_scenarios()
    if name_or_path in builtin:
        path = builtin[name_or_path]
    else:
        path = Path(name_or_path)
        if path.suffix not in (".yaml", ".yml") or not path.exists():
            raise UserError(
                f"unknown scenario '{name_or_path}'. Valid names: {', '.join(builtin)}; or pass a path to a .yaml file."
            )
    spec = spec_from_dict(load_yaml(path), str(path))
    if name_or_path not in builtin and spec.name in builtin:
        _refuse_a_builtin_name(spec, load_scenario(spec.name))
    return spec


def _refuse_a_builtin_name(spec: ScenarioSpec, builtin: ScenarioSpec) -> None:
    """Results, --resume and the leaderboard key episodes by scenario name: a user's file that takes a shipped
    scenario's name must be that scenario, or its episodes would be mixed with the real ones."""
    ours, theirs = spec.to_dict(), builtin.to_dict()
    differing = [key for key in ours if ours[key] != theirs.get(key)]
    if differing:
        raise UserError(
            f"{spec.source}: field 'name': '{spec.name}' is a shipped scenario's name, but this file differs from "
            f"it in {', '.join(differing)}; results are keyed by name, so give your scenario a name of its own"
        )
