"""Spherical-harmonic gravity: acceleration and its gradient (numba leaf kernels).

All functions are ``@njit(cache=True)`` and take plain floats and float64 arrays.

Public kernels (signatures are a contract with ``missionseq.kernels.rhs``)
------------------------------------------------------------------------
``harmonic_accel(r_bf, mu, R, C, S, degree, order, out_a, out_dadr, want_partials) -> None``
    Acceleration of the **non-central part** of the field (degrees ``2..degree``, orders
    ``0..min(n, order)``; the central ``mu/r^2`` term and degree 1 are *excluded* -- add the
    point-mass term separately) in **body-fixed axes**, km/s^2, written to ``out_a`` (3,).
    If ``want_partials`` the gradient ``d a / d r_bf`` (3, 3), 1/s^2, of the same terms is
    written to ``out_dadr`` (symmetric); otherwise ``out_dadr`` is left untouched.
``harmonic_potential(r_bf, mu, R, C, S, degree, order) -> float``
    Non-central potential ``U - mu/r``, km^2/s^2 (``a = +grad U``).

Inputs: ``r_bf`` (3,) km body-fixed; ``mu`` km^3/s^2; ``R`` reference radius km; ``C``, ``S``
fully normalized coefficients (geodesy normalization, as in GMAT ``.cof`` files), indexed
``[n, m]``, at least ``(degree+1, order+1)``.  Rotating the result to inertial axes
(``a_i = R^T a_bf``, ``G_i = R^T G_bf R``) is the caller's job.

Method
------
Cunningham's solid-harmonic recursion in normalized form (Montenbruck & Gill 2000, sect. 3.2,
eqs. 3.29-3.33, rewritten for normalized ``Vbar_nm = N_nm V_nm``, ``Wbar_nm = N_nm W_nm``),
column-wise in ``n`` for each order, which is stable for the degrees used here.  Derivatives use
the exact solid-harmonic identities ``dE_nm/dz = -(n-m+1) E_{n+1,m}``,
``dE_nm/dx = (-E_{n+1,m+1} + (n-m+2)(n-m+1) E_{n+1,m-1})/2``,
``dE_nm/dy = i (E_{n+1,m+1} + (n-m+2)(n-m+1) E_{n+1,m-1})/2`` (``E = V + iW``, lengths in units
of ``R``), applied once for the acceleration and twice for the gradient (analytic, needs
``V, W`` to degree ``degree + 2``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["harmonic_accel", "harmonic_potential", "solid_harmonics", "MAX_DEGREE"]

# Read-only tables of sqrt(k) and 1/sqrt(k) (frozen into the compiled code as constants): every
# recursion and derivative factor is a product of these, so the kernels need no sqrt/division.
_NSQ = 1024
_SQ = np.sqrt(np.arange(_NSQ, dtype=np.float64))
_ISQ = np.zeros(_NSQ)
_ISQ[1:] = 1.0 / _SQ[1:]
_SQRT_HALF = math.sqrt(0.5)
_SQRT_TWO = math.sqrt(2.0)

#: Highest degree the kernels accept (factor tables); larger requests are truncated.
MAX_DEGREE = (_NSQ - 8) // 2 - 2


@njit(cache=True)
def solid_harmonics(r_bf, R, nmax, mmax, V, W):
    """Fill normalized solid harmonics ``Vbar_nm``, ``Wbar_nm`` for ``n <= nmax``, ``m <= min(n, mmax)``.

    Parameters
    ----------
    r_bf : float64[3]
        Position, body-fixed, km.
    R : float
        Reference radius, km.
    nmax, mmax : int
        Highest degree and order to fill.
    V, W : float64[:, :]
        Output, at least ``(nmax+1, nmax+1)``; ``Vbar_00 = R/r``.
    """
    x = r_bf[0]
    y = r_bf[1]
    z = r_bf[2]
    r2 = x * x + y * y + z * z
    x0 = x * R / r2
    y0 = y * R / r2
    z0 = z * R / r2
    rho2 = R * R / r2
    V[0, 0] = R / math.sqrt(r2)
    W[0, 0] = 0.0
    for m in range(0, min(mmax, nmax) + 1):
        if m > 0:
            cm = _SQ[3] if m == 1 else _SQ[2 * m + 1] * _ISQ[2 * m]
            vp = V[m - 1, m - 1]
            wp = W[m - 1, m - 1]
            V[m, m] = cm * (x0 * vp - y0 * wp)
            W[m, m] = cm * (x0 * wp + y0 * vp)
        if m + 1 <= nmax:
            a = _SQ[2 * m + 3]
            V[m + 1, m] = a * z0 * V[m, m]
            W[m + 1, m] = a * z0 * W[m, m]
        for n in range(m + 2, nmax + 1):
            q = _SQ[2 * n + 1] * _ISQ[n + m] * _ISQ[n - m]
            a = q * _SQ[2 * n - 1]
            b = q * _SQ[n + m - 1] * _SQ[n - m - 1] * _ISQ[2 * n - 3]
            V[n, m] = a * z0 * V[n - 1, m] - b * rho2 * V[n - 2, m]
            W[n, m] = a * z0 * W[n - 1, m] - b * rho2 * W[n - 2, m]


@njit(cache=True)
def _fz(n, m):
    """Factor of ``Ebar_{n+1,m}`` in ``d Ebar_nm / dz``."""
    return -_SQ[2 * n + 1] * _SQ[n + m + 1] * _SQ[n - m + 1] * _ISQ[2 * n + 3]


@njit(cache=True)
def _fr1(n):
    """Factor of ``Vbar_{n+1,1}`` in ``-d Vbar_n0 / dx``."""
    return _SQRT_HALF * _SQ[2 * n + 1] * _SQ[n + 1] * _SQ[n + 2] * _ISQ[2 * n + 3]


@njit(cache=True)
def _fpm(n, m):
    """Factors (rho_plus, rho_minus) of ``Ebar_{n+1,m+1}``, ``Ebar_{n+1,m-1}`` for ``m >= 1``."""
    q = _SQ[2 * n + 1] * _ISQ[2 * n + 3]
    rp = q * _SQ[n + m + 1] * _SQ[n + m + 2]
    rm = q * _SQ[n - m + 2] * _SQ[n - m + 1]
    if m == 1:
        rm *= _SQRT_TWO
    return rp, rm


@njit(cache=True)
def _d1(axis, n, m, vm, wm, v0, w0, vp, wp):
    """``d Ebar_nm / d xi_axis`` (xi = r / R) as (real, imag); axis 0=x, 1=y, 2=z.

    ``(vm, wm)``, ``(v0, w0)``, ``(vp, wp)`` are ``Ebar_{n+1, m-1}``, ``Ebar_{n+1, m}``,
    ``Ebar_{n+1, m+1}`` (the first is unused for ``m = 0``).
    """
    if axis == 2:
        f = _fz(n, m)
        return f * v0, f * w0
    if m == 0:
        r1 = _fr1(n)
        if axis == 0:
            return -r1 * vp, 0.0
        return -r1 * wp, 0.0
    rp, rm = _fpm(n, m)
    if axis == 0:
        return 0.5 * (-rp * vp + rm * vm), 0.5 * (-rp * wp + rm * wm)
    return -0.5 * (rp * wp + rm * wm), 0.5 * (rp * vp + rm * vm)


@njit(cache=True)
def harmonic_accel(r_bf, mu, R, C, S, degree, order, out_a, out_dadr, want_partials):
    """Non-central spherical-harmonic acceleration (and gradient) in body-fixed axes.

    Parameters
    ----------
    r_bf : float64[3]
        Position in body-fixed axes, km.
    mu : float
        km^3/s^2.
    R : float
        Reference radius of the coefficients, km.
    C, S : float64[:, :]
        Fully normalized coefficients ``[n, m]``.
    degree, order : int
        Truncation; degrees ``2..degree`` and orders ``0..min(n, order)`` are summed
        (``degree`` is capped at ``MAX_DEGREE`` and at ``C.shape[0] - 1``).
    out_a : float64[3]
        Output acceleration, km/s^2 (central term excluded).
    out_dadr : float64[3, 3]
        Output gradient ``d a / d r``, 1/s^2 (written only if ``want_partials``).
    want_partials : bool
        Compute the gradient as well.
    """
    N = min(degree, C.shape[0] - 1, MAX_DEGREE)
    M = min(order, N)
    out_a[0] = 0.0
    out_a[1] = 0.0
    out_a[2] = 0.0
    if want_partials:
        for i in range(3):
            for j in range(3):
                out_dadr[i, j] = 0.0
    if N < 2:
        return
    extra = 2 if want_partials else 1
    nmax = N + extra
    V = np.zeros((nmax + 1, nmax + 2))
    W = np.zeros((nmax + 1, nmax + 2))
    solid_harmonics(r_bf, R, nmax, M + extra, V, W)
    ax = 0.0
    ay = 0.0
    az = 0.0
    gxx = 0.0
    gxy = 0.0
    gxz = 0.0
    gyy = 0.0
    gyz = 0.0
    gzz = 0.0
    for n in range(2, N + 1):
        for m in range(0, min(n, M) + 1):
            c = C[n, m]
            s = S[n, m]
            if c == 0.0 and s == 0.0:
                continue
            n1 = n + 1
            vm = V[n1, m - 1] if m > 0 else 0.0
            wm = W[n1, m - 1] if m > 0 else 0.0
            v0 = V[n1, m]
            w0 = W[n1, m]
            vp = V[n1, m + 1]
            wp = W[n1, m + 1]
            p, q = _d1(0, n, m, vm, wm, v0, w0, vp, wp)
            ax += c * p + s * q
            p, q = _d1(1, n, m, vm, wm, v0, w0, vp, wp)
            ay += c * p + s * q
            p, q = _d1(2, n, m, vm, wm, v0, w0, vp, wp)
            az += c * p + s * q
            if want_partials:
                n2 = n + 2
                v_2 = V[n2, m - 2] if m > 1 else 0.0
                w_2 = W[n2, m - 2] if m > 1 else 0.0
                v_1 = V[n2, m - 1] if m > 0 else 0.0
                w_1 = W[n2, m - 1] if m > 0 else 0.0
                v_0 = V[n2, m]
                w_0 = W[n2, m]
                v1 = V[n2, m + 1]
                w1 = W[n2, m + 1]
                v2 = V[n2, m + 2]
                w2 = W[n2, m + 2]
                # first derivatives of the degree-(n+1) harmonics this term differentiates to
                pz, qz = _d1(2, n1, m, v_1, w_1, v_0, w_0, v1, w1)  # d/dz E_{n+1,m}
                px, qx = _d1(0, n1, m, v_1, w_1, v_0, w_0, v1, w1)  # d/dx E_{n+1,m}
                py, qy = _d1(1, n1, m, v_1, w_1, v_0, w_0, v1, w1)  # d/dy E_{n+1,m}
                fz = _fz(n, m)
                gzz += fz * (c * pz + s * qz)
                gxz += fz * (c * px + s * qx)
                gyz += fz * (c * py + s * qy)
                # d/dx E_{n+1,m+1} and d/dy E_{n+1,m+1}
                pxp, qxp = _d1(0, n1, m + 1, v_0, w_0, v1, w1, v2, w2)
                pyp, qyp = _d1(1, n1, m + 1, v_0, w_0, v1, w1, v2, w2)
                if m == 0:
                    r1 = _fr1(n)
                    # d/dx E_n0 = -r1 Re E_{n+1,1};  d/dy E_n0 = -r1 Im E_{n+1,1}
                    gxx += -r1 * c * pxp
                    gxy += -r1 * c * qxp
                    gyy += -r1 * c * qyp
                else:
                    rp, rm = _fpm(n, m)
                    pxm, qxm = _d1(0, n1, m - 1, v_2, w_2, v_1, w_1, v_0, w_0)
                    pym, qym = _d1(1, n1, m - 1, v_2, w_2, v_1, w_1, v_0, w_0)
                    # d/dx E_nm = (-rp E_{n+1,m+1} + rm E_{n+1,m-1}) / 2
                    gxx += 0.5 * (c * (-rp * pxp + rm * pxm) + s * (-rp * qxp + rm * qxm))
                    # d/dy E_nm = i (rp E_{n+1,m+1} + rm E_{n+1,m-1}) / 2, then d/dx resp. d/dy
                    gxy += 0.5 * (c * -(rp * qxp + rm * qxm) + s * (rp * pxp + rm * pxm))
                    gyy += 0.5 * (c * -(rp * qyp + rm * qym) + s * (rp * pyp + rm * pym))
    fa = mu / (R * R)
    out_a[0] = fa * ax
    out_a[1] = fa * ay
    out_a[2] = fa * az
    if want_partials:
        fg = fa / R
        out_dadr[0, 0] = fg * gxx
        out_dadr[0, 1] = fg * gxy
        out_dadr[1, 0] = fg * gxy
        out_dadr[0, 2] = fg * gxz
        out_dadr[2, 0] = fg * gxz
        out_dadr[1, 1] = fg * gyy
        out_dadr[1, 2] = fg * gyz
        out_dadr[2, 1] = fg * gyz
        out_dadr[2, 2] = fg * gzz


@njit(cache=True)
def harmonic_potential(r_bf, mu, R, C, S, degree, order):
    """Non-central potential (degrees ``2..degree``), km^2/s^2, with ``a = +grad U``.

    Parameters are as for :func:`harmonic_accel`.
    """
    N = min(degree, C.shape[0] - 1, MAX_DEGREE)
    M = min(order, N)
    if N < 2:
        return 0.0
    V = np.empty((N + 1, N + 1))
    W = np.empty((N + 1, N + 1))
    solid_harmonics(r_bf, R, N, M, V, W)
    u = 0.0
    for n in range(2, N + 1):
        for m in range(0, min(n, M) + 1):
            u += C[n, m] * V[n, m] + S[n, m] * W[n, m]
    return mu / R * u
