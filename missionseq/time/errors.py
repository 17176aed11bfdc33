"""Errors raised by the time-scale layer."""
from __future__ import annotations

from missionseq.lang.diagnostics import MissionseqError

__all__ = ["TimeError", "TimeRangeError", "TimeFormatError"]


class TimeError(MissionseqError, ValueError):
    """Base class of the time layer's errors (also a :class:`ValueError`)."""


class TimeRangeError(TimeError):
    """An epoch lies outside the range a conversion supports (e.g. UTC before the first
    entry of the leap-second table, 1961-01-01)."""


class TimeFormatError(TimeError):
    """An epoch text or a format name cannot be understood (bad Gregorian string, unknown
    ``fmt`` such as ``'UTCJulian'``, impossible calendar date)."""
