"""Chebyshev ephemeris evaluation used by the right-hand side.

The contract (``notes/DYNAMICS_CONTRACTS.md``) puts ``cheb_posvel`` in
:mod:`missionseq.kernels.chebyshev` (owned by the time/ephemeris work). This module re-exports it
when it exists and otherwise provides an implementation of the same signature, so the equations of
motion can be built and tested before that module lands. Only one of the two is ever used.
"""
from __future__ import annotations

import numpy as np
from numba import njit

try:  # pragma: no cover - depends on which modules are present
    from missionseq.kernels.chebyshev import cheb_posvel  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover

    @njit(cache=True)
    def cheb_posvel(coef_b, t0, seg_len, t, out_r, out_v):  # noqa: D401
        """Position (km) and velocity (km/s) of one body from its Chebyshev segments.

        Parameters
        ----------
        coef_b : float64[nseg, 3, ncoef]
            Chebyshev coefficients (km) per segment on [-1, 1].
        t0, seg_len : float
            Start of the first segment and common segment length, TDB s.
        t : float
            Epoch, TDB s (the segment index is clamped to the table).
        out_r, out_v : float64[3]
            Filled with the position and velocity.
        """
        nseg = coef_b.shape[0]
        ncoef = coef_b.shape[2]
        k = int(np.floor((t - t0) / seg_len))
        if k < 0:
            k = 0
        elif k >= nseg:
            k = nseg - 1
        x = 2.0 * (t - t0 - k * seg_len) / seg_len - 1.0
        scale = 2.0 / seg_len
        for i in range(3):
            # Clenshaw for the value and the derivative recurrences together
            tkm1 = 1.0
            tk = x
            dkm1 = 0.0
            dk = 1.0
            p = coef_b[k, i, 0]
            d = 0.0
            if ncoef > 1:
                p += coef_b[k, i, 1] * x
                d += coef_b[k, i, 1]
            for j in range(2, ncoef):
                tn = 2.0 * x * tk - tkm1
                dn = 2.0 * tk + 2.0 * x * dk - dkm1
                p += coef_b[k, i, j] * tn
                d += coef_b[k, i, j] * dn
                tkm1 = tk
                tk = tn
                dkm1 = dk
                dk = dn
            out_r[i] = p
            out_v[i] = d * scale

__all__ = ["cheb_posvel"]
