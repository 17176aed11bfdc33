"""Dense output between accepted steps: the quintic Hermite interpolant of the position using
position, velocity and acceleration at both step ends (velocity from its derivative, mass
linear). Used only to bracket and first-guess event times; event states are then integrated."""
from __future__ import annotations

import numpy as np

__all__ = ["hermite_states"]


def hermite_states(t0: float, y0: np.ndarray, f0: np.ndarray, t1: float, y1: np.ndarray,
                   f1: np.ndarray, tq: np.ndarray, nsc: int, nd: int) -> np.ndarray:
    """Interpolated stacked states at times ``tq`` (k,) inside the step ``[t0, t1]``.

    ``y*``/``f*`` are the stacked states and their derivatives (nsc*nd,) at the ends.
    Returns (k, nsc, 7): position, velocity, mass of each spacecraft.
    """
    h = t1 - t0
    s = (np.asarray(tq, dtype=float) - t0) / h
    s2, s3 = s * s, s * s * s
    s4, s5 = s3 * s, s3 * s * s
    H = np.stack([1 - 10 * s3 + 15 * s4 - 6 * s5, s - 6 * s3 + 8 * s4 - 3 * s5,
                  0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5, 10 * s3 - 15 * s4 + 6 * s5,
                  -4 * s3 + 7 * s4 - 3 * s5, 0.5 * s3 - s4 + 0.5 * s5], axis=1)
    dH = np.stack([-30 * s2 + 60 * s3 - 30 * s4, 1 - 18 * s2 + 32 * s3 - 15 * s4,
                   s - 4.5 * s2 + 6 * s3 - 2.5 * s4, 30 * s2 - 60 * s3 + 30 * s4,
                   -12 * s2 + 28 * s3 - 15 * s4, 1.5 * s2 - 4 * s3 + 2.5 * s4], axis=1) / h
    Y0 = y0.reshape(nsc, nd)
    Y1 = y1.reshape(nsc, nd)
    F0 = f0.reshape(nsc, nd)
    F1 = f1.reshape(nsc, nd)
    coef = np.stack([Y0[:, 0:3], h * Y0[:, 3:6], h * h * F0[:, 3:6],
                     Y1[:, 0:3], h * Y1[:, 3:6], h * h * F1[:, 3:6]], axis=0)  # (6, nsc, 3)
    out = np.empty((len(s), nsc, 7))
    out[:, :, 0:3] = np.einsum("kj,jsi->ksi", H, coef)
    out[:, :, 3:6] = np.einsum("kj,jsi->ksi", dH, coef)
    out[:, :, 6] = Y0[None, :, 6] + s[:, None] * (Y1[None, :, 6] - Y0[None, :, 6])
    return out
