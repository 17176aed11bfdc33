"""missionseq: a GMAT-style scripted mission-sequence engine.

The public entry point is :func:`load`, which parses and checks a script and
returns a :class:`~missionseq.api.Mission` whose ``run`` method executes it.
"""
from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__", "load"]


def load(path, **kwargs):
    """Parse and check a mission script; see :func:`missionseq.api.load`."""
    from missionseq.api import load as _load

    return _load(path, **kwargs)
