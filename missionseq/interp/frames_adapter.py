"""The interpreter's view of frames: states between the internal frame and a script's coordinate
systems, and body-relative states for body-dependent parameters.

Internal frame: Earth-centred ICRF (GMAT's EarthMJ2000Eq). The ephemeris is loaded only when a
script needs a body other than Earth.
"""
from __future__ import annotations

import numpy as np

from missionseq.interp.build import Resources
from missionseq.lang.diagnostics import RunError

EARTH_FRAME = "EarthMJ2000Eq"


class FrameService:
    """Converts states for one run. ``ephem_factory`` makes the ephemeris provider on first use."""

    def __init__(self, res: Resources, constants: dict[str, dict[str, float]], ephem_factory) -> None:
        self.res = res
        self.constants = constants
        self._ephem_factory = ephem_factory
        self._ephem = None

    @property
    def ephem(self):
        if self._ephem is None:
            self._ephem = self._ephem_factory()
        return self._ephem

    # ---------------------------------------------------------------- coordinate systems
    def _cs(self, cs: str) -> tuple[str, str]:
        """(origin, axes) of a coordinate system name."""
        builtin = {"EarthMJ2000Eq": ("Earth", "MJ2000Eq"), "EarthICRF": ("Earth", "MJ2000Eq"),
                   "EarthMJ2000Ec": ("Earth", "MJ2000Ec"), "EarthFixed": ("Earth", "BodyFixed")}
        if cs in builtin:
            return builtin[cs]
        v = self.res.values.get(cs, {})
        return str(v.get("Origin", "Earth")), str(v.get("Axes", "MJ2000Eq"))

    def origin_mu(self, cs: str) -> float:
        origin, _ = self._cs(cs)
        if origin not in self.constants:
            raise ValueError(f"coordinate system {cs} has origin {origin}, which has no gravitational parameter")
        return self.constants[origin]["mu"]

    def _origin_state(self, origin: str, t: np.ndarray) -> np.ndarray:
        """State (k,6) of a body relative to Earth, ICRF axes."""
        if origin == "Earth":
            return np.zeros((np.size(t), 6))
        r, v = self.ephem.posvel(origin, "Earth", np.atleast_1d(t))
        return np.hstack([np.atleast_2d(r), np.atleast_2d(v)])

    def from_internal(self, rv: np.ndarray, t, cs: str) -> np.ndarray:
        """Internal (k,6) or (6,) -> coordinate system ``cs``."""
        origin, axes = self._cs(cs)
        rv2 = np.atleast_2d(rv)
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if axes in ("MJ2000Eq", "ICRF"):
            out = rv2 - self._origin_state(origin, t) if origin != "Earth" else rv2.copy()
        else:
            raise RunError("R101", f"coordinate system '{cs}' with {axes} axes is not available yet")
        return out[0] if np.ndim(rv) == 1 else out

    def to_internal(self, rv: np.ndarray, t, cs: str) -> np.ndarray:
        """Coordinate system ``cs`` -> internal."""
        origin, axes = self._cs(cs)
        rv2 = np.atleast_2d(rv)
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if axes in ("MJ2000Eq", "ICRF"):
            out = rv2 + self._origin_state(origin, t) if origin != "Earth" else rv2.copy()
        else:
            raise RunError("R101", f"coordinate system '{cs}' with {axes} axes is not available yet")
        return out[0] if np.ndim(rv) == 1 else out

    def relative_to_body(self, rv: np.ndarray, t, body: str) -> np.ndarray:
        """Internal states -> body-centred ICRF states (what body-dependent parameters use)."""
        rv2 = np.atleast_2d(rv)
        if body == "Earth":
            return rv2
        return rv2 - self._origin_state(body, np.atleast_1d(t))
