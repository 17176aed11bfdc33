"""GMAT's default body constants: the engine's default mu, equatorial radius and flattening.

Source: NASA GMAT, ``src/base/util/GmatDefaults.hpp`` (namespace ``GmatSolarSystemDefaults``:
``PLANET_MU``, ``PLANET_EQUATORIAL_RADIUS``, ``PLANET_FLATTENING``, ``MOON_*``, ``STAR_*``).
Values as GMAT defines them (km^3/s^2, km); for Mars..Pluto GMAT's mu is the planet's value
used with DE barycentre positions, as GMAT does. DE421's own GMs are
:attr:`missionseq.ephem.DE421Ephemeris.gm`.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

__all__ = ["BodyConstants", "GMAT_BODY_CONSTANTS", "body_constants", "GMAT_AU_KM"]


@dataclass(frozen=True)
class BodyConstants:
    """Physical constants of one body.

    Attributes
    ----------
    name : str
        GMAT body name.
    mu : float
        Gravitational parameter [km^3/s^2].
    equatorial_radius : float
        [km].
    flattening : float
        Geometric flattening (dimensionless).
    """

    name: str
    mu: float
    equatorial_radius: float
    flattening: float

    @property
    def polar_radius(self) -> float:
        """Polar radius [km] = R (1 - f)."""
        return self.equatorial_radius * (1.0 - self.flattening)


def _table() -> dict[str, BodyConstants]:
    rows = [
        # name,     mu [km^3/s^2],    R_eq [km],  flattening
        ("Sun",     132712440017.99,  695990.0,   0.0),
        ("Mercury", 22032.080486418,  2439.7,     0.0),
        ("Venus",   324858.59882646,  6051.9,     0.0),
        ("Earth",   398600.4415,      6378.1363,  0.00335270),
        ("Luna",    4902.8005821478,  1738.2,     0.0),
        ("Mars",    42828.314258067,  3397.0,     0.00647630),
        ("Jupiter", 126712767.85780,  71492.0,    0.06487439),
        ("Saturn",  37940626.061137,  60268.0,    0.09796243),
        ("Uranus",  5794549.0070719,  25559.0,    0.02292734),
        ("Neptune", 6836534.0638793,  25269.0,    0.01856029),
        ("Pluto",   981.60088770700,  1162.0,     0.0),
    ]
    return {r[0]: BodyConstants(*r) for r in rows}


#: GMAT default constants by body name (read-only mapping).
GMAT_BODY_CONSTANTS = MappingProxyType(_table())

#: GMAT's astronomical unit [km] (``GmatPhysicalConstants::ASTRONOMICAL_UNIT``), e.g. for SRP flux scaling.
GMAT_AU_KM = 1.49597870e8


def body_constants(name: str) -> BodyConstants:
    """GMAT default constants of body ``name`` (``KeyError`` lists the known names)."""
    try:
        return GMAT_BODY_CONSTANTS[name]
    except KeyError:
        raise KeyError(f"no default constants for '{name}'; known: {', '.join(GMAT_BODY_CONSTANTS)}") from None
