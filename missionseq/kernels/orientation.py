"""Body orientation for the force kernels: Earth and Moon rotation matrices from tables, in numba.

Kernels (``@njit(cache=True)``, contract with ``missionseq.kernels.rhs``)
------------------------------------------------------------------------
``earth_rotation(coef, t0, seg_len, leap_t, tt_minus_utc, t_tdb, out_R, out_Rdot) -> None``
    ICRF -> Earth body-fixed (ITRF-like) rotation ``R`` (3, 3) and ``dR/dt`` (1/s) at TDB
    seconds past J2000, with ``r_bf = R @ r_icrf``.  Arguments are the fields of an
    :class:`EarthOrientationTable` (``table.kernel_args()``).
``moon_rotation(coef_lib, t0, seg_len, t_tdb, out_R, out_Rdot) -> None``
    ICRF -> Moon principal-axis (PA) frame from the DE421 libration angles, tabulated exactly as
    Chebyshev segments (``DE421Ephemeris.libration_table(...).coef[0]``, or
    :class:`MoonOrientationTable`).

Earth model (documented approximations)
---------------------------------------
IAU 2006/2000A, CIO based, exactly as ``missionseq.frames.earth_fixed_rotation`` (pyerfa):
``R = R3(ERA(UT1)) @ Q(t)``, no polar motion (``xp = yp = 0``) and ``UT1 = UTC``.  ``Q`` (the
celestial-to-intermediate matrix with the tiny TIO locator folded in) varies slowly; its nine
elements are tabulated as Chebyshev series on 1-day segments (degree 13, interpolation error
below 1e-13 rad) from the frames function.  ERA is computed in the kernel from

    UT1 = t_tdb - (TDB - TT)(t) - (TT - UTC)

where ``TDB - TT`` (periodic, 1.7 ms) is tabulated with ``Q`` and ``TT - UTC = 32.184 s +
(TAI - UTC)`` is piecewise constant: the table stores its value and the TDB epoch of every
leap second inside the span (``leap_t``, ``tt_minus_utc``; the project's leap-second table).
UT1 = UTC therefore jumps by 1 s at a leap second, as UTC does.  ``Rdot`` is exact for this
model (ERA rate plus the derivative of the ``Q`` series).

Moon model
----------
GMAT's default ``LunaFixed`` axes come from the DE file's lunar librations (Euler 3-1-3 angles
``phi, theta, psi``): ``R = R3(psi) R1(theta) R3(phi)``, the lunar principal-axis frame of the
ephemeris.  LP165P is expressed in a principal-axis frame (its ``C21, S21`` are ~1e-9, where
the mean-Earth frame would give ~1e-8; see ``docs/dynamics_forces.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from missionseq.kernels.chebyshev import cheb_posvel

__all__ = [
    "EarthOrientationTable",
    "MoonOrientationTable",
    "earth_rotation",
    "moon_rotation",
    "earth_rotation_angle",
    "EARTH_SEG_LEN",
    "EARTH_NCOEF",
]

DAY = 86400.0
TWO_PI = 2.0 * math.pi
#: d(ERA)/d(UT1), rad/s (IERS Conventions 2010, eq. 5.15).
_ERA_RATE = TWO_PI * 1.00273781191135448 / DAY
#: Segment length (s) and number of Chebyshev coefficients of the Earth table.
EARTH_SEG_LEN = DAY
EARTH_NCOEF = 14
#: UTC has integer TAI - UTC only from 1972-01-01 (MJD 41317).
_MJD_1972 = 41317
_MJD_J2000 = 51544.5


@njit(cache=True)
def earth_rotation_angle(ut1_s):
    """Earth rotation angle (rad, in [0, 2 pi)) at UT1 seconds past 2000-01-01 12:00 UT1 (erfa.era00)."""
    tu = ut1_s / DAY
    f = (ut1_s - DAY * math.floor(tu)) / DAY
    era = TWO_PI * (f + 0.7790572732640 + 0.00273781191135448 * tu)
    return era - TWO_PI * math.floor(era / TWO_PI)


@njit(cache=True)
def earth_rotation(coef, t0, seg_len, leap_t, tt_minus_utc, t_tdb, out_R, out_Rdot):
    """ICRF -> Earth-fixed rotation and its time derivative from an :class:`EarthOrientationTable`.

    Parameters
    ----------
    coef : float64[4, nseg, 3, ncoef]
        ``coef[i]`` row ``i`` of ``Q`` (i < 3); ``coef[3, :, 0]`` is TDB - TT (s).
    t0, seg_len : float
        Table start (TDB s past J2000) and segment length (s).
    leap_t : float64[k]
        TDB epochs from which each ``tt_minus_utc`` value applies (``leap_t[0] <= t0``).
    tt_minus_utc : float64[k]
        TT - UTC (s).
    t_tdb : float
        Epoch, TDB s past J2000 (clamped to the table's segments).
    out_R, out_Rdot : float64[3, 3]
        Output ``R`` and ``dR/dt`` (1/s).
    """
    q = np.empty((3, 3))
    qd = np.empty((3, 3))
    for i in range(3):
        cheb_posvel(coef[i], t0, seg_len, t_tdb, q[i], qd[i])
    tmp = np.empty(3)
    tmpd = np.empty(3)
    cheb_posvel(coef[3], t0, seg_len, t_tdb, tmp, tmpd)
    k = 0
    for j in range(leap_t.shape[0]):
        if leap_t[j] <= t_tdb:
            k = j
    ut1 = t_tdb - tmp[0] - tt_minus_utc[k]
    era = earth_rotation_angle(ut1)
    w = _ERA_RATE * (1.0 - tmpd[0])
    c = math.cos(era)
    s = math.sin(era)
    for j in range(3):
        out_R[0, j] = c * q[0, j] + s * q[1, j]
        out_R[1, j] = -s * q[0, j] + c * q[1, j]
        out_R[2, j] = q[2, j]
        out_Rdot[0, j] = w * (-s * q[0, j] + c * q[1, j]) + c * qd[0, j] + s * qd[1, j]
        out_Rdot[1, j] = w * (-c * q[0, j] - s * q[1, j]) - s * qd[0, j] + c * qd[1, j]
        out_Rdot[2, j] = qd[2, j]


@njit(cache=True)
def moon_rotation(coef_lib, t0, seg_len, t_tdb, out_R, out_Rdot):
    """ICRF -> Moon PA rotation ``R3(psi) R1(theta) R3(phi)`` and ``dR/dt`` from libration series.

    Parameters
    ----------
    coef_lib : float64[nseg, 3, ncoef]
        Chebyshev series of (phi, theta, psi) in rad (``libration_table(...).coef[0]``).
    t0, seg_len : float
        Table start (TDB s past J2000) and segment length (s).
    t_tdb : float
        Epoch, TDB s past J2000.
    out_R, out_Rdot : float64[3, 3]
        Output ``R`` and ``dR/dt`` (1/s).
    """
    ang = np.empty(3)
    rate = np.empty(3)
    cheb_posvel(coef_lib, t0, seg_len, t_tdb, ang, rate)
    cf = math.cos(ang[0])
    sf = math.sin(ang[0])
    ct = math.cos(ang[1])
    st = math.sin(ang[1])
    cp = math.cos(ang[2])
    sp = math.sin(ang[2])
    df = rate[0]
    dt = rate[1]
    dp = rate[2]
    # R = R3(psi) R1(theta) R3(phi) written out
    out_R[0, 0] = cp * cf - sp * ct * sf
    out_R[0, 1] = cp * sf + sp * ct * cf
    out_R[0, 2] = sp * st
    out_R[1, 0] = -sp * cf - cp * ct * sf
    out_R[1, 1] = -sp * sf + cp * ct * cf
    out_R[1, 2] = cp * st
    out_R[2, 0] = st * sf
    out_R[2, 1] = -st * cf
    out_R[2, 2] = ct
    # time derivative, term by term (chain rule in phi, theta, psi)
    out_Rdot[0, 0] = dp * (-sp * cf - cp * ct * sf) + dt * (sp * st * sf) + df * (-cp * sf - sp * ct * cf)
    out_Rdot[0, 1] = dp * (-sp * sf + cp * ct * cf) + dt * (-sp * st * cf) + df * (cp * cf - sp * ct * sf)
    out_Rdot[0, 2] = dp * (cp * st) + dt * (sp * ct)
    out_Rdot[1, 0] = dp * (-cp * cf + sp * ct * sf) + dt * (cp * st * sf) + df * (sp * sf - cp * ct * cf)
    out_Rdot[1, 1] = dp * (-cp * sf - sp * ct * cf) + dt * (-cp * st * cf) + df * (-sp * cf - cp * ct * sf)
    out_Rdot[1, 2] = dp * (-sp * st) + dt * (cp * ct)
    out_Rdot[2, 0] = dt * (ct * sf) + df * (st * cf)
    out_Rdot[2, 1] = dt * (-ct * cf) + df * (st * sf)
    out_Rdot[2, 2] = -dt * st


def _cheb_fit_nodes(ncoef: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev points of the first kind on [-1, 1] and the matrix mapping values to coefficients."""
    j = np.arange(ncoef)
    x = np.cos(np.pi * (j + 0.5) / ncoef)
    T = np.cos(np.outer(np.arange(ncoef), np.pi * (j + 0.5) / ncoef))  # T_k(x_j)
    M = 2.0 / ncoef * T
    M[0] *= 0.5
    return x, M


@dataclass(frozen=True)
class EarthOrientationTable:
    """Tabulated Earth orientation for :func:`earth_rotation` (see the module docstring).

    Attributes
    ----------
    t0, seg_len : float
        First segment start (TDB s past J2000) and segment length (s).
    coef : float64[4, nseg, 3, ncoef]
        Rows of ``Q`` (dimensionless) and, in ``coef[3, :, 0]``, TDB - TT (s).
    leap_t, tt_minus_utc : float64[k]
        Leap-second steps inside the span (TDB s) and TT - UTC from each (s).
    t_start, t_end : float
        Span requested (TDB s).
    """

    t0: float
    seg_len: float
    coef: np.ndarray = field(repr=False)
    leap_t: np.ndarray = field(repr=False)
    tt_minus_utc: np.ndarray = field(repr=False)
    t_start: float
    t_end: float

    def kernel_args(self) -> tuple:
        """``(coef, t0, seg_len, leap_t, tt_minus_utc)`` for :func:`earth_rotation`."""
        return self.coef, self.t0, self.seg_len, self.leap_t, self.tt_minus_utc

    def rotation(self, t_tdb: float) -> tuple[np.ndarray, np.ndarray]:
        """``(R, Rdot)`` at one epoch through the kernel (convenience for tests and Python code)."""
        R = np.empty((3, 3))
        Rd = np.empty((3, 3))
        earth_rotation(*self.kernel_args(), float(t_tdb), R, Rd)
        return R, Rd

    @classmethod
    def build(cls, t_start: float, t_end: float, ncoef: int = EARTH_NCOEF) -> "EarthOrientationTable":
        """Tabulate ``[t_start, t_end]`` (TDB s past J2000) on whole-day segments.

        Uses ``missionseq.frames.earth_fixed_rotation`` (pyerfa, IAU 2006/2000A) at Chebyshev
        nodes and the project's leap-second table; the span must lie after 1972-01-01.
        """
        from missionseq.frames import orientation as frames_orientation
        from missionseq.time import default_leap_seconds, tdb_minus_tt

        if not t_end >= t_start:
            raise ValueError(f"t_end must be >= t_start (got {t_start}, {t_end})")
        t0 = math.floor(t_start / DAY) * DAY
        nseg = int(math.floor((t_end - t0) / DAY)) + 1
        leap = default_leap_seconds()
        mjd0 = int(math.floor(_MJD_J2000 + t0 / DAY)) - 1
        mjd1 = int(math.ceil(_MJD_J2000 + (t0 + nseg * DAY) / DAY)) + 1
        if mjd0 < _MJD_1972:
            raise ValueError("EarthOrientationTable needs epochs after 1972-01-01 (integer TAI - UTC)")
        days = np.arange(mjd0, mjd1 + 1)
        dat = np.asarray(leap.tai_minus_utc(days, 0.0), dtype=float)
        steps = [0] + [i for i in range(1, len(days)) if dat[i] != dat[i - 1]]
        leap_t = []
        for i in steps:
            tt = (days[i] - _MJD_J2000) * DAY + 32.184 + dat[i]
            leap_t.append(tt + float(tdb_minus_tt(tt)))
        leap_t_arr = np.array(leap_t)
        leap_t_arr[0] = -np.inf
        ttmu = 32.184 + dat[steps]

        x, M = _cheb_fit_nodes(ncoef)
        tn = (t0 + (np.arange(nseg)[:, None] + 0.5 * (x[None, :] + 1.0)) * DAY).ravel()
        R, _ = frames_orientation.earth_fixed_rotation(tn)
        dtdb = np.asarray(tdb_minus_tt(tn), dtype=float)
        k = np.searchsorted(leap_t_arr, tn, side="right") - 1
        ut1 = tn - dtdb - ttmu[k]
        era = np.array([earth_rotation_angle(u) for u in ut1])
        c, s = np.cos(era), np.sin(era)
        # Q = R3(era)^T R
        Q = np.empty_like(R)
        Q[:, 0] = c[:, None] * R[:, 0] - s[:, None] * R[:, 1]
        Q[:, 1] = s[:, None] * R[:, 0] + c[:, None] * R[:, 1]
        Q[:, 2] = R[:, 2]
        vals = np.zeros((nseg, ncoef, 4, 3))
        vals[..., :3, :] = Q.reshape(nseg, ncoef, 3, 3)
        vals[..., 3, 0] = dtdb.reshape(nseg, ncoef)
        coef = np.einsum("kj,sjbc->bsck", M, vals)
        coef = np.ascontiguousarray(coef)
        for a in (coef, leap_t_arr, ttmu):
            a.setflags(write=False)
        return cls(float(t0), DAY, coef, leap_t_arr, np.ascontiguousarray(ttmu), float(t_start), float(t_end))


@dataclass(frozen=True)
class MoonOrientationTable:
    """DE421 lunar librations as exact Chebyshev segments, for :func:`moon_rotation`.

    Attributes
    ----------
    t0, seg_len : float
        TDB s past J2000 and s (DE421: 8-day libration intervals).
    coef : float64[nseg, 3, ncoef]
        Series of (phi, theta, psi), rad.
    """

    t0: float
    seg_len: float
    coef: np.ndarray = field(repr=False)

    def kernel_args(self) -> tuple:
        """``(coef, t0, seg_len)`` for :func:`moon_rotation`."""
        return self.coef, self.t0, self.seg_len

    def rotation(self, t_tdb: float) -> tuple[np.ndarray, np.ndarray]:
        """``(R, Rdot)`` at one epoch through the kernel."""
        R = np.empty((3, 3))
        Rd = np.empty((3, 3))
        moon_rotation(*self.kernel_args(), float(t_tdb), R, Rd)
        return R, Rd

    @classmethod
    def build(cls, t_start: float, t_end: float, ephem) -> "MoonOrientationTable":
        """From ``ephem.libration_table(t_start, t_end)`` (``missionseq.ephem.DE421Ephemeris``)."""
        table = ephem.libration_table(t_start, t_end)
        return cls(float(table.t0), float(table.seg_len), np.ascontiguousarray(table.coef[0]))



@dataclass(frozen=True)
class IAUOrientationTable(MoonOrientationTable):
    """A body's linear IAU rotation (GMAT's default planetary orientation, ``GmatDefaults.hpp``:
    pole ``alpha0 + a1 T``, ``delta0 + d1 T``, prime meridian ``W0 + w1 d``) as Chebyshev
    segments of the Euler angles ``(90 deg + alpha0, 90 deg - delta0, W)`` that
    :func:`moon_rotation` turns into ``R3(W) R1(90 - delta0) R3(90 + alpha0)`` (the layout of
    :class:`MoonOrientationTable`). The angles are linear in time, so two coefficients per
    segment hold them exactly.
    """

    @classmethod
    def build(cls, params: tuple[float, float, float, float, float, float], t_start: float, t_end: float,
              seg_len: float = 8.0 * 86400.0) -> "IAUOrientationTable":
        """``params`` = (alpha0 deg, d alpha/dT deg/century, delta0 deg, d delta/dT deg/century,
        W0 deg, dW/dd deg/day), T in Julian centuries and d in days of TDB past J2000."""
        a0, a1, d0, d1, w0, w1 = params
        deg, century, day = math.pi / 180.0, 36525.0 * 86400.0, 86400.0
        nseg = max(1, int(math.ceil((t_end - t_start) / seg_len)))
        coef = np.zeros((nseg, 3, 2))
        slopes = np.array([a1 / century, -d1 / century, w1 / day]) * deg  # rad/s of (phi, theta, psi)
        for i in range(nseg):
            mid = t_start + (i + 0.5) * seg_len
            coef[i, 0, 0] = math.pi / 2 + (a0 + a1 * mid / century) * deg
            coef[i, 1, 0] = math.pi / 2 - (d0 + d1 * mid / century) * deg
            coef[i, 2, 0] = (w0 + w1 * mid / day) * deg
            coef[i, :, 1] = slopes * seg_len / 2.0
        return cls(float(t_start), float(seg_len), np.ascontiguousarray(coef))
