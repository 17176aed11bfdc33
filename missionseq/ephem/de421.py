"""JPL DE421 through jplephem: direct evaluation and exact re-tabulation on a common grid.

The ``de421`` package stores each series as ``float64[nset, 3, ncoef]`` Chebyshev coefficients
[km] over equal intervals from ``jalpha`` (JD TDB 2414992.5 = 1899-12-04) to ``jomega``
(JD 2524624.5 = 2200-02-01): Mercury 8 d, Venus/EMB/Sun 16 d, Moon (geocentric) 4 d, outer
planetary-system barycentres 32 d, librations 8 d. All intervals start at ``jalpha`` and nest in
the 4-day Moon grid. Positions are barycentric (SSB), ICRF axes, except the geocentric Moon.

Body algebra (EMRAT = Earth/Moon mass ratio):
``Earth = EMB - Moon_geo / (1 + EMRAT)``, ``Luna = EMB + Moon_geo * EMRAT / (1 + EMRAT)``;
``body wrt centre = body - centre``, with the weights combined as exact rationals of EMRAT (so
Luna wrt Earth is exactly the geocentric Moon series).
"""
from __future__ import annotations

import functools

from fractions import Fraction
from typing import Sequence

import math

import numpy as np

from missionseq.ephem.errors import EphemerisRangeError, UnknownBodyError
from missionseq.ephem.table import ChebTable, reexpansion_matrix
from missionseq.kernels.chebyshev import cheb_eval_np, cheb_eval_rows

__all__ = ["DE421Ephemeris", "BODIES"]

DAY = 86400.0
J2000_JD = 2451545.0

#: bodies the provider knows (GMAT names); Mars..Pluto are planetary-system barycentres.
BODIES = ("Sun", "Mercury", "Venus", "Earth", "Luna", "Mars", "Jupiter", "Saturn", "Uranus",
          "Neptune", "Pluto", "SolarSystemBarycenter", "EarthMoonBarycenter")

_SERIES = {"Sun": "sun", "Mercury": "mercury", "Venus": "venus", "EarthMoonBarycenter": "earthmoon",
           "Mars": "mars", "Jupiter": "jupiter", "Saturn": "saturn", "Uranus": "uranus",
           "Neptune": "neptune", "Pluto": "pluto"}

#: DE421 GM constant name -> GMAT body name (Earth and Luna derive from GMB and EMRAT)
_GM_NAMES = {"GMS": "Sun", "GM1": "Mercury", "GM2": "Venus", "GM4": "Mars", "GM5": "Jupiter",
             "GM6": "Saturn", "GM7": "Uranus", "GM8": "Neptune", "GM9": "Pluto"}


@functools.lru_cache(maxsize=1)
def _load_jplephem():
    """The ``de421`` package's tables, opened once per process: the Chebyshev series are
    read-only arrays that jplephem loads on first use of a body (about 30 ms each), so a process
    running many missions (a test suite, a benchmark, a notebook) reads them once."""
    from jplephem.ephem import Ephemeris
    import de421

    return Ephemeris(de421)


class DE421Ephemeris:
    """DE421 ephemeris provider (construct one and pass it down; never a global).

    Attributes
    ----------
    span_tdb : (float, float)
        First and last epoch covered [TDB s past J2000] (1899-12-04 .. 2200-02-01 for the
        ``de421`` package's data).
    constants : dict[str, float]
        DE421's own header constants as stored in the package (``AU`` km, ``EMRAT``, ``GM*`` in
        AU^3/day^2, ``CLIGHT`` km/s, ...).
    gm : dict[str, float]
        DE421's GM per body [km^3/s^2] (GMAT names; Mars..Pluto are system values). The engine's
        defaults are GMAT's (:mod:`missionseq.ephem.constants`), not these.
    """

    name = "DE421"

    def __init__(self) -> None:
        self._eph = _load_jplephem()
        self.jalpha = float(self._eph.jalpha)
        self.jomega = float(self._eph.jomega)
        self.span_tdb = ((self.jalpha - J2000_JD) * DAY, (self.jomega - J2000_JD) * DAY)
        self.constants = {k: float(v) for k, v in vars(self._eph).items()
                          if isinstance(v, (float, np.floating)) and k not in ("earth_share", "moon_share")}
        self.emrat = self.constants["EMRAT"]
        au = self.constants["AU"]
        to_km3s2 = au ** 3 / DAY ** 2
        gm = {body: self.constants[key] * to_km3s2 for key, body in _GM_NAMES.items()}
        gmb = self.constants["GMB"] * to_km3s2
        gm["Earth"] = gmb * self.emrat / (1.0 + self.emrat)
        gm["Luna"] = gmb / (1.0 + self.emrat)
        gm["EarthMoonBarycenter"] = gmb
        self.gm = gm
        self._weights_cache: dict[tuple[str, str], dict[str, float]] = {}
        self._series: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ algebra
    def _body_terms(self, body: str) -> dict[str, Fraction]:
        if body == "SolarSystemBarycenter":
            return {}
        if body in _SERIES:
            return {_SERIES[body]: Fraction(1)}
        emrat = Fraction(self.emrat)
        if body == "Earth":
            return {"earthmoon": Fraction(1), "moon": -1 / (1 + emrat)}
        if body == "Luna":
            return {"earthmoon": Fraction(1), "moon": emrat / (1 + emrat)}
        raise UnknownBodyError(f"unknown body '{body}'; DE421 provides: {', '.join(BODIES)}")

    def weights(self, body: str, center: str) -> dict[str, float]:
        """Source series and weights whose sum is ``body`` relative to ``center``."""
        key = (body, center)
        if key not in self._weights_cache:
            terms = dict(self._body_terms(body))
            for name, w in self._body_terms(center).items():
                terms[name] = terms.get(name, Fraction(0)) - w
            self._weights_cache[key] = {n: float(w) for n, w in terms.items() if w != 0}
        return dict(self._weights_cache[key])

    def series(self, name: str) -> np.ndarray:
        """Raw coefficient array ``float64[nset, 3, ncoef]`` of a DE421 series (e.g. ``'moon'``),
        read-only (shared by every provider of the process)."""
        arr = self._series.get(name)
        if arr is None:
            arr = self._eph.load(name)
            arr.flags.writeable = False
            self._series[name] = arr
        return arr

    def interval_seconds(self, name: str) -> float:
        """Interval length [s] of a DE421 series."""
        return (self.jomega - self.jalpha) * DAY / self.series(name).shape[0]

    # ------------------------------------------------------------------- checks
    def _check_span(self, t: np.ndarray, what: str = "epoch") -> None:
        lo, hi = self.span_tdb
        if t.size == 1 and lo <= float(t.reshape(-1)[0]) <= hi:  # one epoch inside (NaN is not)
            return
        bad = (t < lo) | (t > hi) | ~np.isfinite(t)
        if np.any(bad):
            v = float(np.asarray(t)[bad].ravel()[0])
            raise EphemerisRangeError(
                f"{what} {v:.3f} TDB s past J2000 (JD {J2000_JD + v / DAY:.6f} TDB) is outside DE421's "
                f"span JD {self.jalpha} .. {self.jomega} TDB (1899-12-04 .. 2200-02-01); no extrapolation")

    # ------------------------------------------------------------ direct values
    def _eval_series(self, name: str, t: np.ndarray):
        coef = self.series(name)
        nset = coef.shape[0]
        length = self.interval_seconds(name)
        start = self.span_tdb[0]
        if t.size == 1 and t.ndim <= 1:  # one epoch (events): the same float operations on Python floats
            tv = float(t.reshape(-1)[0])
            k = min(max(int(math.floor((tv - start) / length)), 0), nset - 1)
            local = tv - (start + float(k) * length)
            f = np.empty((1, 3))
            df = np.empty((1, 3))
            cheb_eval_rows(coef, np.array([k], dtype=np.int64), np.array([2.0 * local / length - 1.0]), f, df)
            if t.ndim == 0:
                f, df = f[0], df[0]
            return f, df * (2.0 / length)
        i = np.clip(np.floor((t - start) / length).astype(np.int64), 0, nset - 1)
        local = t - (start + i * length)             # exact: segment starts are whole seconds
        u = 2.0 * local / length - 1.0
        if u.ndim <= 1:  # compiled Clenshaw, bit for bit the numpy one (events evaluate this per epoch)
            f = np.empty((u.size, 3))
            df = np.empty((u.size, 3))
            cheb_eval_rows(coef, i.reshape(-1), u.reshape(-1), f, df)
            if u.ndim == 0:
                f, df = f[0], df[0]
        else:
            f, df = cheb_eval_np(coef[i], u[..., None])
        return f, df * (2.0 / length)

    def posvel(self, body: str, center: str, t):
        """Position [km] and velocity [km/s] of ``body`` relative to ``center`` (ICRF axes).

        Direct evaluation of DE421's own segments at the segment-local time (exact to float
        round-off; no re-tabulation).

        Parameters
        ----------
        body, center : str
            GMAT body names (:data:`BODIES`).
        t : float or array (k,)
            TDB seconds past J2000.

        Returns
        -------
        r, v : ndarray (3,) or (k, 3)

        Raises
        ------
        EphemerisRangeError
            Any epoch outside :attr:`span_tdb`.
        UnknownBodyError
            Unknown name.
        """
        tt = np.asarray(t, dtype=np.float64)
        self._check_span(tt)
        r = np.zeros(tt.shape + (3,))
        v = np.zeros(tt.shape + (3,))
        key = (body, center)
        if key not in self._weights_cache:
            self.weights(body, center)
        for name, w in self._weights_cache[key].items():
            f, df = self._eval_series(name, tt)
            r += w * f
            v += w * df
        return r, v

    def librations(self, t):
        """Lunar libration (Euler) angles [rad] and their rates [rad/s] from DE421 (phi, theta, psi)."""
        tt = np.asarray(t, dtype=np.float64)
        self._check_span(tt)
        return self._eval_series("librations", tt)

    # ----------------------------------------------------------------- tables
    def _grid(self, names: Sequence[str], t_start: float, t_end: float):
        self._check_span(np.array([t_start, t_end], dtype=np.float64), "table epoch")
        if not t_end >= t_start:
            raise ValueError(f"table span must have t_end >= t_start (got {t_start}, {t_end})")
        seg_len = min(self.interval_seconds(n) for n in names) if names else self.interval_seconds("moon")
        start = self.span_tdb[0]
        first = int(np.floor((t_start - start) / seg_len))
        last = int(np.floor((t_end - start) / seg_len))
        total = int(round((self.span_tdb[1] - start) / seg_len))
        first = min(max(first, 0), total - 1)
        last = min(max(last, first), total - 1)
        return seg_len, first, last - first + 1

    def _retabulate(self, weights: dict[str, float], seg_len: float, first: int, nseg: int, ncoef: int):
        out = np.zeros((nseg, 3, ncoef))
        seg_index = first + np.arange(nseg)
        for name, w in weights.items():
            src = self.series(name)
            m = int(round(self.interval_seconds(name) / seg_len))
            src_idx, sub = np.divmod(seg_index, m)
            n_src = src.shape[2]
            for j in range(m):
                sel = sub == j
                if not np.any(sel):
                    continue
                M = reexpansion_matrix(n_src, m, j)
                block = np.einsum("nk,sak->san", M, src[src_idx[sel]])
                out[sel, :, :n_src] += w * block
        return out

    def _table(self, kind_weights: list[dict[str, float]], names: tuple[str, ...], center: str,
               t_start: float, t_end: float) -> ChebTable:
        used = sorted({n for w in kind_weights for n in w})
        seg_len, first, nseg = self._grid(used, t_start, t_end)
        ncoef = max((self.series(n).shape[2] for n in used), default=1)
        coef = np.zeros((len(names), nseg, 3, ncoef))
        for b, w in enumerate(kind_weights):
            coef[b] = self._retabulate(w, seg_len, first, nseg, ncoef)
        coef.setflags(write=False)
        return ChebTable(bodies=names, center=center, t0=self.span_tdb[0] + first * seg_len,
                         seg_len=seg_len, coef=coef, t_start=float(t_start), t_end=float(t_end))

    def table(self, bodies: Sequence[str], center: str, t_start: float, t_end: float) -> ChebTable:
        """Exact re-tabulation of ``bodies`` relative to ``center`` covering ``[t_start, t_end]``.

        The common segment length is the shortest DE421 interval among the series involved
        (4 days whenever the Moon, hence Earth or Luna, is involved); segments are aligned to
        DE421's own boundaries, so each table segment lies inside one source interval of every
        series and the re-expansion is exact.

        Parameters
        ----------
        bodies : sequence of str
            GMAT body names.
        center : str
            Centre body name.
        t_start, t_end : float
            Span to cover [TDB s past J2000], inside :attr:`span_tdb`.
        """
        names = tuple(bodies)
        return self._table([self.weights(b, center) for b in names], names, center, t_start, t_end)

    def libration_table(self, t_start: float, t_end: float) -> ChebTable:
        """DE421 lunar libration angles (phi, theta, psi) [rad] as a one-row :class:`ChebTable`
        (body ``'LunaLibration'``, centre ``''``); ``posvel`` gives angles and rates [rad/s]."""
        return self._table([{"librations": 1.0}], ("LunaLibration",), "", t_start, t_end)
