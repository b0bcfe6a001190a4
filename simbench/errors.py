"""User-facing errors: the CLI prints their message and exits with code 2, without a traceback."""

import math
import os
from pathlib import Path


def is_number(value: object) -> bool:
    """A finite int or float from a config file, and not a bool (`true` would otherwise count as 1)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


class UserError(Exception):
    """A mistake in what the user asked for (a name, a file, a value), with how to fix it."""


def make_folder(path: Path, purpose: str) -> Path:
    """Create the folder path (and its parents) for purpose (say, "--out"), or raise a UserError that names
    what is in the way: a file, or a link to a place that does not exist (a checkout's `data` link to
    another machine's disk, say)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        broken = next((p for p in (path, *path.parents) if p.is_symlink() and not p.exists()), None)
        reason = f"{broken} is a link to {os.readlink(broken)}, which does not exist" if broken else error.strerror
        raise UserError(f"{purpose}: cannot create the folder {path}: {reason}") from None
    return path
