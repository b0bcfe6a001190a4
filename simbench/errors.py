"""User-facing errors: the CLI prints their message and exits with code 2, without a traceback."""

import math


def is_number(value: object) -> bool:
    """A finite int or float from a config file, and not a bool (`true` would otherwise count as 1)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


class UserError(Exception):
    """A mistake in what the user asked for (a name, a file, a value), with how to fix it."""
