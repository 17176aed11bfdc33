"""Errors raised by ephemeris providers."""
from __future__ import annotations

from missionseq.lang.diagnostics import MissionseqError

__all__ = ["EphemerisError", "EphemerisRangeError", "UnknownBodyError"]


class EphemerisError(MissionseqError):
    """Base class of the ephemeris layer's errors."""


class EphemerisRangeError(EphemerisError, ValueError):
    """An epoch outside the ephemeris' span (never extrapolated); the message names the epoch."""


class UnknownBodyError(EphemerisError, KeyError):
    """A body or centre name the provider does not know; the message lists the known ones."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""
