"""Keplerian elements and orbit parameters with GMAT's conventions.

All public angles are in **degrees**, distances in km, velocities in km/s, ``mu`` in km^3/s^2.
Every function accepts a single state ``(6,)`` or a batch ``(k, 6)`` and returns scalars or
``(k,)`` arrays accordingly.

Conventions follow GMAT's ``StateConversionUtil::ComputeCartToKepl`` /
``ComputeKeplToCart`` (nasa/GMAT ``src/gmatutil/util/StateConversionUtil.cpp``) and
``GmatCalcUtil::CalculateKeplerianData`` / ``CalculateAngularData``
(``src/gmatutil/util/CalculationUtilities.cpp``):

* circular means ``ECC < 1e-11``; equatorial means ``INC < 1e-11 rad`` or ``INC > pi - 1e-11``;
* non-circular equatorial: ``RAAN = 0``, ``AOP`` is the longitude of periapsis measured from +X
  (negated for retrograde orbits);
* circular inclined: ``AOP = 0``, ``TA`` is the argument of latitude (from the ascending node);
* circular equatorial: ``RAAN = AOP = 0``, ``TA`` is the true longitude (negated for retrograde);
* ``RAAN``, ``AOP``, ``TA``, ``EA``, ``MA`` (elliptic) are reported in [0, 360);
* hyperbolic orbits have ``SMA < 0``; ``HA`` and ``MA`` are then unbounded and signed; GMAT
  reports ``EA = 0`` for hyperbolas and ``HA = 0`` for ellipses, and so do we;
* near-parabolic orbits (``|1 - ECC| <= 1e-7``) and singular conics (radius of periapsis below
  1 m) raise :class:`ElementsError`, as in GMAT.

Where GMAT uses ``acos`` we use the equivalent ``atan2`` forms (same quadrant rules, better
conditioning near 0 and 180 degrees).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Literal, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionseq.frames.errors import ElementsError

__all__ = [
    "KeplerianElements",
    "cartesian_to_keplerian",
    "keplerian_to_cartesian",
    "true_to_mean_anomaly",
    "true_to_eccentric_anomaly",
    "true_to_hyperbolic_anomaly",
    "mean_to_true_anomaly",
    "eccentric_to_true_anomaly",
    "hyperbolic_to_true_anomaly",
    "geodetic_latitude_altitude",
    "ParameterInfo",
    "ORBIT_PARAMETERS",
    "orbit_parameter",
]

TWO_PI = 2.0 * np.pi
DEG = np.pi / 180.0

#: GMAT tolerances (``GmatConstants.hpp`` / ``StateConversionUtil.cpp``).
CIRCULAR_TOL = 1.0e-11          # ECC below which an orbit is circular
EQUATORIAL_TOL = 1.0e-11        # rad; INC below (or above pi minus) which an orbit is equatorial
KEP_TOL = 1.0e-11               # elliptic/hyperbolic split for anomalies
KEP_ECC_TOL = 1.0e-7            # |1 - e| at or below which GMAT refuses (parabolic)
SINGULAR_RP_TOL = 1.0e-3        # km; radius of periapsis below which the conic is singular
MU_TOL = 1.0e-15


# ----------------------------------------------------------------------------- helpers
def _states(state: ArrayLike) -> tuple[NDArray[np.float64], bool]:
    s = np.asarray(state, dtype=float)
    if s.shape == (6,):
        return s[None, :], True
    if s.ndim == 2 and s.shape[1] == 6:
        return s, False
    raise ValueError(f"state must have shape (6,) or (k, 6), got {s.shape}")


def _out(x: NDArray[np.float64], scalar: bool):
    return float(x[0]) if scalar else x


def _wrap2pi(x: NDArray[np.float64]) -> NDArray[np.float64]:
    y = np.mod(x, TWO_PI)
    return np.where(y >= TWO_PI, 0.0, y)


def _dot(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.einsum("ij,ij->i", a, b)


def _check_mu(mu: float) -> float:
    mu = float(mu)
    if not np.isfinite(mu) or mu < MU_TOL:
        raise ElementsError(f"gravitational parameter {mu!r} km^3/s^2 is too small for orbital elements")
    return mu


def _basic(s: NDArray[np.float64], mu: float):
    """Position, velocity, |r|, |v|, h vector, |h|, eccentricity vector, |e|, SMA."""
    r, v = s[:, :3], s[:, 3:]
    rmag = np.linalg.norm(r, axis=1)
    vmag = np.linalg.norm(v, axis=1)
    h = np.cross(r, v)
    hmag = np.linalg.norm(h, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        evec = ((vmag**2 - mu / rmag)[:, None] * r - _dot(r, v)[:, None] * v) / mu
        ecc = np.linalg.norm(evec, axis=1)
        zeta = 0.5 * vmag**2 - mu / rmag
        sma = -mu / (2.0 * zeta)
    return r, v, rmag, vmag, h, hmag, evec, ecc, sma


def _require_conic(rmag, vmag, hmag, ecc, sma) -> None:
    if np.any(rmag == 0.0) or np.any(vmag == 0.0):
        raise ElementsError("cannot compute Keplerian elements: position or velocity is a zero vector")
    if np.any(hmag == 0.0):
        raise ElementsError("singular conic section: angular momentum is zero (rectilinear orbit)")
    if np.any(np.abs(1.0 - ecc) <= KEP_ECC_TOL):
        e = float(ecc[np.argmin(np.abs(1.0 - ecc))])
        raise ElementsError(f"the orbit is nearly parabolic (ECC = {e:.12g}); Keplerian elements are undefined")
    rp = np.abs(sma * (1.0 - ecc))
    if np.any(rp < SINGULAR_RP_TOL):
        raise ElementsError("singular conic section: radius of periapsis is below 1 m")


# ----------------------------------------------------------------------------- anomalies
def true_to_eccentric_anomaly(ta: ArrayLike, ecc: ArrayLike) -> NDArray[np.float64] | float:
    """Eccentric anomaly (deg, [0, 360)) from true anomaly (deg); 0 for ECC >= 1 (GMAT)."""
    nu = np.asarray(ta, dtype=float) * DEG
    e = np.asarray(ecc, dtype=float)
    with np.errstate(invalid="ignore"):
        ea = 2.0 * np.arctan2(np.sqrt(np.maximum(1.0 - e, 0.0)) * np.sin(nu / 2), np.sqrt(1.0 + e) * np.cos(nu / 2))
    ea = np.where(e < 1.0 - KEP_TOL, _wrap2pi(ea), 0.0)
    return ea / DEG if ea.ndim else float(ea / DEG)


def true_to_hyperbolic_anomaly(ta: ArrayLike, ecc: ArrayLike) -> NDArray[np.float64] | float:
    """Hyperbolic anomaly (deg, signed) from true anomaly (deg); 0 for ECC <= 1 (GMAT)."""
    nu = np.asarray(ta, dtype=float) * DEG
    e = np.asarray(ecc, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        sinh_h = np.sqrt(np.maximum(e * e - 1.0, 0.0)) * np.sin(nu) / (1.0 + e * np.cos(nu))
        ha = np.arcsinh(sinh_h)
    ha = np.where(e > 1.0 + KEP_TOL, ha, 0.0)
    return ha / DEG if ha.ndim else float(ha / DEG)


def true_to_mean_anomaly(ta: ArrayLike, ecc: ArrayLike) -> NDArray[np.float64] | float:
    """Mean anomaly (deg) from true anomaly (deg).

    Elliptic: ``M = E - e sin E`` in [0, 360). Hyperbolic: ``M = e sinh H - H`` (signed).
    Near-parabolic (|1 - e| < 1e-11): 0, as GMAT.
    """
    e = np.asarray(ecc, dtype=float)
    E = np.asarray(true_to_eccentric_anomaly(ta, e)) * DEG
    H = np.asarray(true_to_hyperbolic_anomaly(ta, e)) * DEG
    m_ell = _wrap2pi(E - e * np.sin(E))
    m_hyp = e * np.sinh(H) - H
    ma = np.where(e < 1.0 - KEP_TOL, m_ell, np.where(e > 1.0 + KEP_TOL, m_hyp, 0.0))
    return ma / DEG if ma.ndim else float(ma / DEG)


def eccentric_to_true_anomaly(ea: ArrayLike, ecc: ArrayLike) -> NDArray[np.float64] | float:
    """True anomaly (deg, [0, 360)) from eccentric anomaly (deg), elliptic orbits."""
    E = np.asarray(ea, dtype=float) * DEG
    e = np.asarray(ecc, dtype=float)
    nu = _wrap2pi(2.0 * np.arctan2(np.sqrt(1.0 + e) * np.sin(E / 2), np.sqrt(1.0 - e) * np.cos(E / 2)))
    return nu / DEG if nu.ndim else float(nu / DEG)


def hyperbolic_to_true_anomaly(ha: ArrayLike, ecc: ArrayLike) -> NDArray[np.float64] | float:
    """True anomaly (deg, [0, 360)) from hyperbolic anomaly (deg), hyperbolic orbits."""
    H = np.asarray(ha, dtype=float) * DEG
    e = np.asarray(ecc, dtype=float)
    nu = _wrap2pi(2.0 * np.arctan(np.sqrt((e + 1.0) / (e - 1.0)) * np.tanh(H / 2)))
    return nu / DEG if nu.ndim else float(nu / DEG)


def _newton(x, step: Callable[[NDArray[np.float64]], NDArray[np.float64]], tol: float, maxiter: int,
            what: str) -> NDArray[np.float64]:
    """Vectorized Newton iteration ``x -= step(x)`` until every relative step is below ``tol``."""
    for _ in range(maxiter):
        dx = step(x)
        x = x - dx
        if np.all(np.abs(dx) <= tol * np.maximum(1.0, np.abs(x))):
            return x
    raise ElementsError(f"Kepler's equation did not converge ({what})")


def mean_to_true_anomaly(ma: ArrayLike, ecc: ArrayLike, tol: float = 1e-14) -> NDArray[np.float64] | float:
    """True anomaly (deg, [0, 360)) from mean anomaly (deg): Kepler's equation by Newton.

    Elliptic orbits solve ``M = E - e sin E``; hyperbolic orbits ``M = e sinh H - H``.

    Raises
    ------
    ElementsError
        For a near-parabolic eccentricity or if Newton's iteration does not converge.
    """
    M = np.asarray(ma, dtype=float) * DEG
    e = np.asarray(ecc, dtype=float)
    M, e = np.broadcast_arrays(M, e)
    if np.any(np.abs(1.0 - e) <= KEP_ECC_TOL):
        raise ElementsError("mean anomaly is undefined for a nearly parabolic orbit")
    ell = e < 1.0
    nu = np.zeros(M.shape)
    if np.any(ell):
        Me, ee = _wrap2pi(M[ell]), e[ell]
        E = _newton(np.where(ee < 0.8, Me, np.pi),
                    lambda x: (x - ee * np.sin(x) - Me) / (1.0 - ee * np.cos(x)), tol, 60, "elliptic")
        nu[ell] = np.asarray(eccentric_to_true_anomaly(E / DEG, ee)) * DEG
    hyp = ~ell
    if np.any(hyp):
        Mh, eh = M[hyp], e[hyp]
        H = _newton(np.sign(Mh) * np.log(2.0 * np.abs(Mh) / eh + 1.8),
                    lambda x: (eh * np.sinh(x) - x - Mh) / (eh * np.cosh(x) - 1.0), tol, 200, "hyperbolic")
        nu[hyp] = np.asarray(hyperbolic_to_true_anomaly(H / DEG, eh)) * DEG
    return nu / DEG if nu.ndim else float(nu / DEG)


# ----------------------------------------------------------------------------- elements
@dataclass(frozen=True)
class KeplerianElements:
    """Osculating Keplerian elements (GMAT names), floats or ``(k,)`` arrays.

    Attributes
    ----------
    SMA : semi-major axis, km (negative for hyperbolas)
    ECC : eccentricity
    INC, RAAN, AOP, TA : inclination, right ascension of the ascending node, argument of
        periapsis, true anomaly, deg
    MA, EA, HA : mean, eccentric and hyperbolic anomaly, deg (see module notes for ranges)
    """

    SMA: float | NDArray[np.float64]
    ECC: float | NDArray[np.float64]
    INC: float | NDArray[np.float64]
    RAAN: float | NDArray[np.float64]
    AOP: float | NDArray[np.float64]
    TA: float | NDArray[np.float64]
    MA: float | NDArray[np.float64]
    EA: float | NDArray[np.float64]
    HA: float | NDArray[np.float64]

    def as_array(self) -> NDArray[np.float64]:
        """``[SMA, ECC, INC, RAAN, AOP, TA]`` as ``(6,)`` or ``(k, 6)``."""
        return np.stack(np.broadcast_arrays(self.SMA, self.ECC, self.INC, self.RAAN, self.AOP, self.TA), axis=-1)

    def as_dict(self) -> dict[str, float | NDArray[np.float64]]:
        return {k: getattr(self, k) for k in ("SMA", "ECC", "INC", "RAAN", "AOP", "TA", "MA", "EA", "HA")}


def _kepler_rad(s: NDArray[np.float64], mu: float):
    """Return (sma, ecc, inc, raan, aop, ta) in radians for a (k,6) batch, GMAT conventions."""
    r, v, rmag, vmag, h, hmag, evec, ecc, sma = _basic(s, mu)
    _require_conic(rmag, vmag, hmag, ecc, sma)
    hhat = h / hmag[:, None]
    inc = np.arctan2(np.hypot(h[:, 0], h[:, 1]), h[:, 2])
    node = np.stack([-h[:, 1], h[:, 0], np.zeros_like(hmag)], axis=1)
    nmag = np.linalg.norm(node, axis=1)
    circ = ecc < CIRCULAR_TOL
    retro = inc > np.pi - EQUATORIAL_TOL
    equ = (inc < EQUATORIAL_TOL) | retro
    with np.errstate(divide="ignore", invalid="ignore"):
        nhat = np.where(nmag[:, None] > 0, node / nmag[:, None], np.array([1.0, 0.0, 0.0]))
        ehat = np.where(ecc[:, None] > 0, evec / ecc[:, None], nhat)
    m_n = np.cross(hhat, nhat)  # in-plane, 90 deg ahead of the node line
    m_e = np.cross(hhat, ehat)  # in-plane, 90 deg ahead of periapsis
    raan_incl = _wrap2pi(np.arctan2(node[:, 1], node[:, 0]))
    aop_incl = _wrap2pi(np.arctan2(_dot(evec, m_n), _dot(evec, nhat)))
    ta_from_e = _wrap2pi(np.arctan2(_dot(r, m_e), _dot(r, ehat)))
    lon_peri = np.arctan2(evec[:, 1], evec[:, 0])
    aop_equ = _wrap2pi(np.where(retro, -lon_peri, lon_peri))
    arg_lat = _wrap2pi(np.arctan2(_dot(r, m_n), _dot(r, nhat)))
    true_lon = np.arctan2(r[:, 1], r[:, 0])
    ta_circ_equ = _wrap2pi(np.where(retro, -true_lon, true_lon))

    raan = np.where(equ, 0.0, raan_incl)
    aop = np.where(circ, 0.0, np.where(equ, aop_equ, aop_incl))
    ta = np.where(circ, np.where(equ, ta_circ_equ, arg_lat), ta_from_e)
    return sma, ecc, inc, raan, aop, ta


def cartesian_to_keplerian(state: ArrayLike, mu_or_v: ArrayLike, mu: float | None = None) -> KeplerianElements:
    """Osculating Keplerian elements of a Cartesian state.

    Call as ``cartesian_to_keplerian(state, mu)`` with ``state`` ``(6,)`` or ``(k, 6)``
    [km, km/s], or as ``cartesian_to_keplerian(r, v, mu)`` with ``r``, ``v`` ``(3,)`` or ``(k, 3)``.

    Returns
    -------
    KeplerianElements
        SMA km, ECC, INC/RAAN/AOP/TA/MA/EA/HA deg; floats for one state, ``(k,)`` arrays for many.

    Raises
    ------
    ElementsError
        Nearly parabolic orbit, singular conic (periapsis radius < 1 m), zero vectors, tiny mu.
    """
    if mu is None:
        s, scalar = _states(state)
        mu_val = _check_mu(float(mu_or_v))  # type: ignore[arg-type]
    else:
        rr, vv = np.asarray(state, dtype=float), np.asarray(mu_or_v, dtype=float)
        s, scalar = _states(np.concatenate([rr, vv], axis=-1))
        mu_val = _check_mu(mu)
    sma, ecc, inc, raan, aop, ta = _kepler_rad(s, mu_val)
    ta_deg = ta / DEG
    ma = np.asarray(true_to_mean_anomaly(ta_deg, ecc), dtype=float)
    ea = np.asarray(true_to_eccentric_anomaly(ta_deg, ecc), dtype=float)
    ha = np.asarray(true_to_hyperbolic_anomaly(ta_deg, ecc), dtype=float)
    vals = [sma, ecc, inc / DEG, raan / DEG, aop / DEG, ta_deg, ma, ea, ha]
    return KeplerianElements(*(_out(np.atleast_1d(x), scalar) for x in vals))


AnomalyType = Literal["TA", "MA", "EA", "HA"]


def keplerian_to_cartesian(
    sma: ArrayLike,
    ecc: ArrayLike,
    inc: ArrayLike,
    raan: ArrayLike,
    aop: ArrayLike,
    ta: ArrayLike,
    mu: float,
    anomaly_type: AnomalyType = "TA",
) -> NDArray[np.float64]:
    """Cartesian state from Keplerian elements (GMAT's ``ComputeKeplToCart``).

    Parameters
    ----------
    sma : km (negative for hyperbolas). ecc : eccentricity >= 0.
    inc, raan, aop : deg. ta : anomaly in deg, of kind ``anomaly_type`` (TA, MA, EA or HA).
    mu : km^3/s^2.
    Inputs broadcast; scalars give a ``(6,)`` state, arrays of length k give ``(k, 6)``.

    Raises
    ------
    ElementsError
        Negative ECC, SMA sign inconsistent with ECC (GMAT warns and flips signs: use
        :func:`gmat_fix_sma_ecc_signs` first for that behaviour), nearly parabolic orbit, periapsis
        radius below 1 m, or a true anomaly beyond a hyperbola's asymptote.
    """
    mu = _check_mu(mu)
    a, e, i, O, w, anom = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (sma, ecc, inc, raan, aop, ta))
    scalar = all(np.ndim(x) == 0 for x in (sma, ecc, inc, raan, aop, ta))
    a, e, i, O, w, anom = np.broadcast_arrays(a, e, i, O, w, anom)
    if np.any(e < 0.0):
        raise ElementsError("eccentricity cannot be negative")
    if np.any((a > 0) & (e > 1.0)) or np.any((a < 0) & (e < 1.0)):
        raise ElementsError("SMA must be negative for ECC > 1 and positive for ECC < 1")
    if np.any(np.abs(a * (1.0 - e)) < SINGULAR_RP_TOL):
        raise ElementsError("singular conic section: radius of periapsis must be greater than 1 m")
    if np.any(np.abs(1.0 - e) < KEP_ECC_TOL):
        raise ElementsError("nearly parabolic orbit: Keplerian elements are undefined")
    if anomaly_type == "TA":
        nu = anom * DEG
    elif anomaly_type == "MA":
        nu = np.asarray(mean_to_true_anomaly(anom, e)) * DEG
    elif anomaly_type == "EA":
        nu = np.asarray(eccentric_to_true_anomaly(anom, e)) * DEG
    elif anomaly_type == "HA":
        nu = np.asarray(hyperbolic_to_true_anomaly(anom, e)) * DEG
    else:
        raise ValueError(f"unknown anomaly type {anomaly_type!r}")
    i, O, w = i * DEG, O * DEG, w * DEG
    p = a * (1.0 - e * e)
    one_e_cos = 1.0 + e * np.cos(nu)
    if np.any(one_e_cos <= 0.0):
        raise ElementsError("true anomaly is not reachable on this hyperbola (beyond the asymptote)")
    rad = p / one_e_cos
    cu, su = np.cos(w + nu), np.sin(w + nu)
    ci, si = np.cos(i), np.sin(i)
    cO, sO = np.cos(O), np.sin(O)
    cw, sw = np.cos(w), np.sin(w)
    k = np.sqrt(mu / p)
    ce = np.cos(nu) + e
    sn = np.sin(nu)
    out = np.empty(a.shape + (6,))
    out[:, 0] = rad * (cu * cO - ci * su * sO)
    out[:, 1] = rad * (cu * sO + ci * su * cO)
    out[:, 2] = rad * su * si
    out[:, 3] = k * ce * (-sw * cO - ci * sO * cw) - k * sn * (cw * cO - ci * sO * sw)
    out[:, 4] = k * ce * (-sw * sO + ci * cO * cw) - k * sn * (cw * sO + ci * cO * sw)
    out[:, 5] = k * (ce * si * cw - sn * si * sw)
    return out[0] if scalar else out


def gmat_fix_sma_ecc_signs(sma: float, ecc: float) -> tuple[float, float, list[str]]:
    """Apply GMAT's sign repairs of ``KeplerianToCartesian`` and return the warnings it prints.

    GMAT flips a negative ECC, and flips SMA when its sign disagrees with ECC (> 1 needs
    SMA < 0), each with a warning.
    """
    warnings: list[str] = []
    if ecc < 0.0:
        warnings.append(f"Eccentricity ({ecc}) cannot be less than 0.0; its sign has been changed")
        ecc = -ecc
    if sma > 0.0 and ecc > 1.0:
        warnings.append(f"Semimajor axis ({sma}) cannot be positive if eccentricity ({ecc}) is greater than 1.0; "
                        "its sign has been changed")
        sma = -sma
    elif sma < 0.0 and ecc < 1.0:
        warnings.append(f"Semimajor axis ({sma}) cannot be negative if eccentricity ({ecc}) is less than 1.0; "
                        "its sign has been changed")
        sma = -sma
    return sma, ecc, warnings


# ----------------------------------------------------------------------------- geodetic
def geodetic_latitude_altitude(
    r_bf: ArrayLike, radius: float, flattening: float
) -> tuple[NDArray[np.float64] | float, NDArray[np.float64] | float]:
    """Planetodetic latitude (deg) and altitude (km) of body-fixed positions ``(3,)``/``(k,3)``.

    GMAT's ``CalculatePlanetData`` (Vallado algorithm 12, oblate ellipsoid); the iteration is run
    to 1e-13 rad instead of GMAT's 1e-7 rad (altitude differences well below a millimetre).
    """
    r = np.asarray(r_bf, dtype=float)
    scalar = r.ndim == 1
    r = np.atleast_2d(r)
    rxy = np.hypot(r[:, 0], r[:, 1])
    e2 = 2.0 * flattening - flattening * flattening
    lat = np.arctan2(r[:, 2], rxy)
    for _ in range(50):
        s = np.sin(lat)
        c = radius / np.sqrt(1.0 - e2 * s * s)
        new = np.arctan2(r[:, 2] + c * e2 * s, rxy)
        done = np.all(np.abs(new - lat) < 1e-13)
        lat = new
        if done:
            break
    s, co = np.sin(lat), np.cos(lat)
    c = radius / np.sqrt(1.0 - e2 * s * s)
    # rxy / cos(lat) - C (GMAT) is ill-conditioned at the poles; use the equivalent projection form
    alt = rxy * co + r[:, 2] * s - c * (1.0 - e2 * s * s)
    lat_deg = lat / DEG
    return (float(lat_deg[0]), float(alt[0])) if scalar else (lat_deg, alt)


# ----------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class ParameterInfo:
    """One orbit parameter as GMAT names it (``Sat.<dep>.<name>``).

    Attributes
    ----------
    name : GMAT parameter name.
    unit : unit text.
    dependency : ``'CoordinateSystem'`` (value depends on the frame's axes and origin, e.g.
        ``Sat.EarthMJ2000Eq.X``; Keplerian angles need a celestial-body origin for mu) or
        ``'CelestialBody'`` (GMAT computes it relative to the body in the body's MJ2000Eq axes,
        e.g. ``Sat.Earth.SMA``).
    needs_mu : the origin body's gravitational parameter is required.
    needs_shape : body radius and flattening are required (``Altitude``, ``Latitude``).
    body_fixed : the state passed in must be expressed in the body's fixed axes.
    needs_sun : the unit vector from the body to the Sun is required (``BetaAngle``).
    settable : GMAT lets a script set it on a Spacecraft (state element).
    func : vectorized ``func(states (k,6), mu, radius, flattening, sun_unit (k,3)) -> (k,)``.
    description : one line.
    """

    name: str
    unit: str
    dependency: Literal["CoordinateSystem", "CelestialBody"]
    needs_mu: bool
    func: Callable[..., NDArray[np.float64]]
    description: str
    settable: bool = False
    needs_shape: bool = False
    body_fixed: bool = False
    needs_sun: bool = False


def _kep_full(s, mu, *_):
    sma, ecc, inc, raan, aop, ta = _kepler_rad(s, mu)
    return sma, ecc, inc, raan, aop, ta


def _require_kep(s, mu):
    r, v, rmag, vmag, h, hmag, evec, ecc, sma = _basic(s, mu)
    _require_conic(rmag, vmag, hmag, ecc, sma)
    return sma, ecc


def _p_sma(s, mu, *_):
    return _basic(s, mu)[8]


def _p_ecc(s, mu, *_):
    return _basic(s, mu)[7]


def _p_inc(s, mu, *_):
    h = np.cross(s[:, :3], s[:, 3:])
    return np.arctan2(np.hypot(h[:, 0], h[:, 1]), h[:, 2]) / DEG


def _angle(idx):
    def f(s, mu, *_):
        return _kepler_rad(s, mu)[idx] / DEG
    return f


def _anomaly(conv):
    def f(s, mu, *_):
        _, ecc, _, _, _, ta = _kepler_rad(s, mu)
        return np.asarray(conv(ta / DEG, ecc), dtype=float)
    return f


def _p_radper(s, mu, *_):
    sma, ecc = _require_kep(s, mu)
    return sma * (1.0 - ecc)


def _p_radapo(s, mu, *_):
    sma, ecc = _require_kep(s, mu)
    return sma * (1.0 + ecc)


def _p_velper(s, mu, *_):
    sma, ecc = _require_kep(s, mu)
    return np.sqrt((mu / sma) * ((1.0 + ecc) / (1.0 - ecc)))


def _p_velapo(s, mu, *_):
    sma, ecc = _require_kep(s, mu)
    return np.sqrt((mu / sma) * ((1.0 - ecc) / (1.0 + ecc)))


def _p_period(s, mu, *_):
    sma, _ = _require_kep(s, mu)
    with np.errstate(invalid="ignore"):
        return np.where(sma < 0.0, 0.0, TWO_PI * np.sqrt(np.abs(sma) ** 3 / mu))


def _p_mm(s, mu, *_):
    sma, _ = _require_kep(s, mu)
    return np.sqrt(mu / np.abs(sma) ** 3)


def _p_energy(s, mu, *_):
    return 0.5 * np.sum(s[:, 3:] ** 2, axis=1) - mu / np.linalg.norm(s[:, :3], axis=1)


def _p_c3(s, mu, *_):
    return 2.0 * _p_energy(s, mu)


def _p_semilatus(s, mu, *_):
    h = np.linalg.norm(np.cross(s[:, :3], s[:, 3:]), axis=1)
    return h * h / mu


def _h_component(j):
    def f(s, *_):
        return np.cross(s[:, :3], s[:, 3:])[:, j]
    return f


def _p_hmag(s, *_):
    return np.linalg.norm(np.cross(s[:, :3], s[:, 3:]), axis=1)


def _cart(j):
    def f(s, *_):
        return s[:, j].copy()
    return f


def _p_rmag(s, *_):
    return np.linalg.norm(s[:, :3], axis=1)


def _p_vmag(s, *_):
    return np.linalg.norm(s[:, 3:], axis=1)


def _asymptote(s, mu):
    """Unit vector of the outgoing asymptote (GMAT ``CalculateAngularData``); NaN if not hyperbolic."""
    r, v, rmag, vmag, h, hmag, evec, ecc, sma = _basic(s, mu)
    c3 = vmag**2 - 2.0 * mu / rmag
    with np.errstate(invalid="ignore", divide="ignore"):
        s1 = 1.0 / (1.0 + c3 * (hmag / mu) ** 2)
        out = s1[:, None] * ((np.sqrt(c3) / mu)[:, None] * np.cross(h, evec) - evec)
    out[np.abs(ecc) < 1.0 + KEP_ECC_TOL] = np.nan
    return out


def _p_dla(s, mu, *_):
    a = _asymptote(s, mu)
    return np.arcsin(np.clip(a[:, 2], -1.0, 1.0)) / DEG


def _p_rla(s, mu, *_):
    a = _asymptote(s, mu)
    return np.arctan2(a[:, 1], a[:, 0]) / DEG


def _bplane(s, mu):
    """B·T and B·R (k,) of the hyperbola, GMAT's ``GmatCalcUtil::CalculateBPlaneData``: S the
    incoming asymptote, T = S x Z / |S x Z| (Z the frame's third axis), R = S x T,
    B = b (sqrt(1 - 1/e^2) e_hat - (1/e) h_hat x e_hat), b = h^2 / (mu sqrt(e^2 - 1));
    NaN unless hyperbolic."""
    _, _, _, _, h, hmag, evec, e, _ = _basic(s, mu)
    with np.errstate(invalid="ignore", divide="ignore"):
        ehat = evec / e[:, None]
        n = np.cross(h / hmag[:, None], ehat)
        b = hmag**2 / (mu * np.sqrt(e**2 - 1.0))
        root = np.sqrt(1.0 - 1.0 / e**2)
        svec = ehat / e[:, None] + root[:, None] * n
        bvec = b[:, None] * (root[:, None] * ehat - (1.0 / e)[:, None] * n)
        tvec = np.stack([svec[:, 1], -svec[:, 0], np.zeros_like(e)], axis=1)
        tvec = tvec / np.hypot(svec[:, 0], svec[:, 1])[:, None]
        rvec = np.cross(svec, tvec)
        bt, br = _dot(bvec, tvec), _dot(bvec, rvec)
    bad = ~(e > 1.0)
    bt[bad] = np.nan
    br[bad] = np.nan
    return bt, br


def _p_bdott(s, mu, *_):
    return _bplane(s, mu)[0]


def _p_bdotr(s, mu, *_):
    return _bplane(s, mu)[1]


def _p_bmag(s, mu, *_):
    return np.hypot(*_bplane(s, mu))


def _p_bangle(s, mu, *_):
    bt, br = _bplane(s, mu)
    return np.arctan2(br, bt) / DEG


def _p_beta(s, mu, radius, flattening, sun_unit):
    h = np.cross(s[:, :3], s[:, 3:])
    hhat = h / np.linalg.norm(h, axis=1)[:, None]
    su = np.broadcast_to(np.asarray(sun_unit, dtype=float), hhat.shape)
    su = su / np.linalg.norm(su, axis=1)[:, None]
    return np.arcsin(np.clip(_dot(hhat, su), -1.0, 1.0)) / DEG


def _p_altitude(s, mu, radius, flattening, *_):
    return np.asarray(geodetic_latitude_altitude(s[:, :3], radius, flattening)[1])


def _p_latitude(s, mu, radius, flattening, *_):
    return np.asarray(geodetic_latitude_altitude(s[:, :3], radius, flattening)[0])


def _p_longitude(s, *_):
    return np.arctan2(s[:, 1], s[:, 0]) / DEG


def _spherical(which: str):
    """GMAT's spherical elements (StateConversionUtil::CartesianToSphericalRADEC / AZFPA), deg:
    RA/DEC of the position, RAV/DECV of the velocity (atan2 in (-180, 180], asin), AZI the
    velocity azimuth from local north towards east, FPA the angle from the position to the
    velocity vector (90 on a circular orbit)."""
    def f(s, *_):
        r, v = s[:, :3], s[:, 3:]
        rmag, vmag = np.linalg.norm(r, axis=1), np.linalg.norm(v, axis=1)
        if which == "RA":
            return np.arctan2(r[:, 1], r[:, 0]) / DEG
        if which == "DEC":
            return np.arcsin(r[:, 2] / rmag) / DEG
        if which == "RAV":
            return np.arctan2(v[:, 1], v[:, 0]) / DEG
        if which == "DECV":
            return np.arcsin(v[:, 2] / vmag) / DEG
        if which == "FPA":
            return np.arccos(np.clip(_dot(r, v) / (rmag * vmag), -1.0, 1.0)) / DEG
        lam, dec = np.arctan2(r[:, 1], r[:, 0]), np.arcsin(r[:, 2] / rmag)
        east = np.stack([-np.sin(lam), np.cos(lam), np.zeros_like(lam)], axis=1)
        north = np.stack([-np.sin(dec) * np.cos(lam), -np.sin(dec) * np.sin(lam), np.cos(dec)], axis=1)
        return np.arctan2(_dot(east, v), _dot(north, v)) / DEG
    return f


def _registry() -> dict[str, ParameterInfo]:
    CS, CB = "CoordinateSystem", "CelestialBody"
    P = ParameterInfo
    items = [
        P("X", "km", CS, False, _cart(0), "Cartesian X position", settable=True),
        P("Y", "km", CS, False, _cart(1), "Cartesian Y position", settable=True),
        P("Z", "km", CS, False, _cart(2), "Cartesian Z position", settable=True),
        P("VX", "km/s", CS, False, _cart(3), "Cartesian X velocity", settable=True),
        P("VY", "km/s", CS, False, _cart(4), "Cartesian Y velocity", settable=True),
        P("VZ", "km/s", CS, False, _cart(5), "Cartesian Z velocity", settable=True),
        P("VMAG", "km/s", CS, False, _p_vmag, "magnitude of the velocity", settable=True),
        P("RMAG", "km", CB, False, _p_rmag, "distance from the body's centre", settable=True),
        P("SMA", "km", CB, True, _p_sma, "semi-major axis (negative: hyperbola)", settable=True),
        P("ECC", "", CB, True, _p_ecc, "eccentricity", settable=True),
        P("INC", "deg", CS, True, _p_inc, "inclination [0, 180]", settable=True),
        P("RAAN", "deg", CS, True, _angle(3), "right ascension of the ascending node [0, 360)", settable=True),
        P("AOP", "deg", CS, True, _angle(4), "argument of periapsis [0, 360)", settable=True),
        P("TA", "deg", CB, True, _angle(5), "true anomaly [0, 360)", settable=True),
        P("MA", "deg", CB, True, _anomaly(true_to_mean_anomaly), "mean anomaly", settable=True),
        P("EA", "deg", CB, True, _anomaly(true_to_eccentric_anomaly), "eccentric anomaly [0, 360)", settable=True),
        P("HA", "deg", CB, True, _anomaly(true_to_hyperbolic_anomaly), "hyperbolic anomaly", settable=True),
        P("RadPer", "km", CB, True, _p_radper, "radius of periapsis SMA(1-ECC)", settable=True),
        P("RadApo", "km", CB, True, _p_radapo, "radius of apoapsis SMA(1+ECC) (negative: hyperbola)",
          settable=True),
        P("VelPeriapsis", "km/s", CB, True, _p_velper, "speed at periapsis"),
        P("VelApoapsis", "km/s", CB, True, _p_velapo, "speed at apoapsis sqrt(mu/a (1-e)/(1+e)) (GMAT's formula, also for hyperbolas)"),
        P("OrbitPeriod", "s", CB, True, _p_period, "osculating period 2 pi sqrt(a^3/mu); 0 for hyperbolas"),
        P("MM", "rad/s", CB, True, _p_mm, "mean motion sqrt(mu/|a|^3)"),
        P("Energy", "km^2/s^2", CB, True, _p_energy, "specific orbital energy v^2/2 - mu/r"),
        P("C3Energy", "km^2/s^2", CB, True, _p_c3, "characteristic energy v^2 - 2 mu/r"),
        P("SemilatusRectum", "km", CB, True, _p_semilatus, "semilatus rectum h^2/mu"),
        P("HMAG", "km^2/s", CB, False, _p_hmag, "magnitude of the specific angular momentum"),
        P("HX", "km^2/s", CS, False, _h_component(0), "X component of r x v"),
        P("HY", "km^2/s", CS, False, _h_component(1), "Y component of r x v"),
        P("HZ", "km^2/s", CS, False, _h_component(2), "Z component of r x v"),
        P("DLA", "deg", CS, True, _p_dla, "declination of the outgoing asymptote (NaN unless hyperbolic)"),
        P("RLA", "deg", CS, True, _p_rla, "right ascension of the outgoing asymptote (NaN unless hyperbolic)"),
        P("BdotT", "km", CS, True, _p_bdott, "B-plane B·T: T = S x Z of the frame, S the incoming asymptote (NaN unless hyperbolic)"),
        P("BdotR", "km", CS, True, _p_bdotr, "B-plane B·R, R = S x T (NaN unless hyperbolic)"),
        P("BVectorMag", "km", CS, True, _p_bmag, "magnitude of the B vector (NaN unless hyperbolic)"),
        P("BVectorAngle", "deg", CS, True, _p_bangle, "angle of B from T towards R, atan2(B·R, B·T) (NaN unless hyperbolic)"),
        P("BetaAngle", "deg", CB, False, _p_beta, "angle between the orbit plane and the body-Sun direction",
          needs_sun=True),
        P("Altitude", "km", CB, False, _p_altitude, "height above the body's ellipsoid (planetodetic)",
          needs_shape=True, body_fixed=True),
        P("Latitude", "deg", CB, False, _p_latitude, "planetodetic latitude [-90, 90]",
          needs_shape=True, body_fixed=True),
        P("Longitude", "deg", CB, False, _p_longitude, "longitude (-180, 180]", body_fixed=True),
        P("RA", "deg", CS, False, _spherical("RA"), "right ascension of the position (-180, 180]"),
        P("DEC", "deg", CS, False, _spherical("DEC"), "declination of the position [-90, 90]"),
        P("RAV", "deg", CS, False, _spherical("RAV"), "right ascension of the velocity (-180, 180]"),
        P("DECV", "deg", CS, False, _spherical("DECV"), "declination of the velocity [-90, 90]"),
        P("AZI", "deg", CS, False, _spherical("AZI"), "azimuth of the velocity, from local north towards east"),
        P("FPA", "deg", CS, False, _spherical("FPA"), "angle from the position to the velocity [0, 180] (GMAT's FPA: 90 on a circle)"),
    ]
    return {p.name: p for p in items}


#: GMAT orbit parameters by script name.
ORBIT_PARAMETERS: Mapping[str, ParameterInfo] = _registry()


def orbit_parameter(
    name: str,
    state: ArrayLike,
    mu: float | None = None,
    *,
    radius: float | None = None,
    flattening: float = 0.0,
    sun_unit: ArrayLike | None = None,
) -> NDArray[np.float64] | float:
    """Value of the GMAT orbit parameter ``name`` for ``state`` ``(6,)`` or ``(k, 6)``.

    The caller expresses ``state`` relative to the right origin and axes (see
    :class:`ParameterInfo`); ``mu`` (km^3/s^2), ``radius`` (km), ``flattening`` and ``sun_unit``
    (unit vector body->Sun, ``(3,)`` or ``(k, 3)``) are required when the parameter needs them.

    Raises
    ------
    KeyError
        Unknown parameter name.
    ElementsError
        A Keplerian quantity of a parabolic or singular orbit.
    ValueError
        A required argument is missing.
    """
    info = ORBIT_PARAMETERS[name]
    s, scalar = _states(state)
    if info.needs_mu:
        mu = _check_mu(mu if mu is not None else float("nan"))
    if info.needs_shape and radius is None:
        raise ValueError(f"{name} needs the body radius")
    if info.needs_sun and sun_unit is None:
        raise ValueError(f"{name} needs the body-to-Sun unit vector")
    val = np.asarray(info.func(s, mu, radius, flattening, sun_unit), dtype=float)
    return _out(val, scalar)
