"""Errors raised by :mod:`missionseq.frames`."""
from __future__ import annotations

from missionseq.lang.diagnostics import MissionseqError

__all__ = ["FrameError", "ElementsError"]


class FrameError(MissionseqError, ValueError):
    """A coordinate system, point or transformation cannot be built or evaluated."""


class ElementsError(FrameError):
    """A state cannot be converted to/from orbital elements (parabolic, singular conic, ...)."""
