"""Exceptions raised on bad input.

Every message is one line that names the file and the field or loop at
fault; the command line prints it and exits with status 2.
"""
from __future__ import annotations

__all__ = ["PinlocalError", "ModelError", "NotClosedError", "UnsupportedError"]


class PinlocalError(Exception):
    """Base class of every error pinlocal reports to a user."""


class ModelError(PinlocalError, ValueError):
    """A model file or model object is malformed (names file and field)."""


class NotClosedError(PinlocalError, ValueError):
    """The loops do not close at the configuration of interest."""


class UnsupportedError(PinlocalError, NotImplementedError):
    """The request is well formed but outside what pinlocal decides (with the reason)."""
