"""GMAT's default body constants (GM and equatorial radius).

Source: GMAT R2020a ``src/gmatutil/util/GmatDefaults.hpp`` (``PLANET_MU``,
``PLANET_EQUATORIAL_RADIUS``, ``MOON_MU``, ``MOON_EQUATORIAL_RADIUS``, ``STAR_MU``,
``STAR_EQUATORIAL_RADIUS``). GM in km^3/s^2, radius in km. Planet entries Mars..Pluto are used
for the planet barycentres, as GMAT does with DE files.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["BodyConstants", "GMAT_BODIES", "body_constants"]


@dataclass(frozen=True)
class BodyConstants:
    """Gravitational parameter ``mu`` (km^3/s^2) and equatorial ``radius`` (km) of a body."""

    mu: float
    radius: float


GMAT_BODIES: dict[str, BodyConstants] = {
    "Sun": BodyConstants(132712440017.99, 695990.0),
    "Mercury": BodyConstants(22032.080486418, 2439.7),
    "Venus": BodyConstants(324858.59882646, 6051.9),
    "Earth": BodyConstants(398600.4415, 6378.1363),
    "Luna": BodyConstants(4902.8005821478, 1738.2),
    "Mars": BodyConstants(42828.314258067, 3397.0),
    "Jupiter": BodyConstants(126712767.85780, 71492.0),
    "Saturn": BodyConstants(37940626.061137, 60268.0),
    "Uranus": BodyConstants(5794549.0070719, 25559.0),
    "Neptune": BodyConstants(6836534.0638793, 25269.0),
    "Pluto": BodyConstants(981.60088770700, 1162.0),
}


def body_constants(name: str, overrides: dict[str, BodyConstants] | None = None) -> BodyConstants:
    """Constants of ``name`` (GMAT spelling), from ``overrides`` first, then GMAT's defaults.

    Raises
    ------
    KeyError
        For a body without known constants.
    """
    if overrides and name in overrides:
        return overrides[name]
    return GMAT_BODIES[name]
