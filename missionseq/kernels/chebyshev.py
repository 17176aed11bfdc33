"""Chebyshev-segment evaluation: numba kernels and a vectorized numpy twin.

A table (see :class:`missionseq.ephem.ChebTable`) holds, per body, ``coef_b[nseg, 3, ncoef]``:
the Chebyshev T_k coefficients [km] of each position component on consecutive segments of
length ``seg_len`` [s] starting at ``t0`` [TDB s past J2000]. On segment ``i`` the normalised time
is ``u = 2 (t - t0 - i seg_len) / seg_len - 1`` in [-1, 1], and

    r(t) = sum_k c_k T_k(u),    v(t) = (2 / seg_len) sum_k c_k T_k'(u).

Both are evaluated with the Clenshaw recurrence (and its derivative), all three axes in one
pass. The segment-local time is formed as ``t - (t0 + i seg_len)`` with ``t0 + i seg_len`` an
exact float, so precision does not degrade far from J2000.

The kernels raise nothing: a ``t`` outside the table is evaluated on the first/last segment
(extrapolation); callers guarantee the span (the Python-level ``ChebTable`` checks it).
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["cheb_posvel", "cheb_posvel_all", "cheb_eval_rows", "cheb_eval_np", "segment_local"]


@njit(cache=True, inline="always")
def _segment(nseg: int, t0: float, seg_len: float, t: float):
    i = int(np.floor((t - t0) / seg_len))
    if i < 0:
        i = 0
    elif i > nseg - 1:
        i = nseg - 1
    local = t - (t0 + i * seg_len)
    return i, 2.0 * local / seg_len - 1.0


@njit(cache=True, inline="always")
def _clenshaw3(c, u, deriv):
    """Clenshaw sums of the three rows of ``c[3, n]`` at ``u``, and d/du when ``deriv``."""
    two_u = 2.0 * u
    bx1 = by1 = bz1 = 0.0
    bx2 = by2 = bz2 = 0.0
    dx1 = dy1 = dz1 = 0.0
    dx2 = dy2 = dz2 = 0.0
    for k in range(c.shape[1] - 1, 0, -1):
        if deriv:
            dx0 = 2.0 * bx1 + two_u * dx1 - dx2
            dy0 = 2.0 * by1 + two_u * dy1 - dy2
            dz0 = 2.0 * bz1 + two_u * dz1 - dz2
            dx2, dy2, dz2 = dx1, dy1, dz1
            dx1, dy1, dz1 = dx0, dy0, dz0
        bx0 = two_u * bx1 - bx2 + c[0, k]
        by0 = two_u * by1 - by2 + c[1, k]
        bz0 = two_u * bz1 - bz2 + c[2, k]
        bx2, by2, bz2 = bx1, by1, bz1
        bx1, by1, bz1 = bx0, by0, bz0
    return (u * bx1 - bx2 + c[0, 0], u * by1 - by2 + c[1, 0], u * bz1 - bz2 + c[2, 0],
            bx1 + u * dx1 - dx2, by1 + u * dy1 - dy2, bz1 + u * dz1 - dz2)


@njit(cache=True)
def cheb_posvel(coef_b, t0, seg_len, t, out_r, out_v):
    """Position [km] and velocity [km/s] of one body at TDB ``t`` [s past J2000].

    Parameters
    ----------
    coef_b : float64[nseg, 3, ncoef]
        One body's coefficients (``table.coef[b]``).
    t0, seg_len : float
        Table start [TDB s past J2000] and common segment length [s].
    t : float
        Epoch [TDB s past J2000]; clamped to the table's first/last segment.
    out_r, out_v : float64[3]
        Written in place.
    """
    i, u = _segment(coef_b.shape[0], t0, seg_len, t)
    x, y, z, dx, dy, dz = _clenshaw3(coef_b[i], u, True)
    scale = 2.0 / seg_len
    out_r[0] = x
    out_r[1] = y
    out_r[2] = z
    out_v[0] = dx * scale
    out_v[1] = dy * scale
    out_v[2] = dz * scale


@njit(cache=True)
def cheb_posvel_all(coef, t0, seg_len, t, out_r, out_v):
    """All bodies of a table at once: ``coef[nbody, nseg, 3, ncoef]`` -> ``out_r, out_v[nbody, 3]``."""
    for b in range(coef.shape[0]):
        cheb_posvel(coef[b], t0, seg_len, t, out_r[b], out_v[b])


@njit(cache=True)
def cheb_eval_rows(coef, idx, u, out_f, out_df):
    """:func:`cheb_eval_np` of ``coef[idx[j]]`` (``coef[nseg, 3, ncoef]``) at ``u[j]``, compiled:
    the same operations in the same order (no contraction into fused multiply-adds), so the
    values are those of the numpy twin to the bit. ``out_f, out_df[k, 3]`` written in place."""
    for j in range(idx.shape[0]):
        x, y, z, dx, dy, dz = _clenshaw3(coef[idx[j]], u[j], True)
        out_f[j, 0] = x
        out_f[j, 1] = y
        out_f[j, 2] = z
        out_df[j, 0] = dx
        out_df[j, 1] = dy
        out_df[j, 2] = dz


def segment_local(t, t0: float, seg_len: float, nseg: int):
    """Segment index and normalised time ``u`` for array ``t`` (numpy; indices clamped)."""
    t = np.asarray(t, dtype=np.float64)
    i = np.clip(np.floor((t - t0) / seg_len).astype(np.int64), 0, nseg - 1)
    local = t - (t0 + i * seg_len)
    return i, 2.0 * local / seg_len - 1.0


def cheb_eval_np(c, u):
    """Vectorized Clenshaw: series ``c[..., ncoef]`` at ``u`` (broadcast over leading axes).

    Returns ``(f, df/du)`` with the shape of ``c[..., 0]``.
    """
    c = np.ascontiguousarray(np.moveaxis(np.asarray(c, dtype=np.float64), -1, 0))  # k first
    u = np.asarray(u, dtype=np.float64)
    b1 = np.zeros(np.broadcast_shapes(c.shape[1:], u.shape))
    b2 = np.zeros_like(b1)
    d1 = np.zeros_like(b1)
    d2 = np.zeros_like(b1)
    two_u = 2.0 * u
    for k in range(c.shape[0] - 1, 0, -1):
        d2 = 2.0 * b1 + two_u * d1 - d2          # new d1
        b2 = two_u * b1 - b2 + c[k]               # new b1
        b1, b2 = b2, b1
        d1, d2 = d2, d1
    return u * b1 - b2 + c[0], b1 + u * d1 - d2
