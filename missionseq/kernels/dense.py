"""Compiled twin of :func:`missionseq.propagation.dense.hermite_states` for one epoch.

Event location evaluates the quintic Hermite interpolant of a step at one epoch at a time (the
root finder's iterates). :func:`hermite_into` computes the same values as the numpy function,
bit for bit: the same operations in the same order (the numpy version's ``einsum`` sums the six
terms in index order), without contraction into fused multiply-adds
(``tests/propagation/test_dense_kernel.py`` compares them).
"""
from __future__ import annotations

from numba import njit

__all__ = ["hermite_into"]


@njit(cache=True)
def hermite_into(t0, y0, f0, t1, y1, f1, tq, nsc, nd, out):
    """Interpolated position, velocity, mass of each spacecraft at ``tq`` in ``[t0, t1]``.

    ``y0, f0, y1, f1`` are the stacked states and derivatives (nsc*nd,) at the step ends;
    ``out`` (nsc, >= 7) receives columns 0..6 (other columns untouched).
    """
    h = t1 - t0
    s = (tq - t0) / h
    s2 = s * s
    s3 = s * s * s
    s4 = s3 * s
    s5 = s3 * s * s
    H0 = 1 - 10 * s3 + 15 * s4 - 6 * s5
    H1 = s - 6 * s3 + 8 * s4 - 3 * s5
    H2 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5
    H3 = 10 * s3 - 15 * s4 + 6 * s5
    H4 = -4 * s3 + 7 * s4 - 3 * s5
    H5 = 0.5 * s3 - s4 + 0.5 * s5
    D0 = (-30 * s2 + 60 * s3 - 30 * s4) / h
    D1 = (1 - 18 * s2 + 32 * s3 - 15 * s4) / h
    D2 = (s - 4.5 * s2 + 6 * s3 - 2.5 * s4) / h
    D3 = (30 * s2 - 60 * s3 + 30 * s4) / h
    D4 = (-12 * s2 + 28 * s3 - 15 * s4) / h
    D5 = (1.5 * s2 - 4 * s3 + 2.5 * s4) / h
    hh = h * h
    for sc in range(nsc):
        o = sc * nd
        for i in range(3):
            c0 = y0[o + i]
            c1 = h * y0[o + 3 + i]
            c2 = hh * f0[o + 3 + i]
            c3 = y1[o + i]
            c4 = h * y1[o + 3 + i]
            c5 = hh * f1[o + 3 + i]
            out[sc, i] = H0 * c0 + H1 * c1 + H2 * c2 + H3 * c3 + H4 * c4 + H5 * c5
            out[sc, 3 + i] = D0 * c0 + D1 * c1 + D2 * c2 + D3 * c3 + D4 * c4 + D5 * c5
        out[sc, 6] = y0[o + 6] + s * (y1[o + 6] - y0[o + 6])
