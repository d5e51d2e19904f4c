"""Errors that reach users.

Every error a user can cause derives from :class:`TslpError`; the CLI prints its message as one
line and exits with status 2, so the message itself must say what was wrong and what to do.
"""

from __future__ import annotations


class TslpError(Exception):
    """A problem with the user's input or environment, explained in one line."""


class InputError(TslpError, ValueError):
    """A value, file or option given by the user is invalid."""


class PluginError(TslpError):
    """A plugin could not be loaded, registered or looked up."""
