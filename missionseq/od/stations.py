"""Ground stations: location on the Earth (geodetic or geocentric), local horizon axes, and the
inertial (Earth-centred ICRF = MJ2000Eq axes) state at any epoch.

Body-fixed axes are the frames package's Earth BodyFixed frame (IAU 2006/2000A, CIO based, no
polar motion, UT1 = UTC; see ``docs/frames.md``). A station fixed to the ground has the inertial
state ``r_i = Rᵀ r_f``, ``v_i = Ṙᵀ r_f`` where ``R`` is the ICRF -> body-fixed rotation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionseq.frames.elements import geodetic_latitude_altitude
from missionseq.frames.orientation import earth_fixed_rotation
from missionseq.od.errors import ODError

__all__ = ["GroundStation", "geodetic_to_body_fixed", "geocentric_to_body_fixed", "station_from_location",
           "STATE_TYPES", "HORIZON_REFERENCES"]

DEG = np.pi / 180.0
STATE_TYPES = ("Cartesian", "Spherical")
#: GMAT: Sphere is geocentric, Ellipsoid geodetic
HORIZON_REFERENCES = ("Sphere", "Ellipsoid")


def geodetic_to_body_fixed(lat_deg: float, lon_deg: float, height_km: float, radius: float,
                           flattening: float) -> NDArray[np.float64]:
    """Body-fixed position (km) of a point at geodetic latitude/longitude (deg) and height (km)
    above the ellipsoid of equatorial ``radius`` (km) and ``flattening``."""
    lat, lon = lat_deg * DEG, lon_deg * DEG
    e2 = flattening * (2.0 - flattening)
    n = radius / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)  # prime-vertical radius of curvature
    return np.array([(n + height_km) * np.cos(lat) * np.cos(lon),
                     (n + height_km) * np.cos(lat) * np.sin(lon),
                     (n * (1.0 - e2) + height_km) * np.sin(lat)])


def geocentric_to_body_fixed(lat_deg: float, lon_deg: float, height_km: float, radius: float) -> NDArray[np.float64]:
    """Body-fixed position (km) at geocentric latitude/longitude (deg), ``height_km`` above the
    sphere of ``radius`` (GMAT's ``HorizonReference = Sphere``)."""
    lat, lon = lat_deg * DEG, lon_deg * DEG
    r = radius + height_km
    return r * np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])


def _enu(lat: float, lon: float) -> NDArray[np.float64]:
    """Rows: east, north, up unit vectors (body-fixed) for latitude/longitude in radians."""
    sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    return np.array([[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]])


@dataclass(frozen=True)
class GroundStation:
    """A station fixed to the Earth.

    Attributes
    ----------
    name : str
    r_bf : (3,) body-fixed position, km
    enu_bf : (3, 3) rows east, north, up of the local horizon (body-fixed); "up" is the geodetic
        normal (``Ellipsoid``) or the geocentric radial (``Sphere``)
    min_elevation_deg : float
        Elevation mask: measurements only while the spacecraft is at or above it.
    """

    name: str
    r_bf: NDArray[np.float64]
    enu_bf: NDArray[np.float64]
    min_elevation_deg: float = 7.0

    def inertial(self, t_tdb: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """States (k, 6) in Earth-centred ICRF axes (km, km/s) at TDB seconds past J2000 ``t``
        (k,), and the horizon axes (k, 3, 3) (rows east, north, up) in those axes."""
        t = np.atleast_1d(np.asarray(t_tdb, dtype=float))
        R, Rd = earth_fixed_rotation(t)
        R, Rd = np.asarray(R).reshape(-1, 3, 3), np.asarray(Rd).reshape(-1, 3, 3)
        r = np.einsum("kji,j->ki", R, self.r_bf)
        v = np.einsum("kji,j->ki", Rd, self.r_bf)
        enu = np.einsum("aj,kji->kai", self.enu_bf, R)
        return np.concatenate([r, v], axis=1), enu


def station_from_location(name: str, state_type: str, horizon: str, location: ArrayLike, radius: float,
                          flattening: float, min_elevation_deg: float = 7.0) -> GroundStation:
    """A station as GMAT's ``GroundStation`` defines it.

    ``state_type = "Spherical"``: ``location = (latitude deg, longitude deg, height km)``, geodetic
    on the ellipsoid when ``horizon = "Ellipsoid"``, geocentric above the sphere of ``radius``
    when ``horizon = "Sphere"``. ``"Cartesian"``: body-fixed x, y, z (km); the horizon's up
    direction is then the geodetic normal (Ellipsoid) or the radial (Sphere) at that point.
    """
    if state_type not in STATE_TYPES:
        raise ODError(f"station {name}: StateType must be one of {', '.join(STATE_TYPES)}, not {state_type}")
    if horizon not in HORIZON_REFERENCES:
        raise ODError(f"station {name}: HorizonReference must be Sphere or Ellipsoid, not {horizon}")
    loc = np.asarray(location, dtype=float).reshape(3)
    ellipsoid = horizon == "Ellipsoid"
    if state_type == "Spherical":
        lat_deg, lon_deg, h = loc
        if not -90.0 <= lat_deg <= 90.0:
            raise ODError(f"station {name}: latitude {lat_deg:g} deg is outside [-90, 90]")
        r_bf = (geodetic_to_body_fixed(lat_deg, lon_deg, h, radius, flattening) if ellipsoid
                else geocentric_to_body_fixed(lat_deg, lon_deg, h, radius))
        lat = lat_deg * DEG
        lon = lon_deg * DEG
    else:
        r_bf = loc.copy()
        if not np.linalg.norm(r_bf) > 0.0:
            raise ODError(f"station {name}: the Cartesian location is at the centre of the body")
        lon = float(np.arctan2(r_bf[1], r_bf[0]))
        if ellipsoid:
            lat = float(geodetic_latitude_altitude(r_bf, radius, flattening)[0]) * DEG
        else:
            lat = float(np.arcsin(r_bf[2] / np.linalg.norm(r_bf)))
    if not -90.0 <= min_elevation_deg <= 90.0:
        raise ODError(f"station {name}: MinimumElevationAngle {min_elevation_deg:g} deg is outside [-90, 90]")
    return GroundStation(name, r_bf, _enu(lat, lon), float(min_elevation_deg))
