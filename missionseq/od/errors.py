"""Errors raised by :mod:`missionseq.od`."""
from __future__ import annotations

from missionseq.lang.diagnostics import MissionseqError

__all__ = ["ODError"]


class ODError(MissionseqError, ValueError):
    """An orbit-determination problem cannot be set up or solved (bad station, no measurements,
    tracking that does not determine the state)."""

    code = "R701"
