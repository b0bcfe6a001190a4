"""User-facing errors: the CLI prints their message and exits with code 2, without a traceback."""


class UserError(Exception):
    """A mistake in what the user asked for (a name, a file, a value), with how to fix it."""
