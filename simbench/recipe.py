"""Strict validation of training recipes (YAML) into pydantic models.

A recipe with a typo'd key, a wrong type or an out-of-range value must stop with the file and the field, not
train silently with a default. Validation runs in pydantic's strict JSON mode: no coercion ("10" is not 10,
`true` is not 1), while YAML lists still fill tuples and mappings fill nested sections.

A recipe may start from another with ``extends: other.yaml`` (relative to its own folder) and give only what
differs: a second training seed or an ablation is a few lines, never a copy that can drift from its base.
"""

from __future__ import annotations

import dataclasses
import json
import typing
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from simbench.config import load_yaml
from simbench.errors import UserError

M = TypeVar("M", bound=BaseModel)


class Recipe(BaseModel):
    """Base of a config file's model: unknown keys and non-finite numbers are errors."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


def load_config(model: type[M], path: str | Path) -> M:
    """The YAML file at path validated as model; a UserError names the file and every bad field."""
    return validate_config(model, read_recipe(path), str(path))


def read_recipe(path: str | Path, _seen: tuple[Path, ...] = ()) -> Any:
    """The parsed recipe with its ``extends:`` chain resolved: the file's mappings merged key by key over its
    base's (nested sections too); any other value, lists included, replaces the base's."""
    path = Path(path)
    data = load_yaml(path)
    if not isinstance(data, dict) or "extends" not in data:
        return data
    base_name = data.pop("extends")
    if not isinstance(base_name, str):
        raise UserError(f"{path}: field 'extends': expected the file name of a base recipe, got {base_name!r}")
    base_path = (path.parent / base_name).resolve()
    if base_path in _seen or base_path == path.resolve():
        raise UserError(f"{path}: field 'extends': {base_name} extends itself (a cycle)")
    if not base_path.exists():
        raise UserError(f"{path}: field 'extends': no such file {base_path}")
    base = read_recipe(base_path, (*_seen, path.resolve()))
    if not isinstance(base, dict):
        raise UserError(f"{base_path}: expected a mapping of fields (extended by {path})")
    return merge_sections(base, data)


def merge_sections(base: dict, override: dict) -> dict:
    """override's mappings merged key by key over base's (nested sections too); any other value replaces base's."""
    merged = dict(base)
    for key, value in override.items():
        merged[key] = (
            merge_sections(base[key], value) if isinstance(value, dict) and isinstance(base.get(key), dict) else value
        )
    return merged


def validate_config(model: type[M], data: Any, source: str) -> M:
    """Parsed YAML data (from source, the file named in errors) validated as model."""
    if not isinstance(data, dict):
        raise UserError(f"{source}: expected a mapping of fields, got {type(data).__name__}")
    try:
        return model.model_validate_json(json.dumps(data, default=str), strict=True)
    except ValidationError as error:
        problems = [_describe(model, issue) for issue in error.errors(include_url=False)]
        raise UserError(f"{source}: " + "; ".join(problems)) from None


def _describe(model: type, issue: dict[str, Any]) -> str:
    location = issue["loc"]
    field = ".".join(str(part) for part in location) or "<top level>"
    message = issue["msg"].removeprefix("Value error, ")
    if issue["type"] in ("extra_forbidden", "unexpected_keyword_argument"):
        valid = _fields(model, [p for p in location[:-1] if isinstance(p, str)])
        message = "unknown key" + (f"; valid keys here: {', '.join(valid)}" if valid else "")
    elif issue["type"] == "missing":
        message = "missing (required)"
    elif "input" in issue and not isinstance(issue["input"], dict):
        message += f", got {issue['input']!r}"
    return f"field '{field}': {message}"


def _fields(model: Any, path: list[str]) -> list[str]:
    """The valid keys of the section at path (a pydantic model or dataclass), [] where it cannot tell."""
    for name in path:
        hints = typing.get_type_hints(model) if isinstance(model, type) else {}
        model = hints.get(name)
    if isinstance(model, type) and issubclass(model, BaseModel):
        return sorted(model.model_fields)
    if dataclasses.is_dataclass(model):
        return sorted(f.name for f in dataclasses.fields(model))
    return []
