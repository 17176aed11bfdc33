"""Body orientation: rotation matrices from ICRF (= GMAT MJ2000Eq here) to body axes, and rates.

Every function returns ``(R, Rdot)`` with ``R`` of shape ``(3, 3)`` for a scalar epoch or
``(k, 3, 3)`` for ``k`` epochs, such that ``r_body = R @ r_icrf`` and
``v_body = R @ v_icrf + Rdot @ r_icrf`` (``Rdot = dR/dt`` per TDB second).

* Earth (``earth_fixed_rotation``): IAU 2006/2000A, CIO based (``erfa.c2i06a``, ``erfa.era00``,
  ``erfa.pom00``), polar motion ``xp = yp = 0``, ``UT1 = UTC`` (no EOP file is read). The rate is
  the Earth-rotation-angle rate plus a central difference of the slowly varying
  precession-nutation matrix. GMAT's own EarthFixed uses IAU-1976/FK5 with EOP; expect
  differences of the order of the ignored UT1-UTC (up to 0.9 s: ~400 m at the equator) and
  polar motion (~10 m).
* Moon (``moon_fixed_rotation``): GMAT's default LunaFixed axes are the principal-axis (PA)
  frame from the DE file's lunar libration angles (``model='DE'``, Euler 3-1-3
  ``R = R3(psi) R1(theta) R3(phi)``). ``model='IAU2009'`` is the IAU/WGCCRE 2009 model
  (Archinal et al. 2011, Celest. Mech. Dyn. Astr. 109, 101-135), an approximation of the mean
  Earth/polar-axis frame.
* Other bodies (``iau_body_rotation``): GMAT's default linear IAU parameters
  (``PLANET_ORIENTATION_PARAMETERS`` in GmatDefaults.hpp).
"""
from __future__ import annotations

from typing import Literal, Protocol

import erfa
import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionseq.frames.errors import FrameError

__all__ = [
    "LibrationProvider",
    "earth_fixed_rotation",
    "moon_fixed_rotation",
    "moon_iau2009_angles",
    "iau_body_rotation",
    "iau_rotation_from_angles",
    "EARTH_ROTATION_RATE",
    "GMAT_IAU_ORIENTATION",
]

DAY = 86400.0
DEG = np.pi / 180.0
J2000_JD = 2451545.0
#: d(ERA)/d(UT1) in rad/s (IERS Conventions 2010 eq. 5.15).
EARTH_ROTATION_RATE = 2.0 * np.pi * 1.00273781191135448 / DAY

Matrices = tuple[NDArray[np.float64], NDArray[np.float64]]


def _r3(a: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(a.shape + (3, 3))
    m[..., 0, 0] = c
    m[..., 0, 1] = s
    m[..., 1, 0] = -s
    m[..., 1, 1] = c
    m[..., 2, 2] = 1.0
    return m


def _r3dot(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """d R3(a) / da."""
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(a.shape + (3, 3))
    m[..., 0, 0] = -s
    m[..., 0, 1] = c
    m[..., 1, 0] = -c
    m[..., 1, 1] = -s
    return m


def _r1(a: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(a.shape + (3, 3))
    m[..., 0, 0] = 1.0
    m[..., 1, 1] = c
    m[..., 1, 2] = s
    m[..., 2, 1] = -s
    m[..., 2, 2] = c
    return m


def _r1dot(a: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(a.shape + (3, 3))
    m[..., 1, 1] = -s
    m[..., 1, 2] = c
    m[..., 2, 1] = -c
    m[..., 2, 2] = -s
    return m


def _shape(t: ArrayLike, R: NDArray[np.float64], Rd: NDArray[np.float64]) -> Matrices:
    if np.ndim(t) == 0:
        return R[0], Rd[0]
    return R, Rd


# ----------------------------------------------------------------------------- time helpers
def _tt_ut1_jd(t: NDArray[np.float64]):
    """Two-part TT and UT1 (= UTC) Julian dates of TDB seconds past J2000."""
    from missionseq.time import from_tdb, tdb_minus_tt

    tt = t - np.asarray(tdb_minus_tt(t), dtype=float)
    tt1 = np.full(t.shape, J2000_JD)
    tt2 = tt / DAY
    utc_mjd = np.asarray(from_tdb(t, "UTCModJulian"), dtype=float)  # GMAT MJD = JD - 2430000
    # TT - UTC = 32.184 s + an integer number of leap seconds since 1972: recover it exactly so that
    # UT1 keeps the full precision of t (a single-float MJD is only good to ~0.3 us)
    tt_mjd = tt / DAY + (J2000_JD - 2430000.0)
    dat = (tt_mjd - utc_mjd) * DAY - 32.184
    dat_int = np.round(dat)
    exact = np.abs(dat - dat_int) < 1e-4
    utc_sec = np.where(exact, tt - 32.184 - dat_int, (utc_mjd - (J2000_JD - 2430000.0)) * DAY)
    return tt1, tt2, np.full(t.shape, J2000_JD), utc_sec / DAY


def earth_fixed_rotation(t_tdb: ArrayLike) -> Matrices:
    """ICRF -> Earth-fixed (ITRF-like) rotation and its time derivative.

    Parameters
    ----------
    t_tdb : float or (k,) array
        TDB seconds past J2000.

    Returns
    -------
    R, Rdot : (3, 3) or (k, 3, 3)
        IAU 2006/2000A CIO-based celestial-to-terrestrial matrix with ``xp = yp = 0`` and
        ``UT1 = UTC``; ``Rdot`` in 1/s.
    """
    t = np.atleast_1d(np.asarray(t_tdb, dtype=float))
    tt1, tt2, u1, u2 = _tt_ut1_jd(t)
    c2i = erfa.c2i06a(tt1, tt2)
    h = 3600.0 / DAY
    dc2i = (erfa.c2i06a(tt1, tt2 + h) - erfa.c2i06a(tt1, tt2 - h)) / (2.0 * h * DAY)
    era = erfa.era00(u1, u2)
    pom = erfa.pom00(0.0, 0.0, erfa.sp00(tt1, tt2))
    r3 = _r3(era)
    R = pom @ r3 @ c2i
    Rd = pom @ (EARTH_ROTATION_RATE * _r3dot(era) @ c2i + r3 @ dc2i)
    return _shape(t_tdb, R, Rd)


# ----------------------------------------------------------------------------- the Moon
class LibrationProvider(Protocol):
    """Source of the lunar libration Euler angles (phi, theta, psi) of a DE ephemeris."""

    def librations(self, t_tdb: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Angles (k, 3) in rad and their rates (k, 3) in rad/s at TDB seconds past J2000."""
        ...


def _euler313(phi, theta, psi, dphi, dtheta, dpsi) -> Matrices:
    a, b, c = _r3(psi), _r1(theta), _r3(phi)
    R = a @ b @ c
    Rd = (dpsi[:, None, None] * _r3dot(psi)) @ b @ c + a @ (dtheta[:, None, None] * _r1dot(theta)) @ c \
        + a @ b @ (dphi[:, None, None] * _r3dot(phi))
    return R, Rd


# IAU/WGCCRE 2009 lunar model (Archinal et al. 2011, Table 2): E_i = e0 + e1 * d (deg, d in days)
_MOON_E = np.array([
    [125.045, -0.0529921], [250.089, -0.1059842], [260.008, 13.0120009], [176.625, 13.3407154],
    [357.529, 0.9856003], [311.589, 26.4057084], [134.963, 13.0649930], [276.617, 0.3287146],
    [34.226, 1.7484877], [15.134, -0.1589763], [119.743, 0.0036096], [239.961, 0.1643573],
    [25.053, 12.9590088]])
_MOON_RA_SIN = np.array([-3.8787, -0.1204, 0.0700, -0.0172, 0.0, 0.0072, 0.0, 0.0, 0.0, -0.0052, 0.0, 0.0, 0.0043])
_MOON_DEC_COS = np.array([1.5419, 0.0239, -0.0278, 0.0068, 0.0, -0.0029, 0.0009, 0.0, 0.0, 0.0008, 0.0, 0.0,
                          -0.0009])
_MOON_W_SIN = np.array([3.5610, 0.1208, -0.0642, 0.0158, 0.0252, -0.0066, -0.0047, -0.0046, 0.0028, 0.0052,
                        0.0040, 0.0019, -0.0044])


def moon_iau2009_angles(t_tdb: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """IAU 2009 lunar pole and prime meridian ``(alpha0, delta0, W)`` in rad, and rates (rad/s).

    Returns arrays of shape ``(k, 3)``.
    """
    t = np.atleast_1d(np.asarray(t_tdb, dtype=float))
    d = t / DAY
    T = d / 36525.0
    E = (_MOON_E[:, 0][None, :] + _MOON_E[:, 1][None, :] * d[:, None]) * DEG
    Ed = _MOON_E[:, 1][None, :] * DEG / DAY  # rad/s
    sE, cE = np.sin(E), np.cos(E)
    ra = 269.9949 + 0.0031 * T + sE @ _MOON_RA_SIN
    dec = 66.5392 + 0.0130 * T + cE @ _MOON_DEC_COS
    W = 38.3213 + 13.17635815 * d - 1.4e-12 * d * d + sE @ _MOON_W_SIN
    ra_d = 0.0031 / (36525.0 * DAY) + (cE * Ed) @ _MOON_RA_SIN
    dec_d = 0.0130 / (36525.0 * DAY) - (sE * Ed) @ _MOON_DEC_COS
    W_d = (13.17635815 - 2.8e-12 * d) / DAY + (cE * Ed) @ _MOON_W_SIN
    return np.stack([ra, dec, W], axis=1) * DEG, np.stack([ra_d, dec_d, W_d], axis=1) * DEG


def iau_rotation_from_angles(angles: NDArray[np.float64], rates: NDArray[np.float64]) -> Matrices:
    """ICRF -> body-fixed ``R3(W) R1(90 deg - delta0) R3(90 deg + alpha0)`` and its derivative.

    ``angles``/``rates``: ``(k, 3)`` arrays of (alpha0, delta0, W) in rad and rad/s.
    """
    a, d, w = angles[:, 0], angles[:, 1], angles[:, 2]
    # Euler 3-1-3 with phi = 90 + alpha, theta = 90 - delta, psi = W
    return _euler313(np.pi / 2 + a, np.pi / 2 - d, w, rates[:, 0], -rates[:, 1], rates[:, 2])


def moon_fixed_rotation(t_tdb: ArrayLike, ephem: object | None = None,
                        model: Literal["DE", "IAU2009"] = "DE") -> Matrices:
    """ICRF -> Moon body-fixed rotation and its derivative.

    Parameters
    ----------
    t_tdb : float or (k,) array
        TDB seconds past J2000.
    ephem : LibrationProvider, optional
        Object with a ``librations(t)`` method (``missionseq.ephem.DE421Ephemeris`` has one); required for ``model='DE'``.
    model : {'DE', 'IAU2009'}
        ``'DE'``: principal-axis frame from the ephemeris librations (GMAT's default LunaFixed);
        ``'IAU2009'``: IAU/WGCCRE 2009 rotation model.
    """
    t = np.atleast_1d(np.asarray(t_tdb, dtype=float))
    if model == "IAU2009":
        R, Rd = iau_rotation_from_angles(*moon_iau2009_angles(t))
    elif model == "DE":
        if ephem is None or not hasattr(ephem, "librations"):
            raise FrameError("Luna body-fixed axes from DE librations need a provider with a librations() "
                             "method (e.g. missionseq.ephem.DE421Ephemeris)")
        ang, rate = ephem.librations(t)  # type: ignore[attr-defined]
        R, Rd = _euler313(ang[:, 0], ang[:, 1], ang[:, 2], rate[:, 0], rate[:, 1], rate[:, 2])
    else:
        raise FrameError(f"unknown lunar orientation model {model!r}")
    return _shape(t_tdb, R, Rd)


# ----------------------------------------------------------------------------- other bodies
#: GMAT's default linear IAU orientation parameters (alpha0 deg, d alpha/dT deg/century,
#: delta0 deg, d delta/dT deg/century, W0 deg, dW/dd deg/day), GmatDefaults.hpp.
GMAT_IAU_ORIENTATION: dict[str, tuple[float, float, float, float, float, float]] = {
    "Mercury": (281.01, -0.033, 61.45, -0.005, 329.548, 6.1385025),
    "Venus": (272.76, 0.0, 67.16, 0.0, 160.20, -1.4813688),
    "Mars": (317.68143, -0.1061, 52.88650, -0.0609, 176.630, 350.89198226),
    "Jupiter": (268.05, -0.009, 64.49, 0.003, 284.95, 870.5366420),
    "Saturn": (40.589, -0.036, 83.537, -0.004, 38.90, 810.7939024),
    "Uranus": (257.311, 0.0, -15.175, 0.0, 203.81, -501.1600928),
    "Neptune": (299.36, 0.70, 43.46, -0.51, 253.18, 536.3128492),
    "Pluto": (313.02, 0.0, 9.09, 0.0, 236.77, -56.3623195),
    "Sun": (286.13, 0.0, 63.87, 0.0, 84.176, 14.18440),
}


def iau_body_rotation(body: str, t_tdb: ArrayLike, at_epoch_only: bool = False) -> Matrices:
    """ICRF -> body-fixed rotation from GMAT's linear IAU parameters (no periodic terms).

    With ``at_epoch_only`` the pole is frozen at J2000 and ``W = 0`` (the body's inertial axes).
    """
    try:
        a0, a1, d0, d1, w0, w1 = GMAT_IAU_ORIENTATION[body]
    except KeyError:
        raise FrameError(f"no orientation model for body {body!r}") from None
    t = np.atleast_1d(np.asarray(t_tdb, dtype=float))
    T = t / (36525.0 * DAY)
    d = t / DAY
    if at_epoch_only:
        ang = np.stack([np.full_like(t, a0), np.full_like(t, d0), np.zeros_like(t)], axis=1) * DEG
        rate = np.zeros_like(ang)
    else:
        ang = np.stack([a0 + a1 * T, d0 + d1 * T, w0 + w1 * d], axis=1) * DEG
        rate = np.tile(np.array([a1 / (36525.0 * DAY), d1 / (36525.0 * DAY), w1 / DAY]) * DEG, (t.size, 1))
    return _shape(t_tdb, *iau_rotation_from_angles(ang, rate))
