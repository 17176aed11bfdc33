"""GMAT's default physical constants of the solar-system bodies used by the frames package.

Values are GMAT's defaults, copied from ``src/gmatutil/util/GmatDefaults.hpp`` (nasa/GMAT,
R2022a line): gravitational parameters (``PLANET_MU``, ``MOON_MU``, ``STAR_MU``), equatorial
radii and flattening. Mars..Pluto are the planets as GMAT defines them (GMAT reads the planet
barycentre from DE files for them). These are the values that decide, e.g., where GMAT puts a
``Barycenter`` (mass-weighted by GM) or a ``LibrationPoint`` (CR3BP mass ratio).

Note for the lead: propagation's ``ForceModelSpec`` constants should use the same table (one copy).
"""
from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

__all__ = ["BodyConstants", "GMAT_BODIES", "body_constants"]


@dataclass(frozen=True)
class BodyConstants:
    """Constants of one celestial body.

    Attributes
    ----------
    name : str
        GMAT spelling (``Earth``, ``Luna``, ...).
    mu : float
        Gravitational parameter, km^3/s^2.
    radius : float
        Equatorial radius, km.
    flattening : float
        Ellipsoid flattening (dimensionless), used by ``Altitude`` / ``Latitude``.
    """

    name: str
    mu: float
    radius: float
    flattening: float


_TABLE = {
    "Sun": BodyConstants("Sun", 132712440017.99, 695990.0, 0.0),
    "Mercury": BodyConstants("Mercury", 22032.080486418, 2439.7, 0.0),
    "Venus": BodyConstants("Venus", 324858.59882646, 6051.9, 0.0),
    "Earth": BodyConstants("Earth", 398600.4415, 6378.1363, 0.0033527),
    "Luna": BodyConstants("Luna", 4902.8005821478, 1738.2, 0.0),
    "Mars": BodyConstants("Mars", 42828.314258067, 3397.0, 0.0064763),
    "Jupiter": BodyConstants("Jupiter", 126712767.8578, 71492.0, 0.06487439),
    "Saturn": BodyConstants("Saturn", 37940626.061137, 60268.0, 0.09796243),
    "Uranus": BodyConstants("Uranus", 5794549.0070719, 25559.0, 0.02292734),
    "Neptune": BodyConstants("Neptune", 6836534.0638793, 25269.0, 0.01856029),
    "Pluto": BodyConstants("Pluto", 981.600887707, 1162.0, 0.0),
}

#: Read-only mapping of GMAT's default body constants, keyed by GMAT body name.
GMAT_BODIES: Mapping[str, BodyConstants] = MappingProxyType(_TABLE)


def body_constants(name: str) -> BodyConstants:
    """Return GMAT's default constants of ``name``.

    Raises
    ------
    KeyError
        If the body is not one of GMAT's default bodies.
    """
    try:
        return GMAT_BODIES[name]
    except KeyError:
        raise KeyError(f"unknown celestial body {name!r}; known: {', '.join(GMAT_BODIES)}") from None
