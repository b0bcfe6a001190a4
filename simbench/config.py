"""The project's one YAML reader (scenarios, training recipes): errors name the file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from simbench.errors import UserError


def load_yaml(path: str | Path) -> Any:
    """The parsed YAML file, or a UserError naming it (missing, unreadable, not YAML)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise UserError(f"{path}: cannot read the file: {error.strerror or error}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise UserError(f"{path}: not valid YAML: {error}") from None
