"""Errors the command line reports to the user without a traceback."""

from __future__ import annotations


class UserError(ValueError):
    """Bad user input (an option, a file, a key); the message names it and the allowed range."""
