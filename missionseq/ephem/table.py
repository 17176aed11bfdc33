"""Chebyshev tables re-tabulated from an ephemeris, and the exact sub-interval re-expansion.

A Chebyshev series on a source segment ``[a, b]`` restricted to a sub-interval is a polynomial of
the same degree, so it has an exact Chebyshev series on that sub-interval:
:func:`reexpansion_matrix` is that linear map (exact in exact arithmetic; in floats the result
agrees with the source to round-off). Sums of series (Earth = EMB - Moon/(1+EMRAT), body minus
centre) are sums of coefficients. Together this turns DE421 into one common segment grid without
approximation.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from missionseq.ephem.errors import EphemerisRangeError
from missionseq.kernels.chebyshev import cheb_eval_np, segment_local

__all__ = ["ChebTable", "reexpansion_matrix"]


@lru_cache(maxsize=128)
def _reexpansion_cached(ncoef: int, m: int, j: int) -> np.ndarray:
    a = 1.0 / m
    b = (2.0 * j + 1.0 - m) / m
    # columns: Chebyshev-in-u coefficients of T_k(a u + b)
    cols = np.zeros((ncoef, ncoef))
    cols[0, 0] = 1.0
    if ncoef > 1:
        cols[0, 1] = b
        cols[1, 1] = a

    def times_u(c):
        out = np.zeros_like(c)
        out[1] += c[0]
        out[2:] += 0.5 * c[1:-1]
        out[:-1][1:] += 0.5 * c[2:]
        out[0] += 0.5 * c[1]
        return out

    for k in range(1, ncoef - 1):
        prev, cur = cols[:, k - 1], cols[:, k]
        cols[:, k + 1] = 2.0 * (a * times_u(cur) + b * cur) - prev
    cols.setflags(write=False)
    return cols


def reexpansion_matrix(ncoef: int, m: int, j: int) -> np.ndarray:
    """Matrix ``M`` with ``c_sub = M @ c`` for sub-interval ``j`` of ``m`` equal parts.

    If ``f(x) = sum_k c_k T_k(x)`` on ``x`` in [-1, 1], then on the ``j``-th of ``m`` equal
    sub-intervals, with ``x = (u + 2j + 1 - m) / m`` and ``u`` in [-1, 1],
    ``f = sum_n (M @ c)_n T_n(u)``. ``M`` is upper triangular, ``ncoef x ncoef``; for ``m`` a
    power of two its construction involves only exact binary fractions.
    """
    if not (0 <= j < m):
        raise ValueError("need 0 <= j < m")
    return _reexpansion_cached(int(ncoef), int(m), int(j))


@dataclass(frozen=True, eq=False)
class ChebTable:
    """Positions of bodies relative to one centre as Chebyshev segments on a common grid.

    Attributes
    ----------
    bodies : tuple of str
        Body names (GMAT spelling), the first axis of ``coef``.
    center : str
        Centre the positions are relative to.
    t0 : float
        Start of the first segment [TDB s past J2000].
    seg_len : float
        Common segment length [s].
    coef : float64[nbody, nseg, 3, ncoef]
        Chebyshev T_k coefficients [km] per segment on [-1, 1], ICRF axes (read-only).
    t_start, t_end : float
        The span the table was requested for [TDB s]; evaluation outside it raises.
    """

    bodies: tuple[str, ...]
    center: str
    t0: float
    seg_len: float
    coef: np.ndarray
    t_start: float
    t_end: float

    @property
    def nseg(self) -> int:
        return int(self.coef.shape[1])

    @property
    def ncoef(self) -> int:
        return int(self.coef.shape[3])

    def index(self, body: str) -> int:
        """Row of ``body`` in ``coef`` (raises ``KeyError`` naming the available bodies)."""
        try:
            return self.bodies.index(body)
        except ValueError:
            raise KeyError(f"body '{body}' is not in this table (has: {', '.join(self.bodies)})") from None

    def _check(self, t: np.ndarray) -> None:
        if np.any(t < self.t_start) or np.any(t > self.t_end):
            bad = t[(t < self.t_start) | (t > self.t_end)].ravel()[0]
            raise EphemerisRangeError(
                f"epoch {bad:.6f} TDB s past J2000 is outside this ephemeris table "
                f"[{self.t_start:.6f}, {self.t_end:.6f}]")

    def posvel(self, body: str, t):
        """Position [km] and velocity [km/s] of ``body`` relative to ``center``.

        Parameters
        ----------
        body : str
        t : float or array (k,)
            TDB seconds past J2000, within ``[t_start, t_end]``.

        Returns
        -------
        r, v : ndarray (3,) or (k, 3)
        """
        tt = np.asarray(t, dtype=np.float64)
        self._check(tt)
        c = self.coef[self.index(body)]
        i, u = segment_local(tt, self.t0, self.seg_len, self.nseg)
        f, df = cheb_eval_np(c[i], u[..., None])
        return f, df * (2.0 / self.seg_len)

    def pos(self, body: str, t):
        """Position only [km] (see :meth:`posvel`)."""
        return self.posvel(body, t)[0]
