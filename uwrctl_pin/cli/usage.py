"""The CLI's usage error, raised by option parsing and by the option resolvers."""

from __future__ import annotations

__all__ = ["UsageError"]


class UsageError(Exception):
    """A command-line usage error; ``uwrctl`` prints it as one ``uwrctl: error:`` line."""
