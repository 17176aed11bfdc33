"""Ephemeris propagators: a spacecraft's trajectory read from a file instead of integrated.

GMAT's ``CCSDS-OEM``, ``STK`` and ``SPK`` propagators (its EphemPropagator plugin) and
``SPICESGP4`` (its TLE plugin) step a spacecraft along an ephemeris at a fixed ``StepSize``; the
``Propagate`` command treats them like an integrator: stopping conditions are located between
the steps, and a ``Propagate`` without stopping condition takes one step. They carry no STM.

A :class:`EphemerisSource` gives states relative to its ``center`` body in ICRF axes (the
engine's internal axes, GMAT's MJ2000Eq; SPICE's ``J2000`` and CCSDS ``EME2000`` are taken as
those axes, as GMAT does) at TDB seconds past J2000, inside ``span``:

- :class:`TabulatedSource`: OEM and STK ``.e`` files, interpolated in each segment as the file
  says (Lagrange of the file's degree on each component, Hermite on positions and velocities,
  or linear);
- :class:`SPKSource`: spacecraft SPK kernels of any segment type, evaluated by the CSPICE
  toolkit (``spiceypy``);
- :class:`TLESource`: a two-line element set propagated with SGP4 (the ``sgp4`` package, WGS-72
  constants as NORAD's elements assume) and rotated from TEME to ICRF (equation of the
  equinoxes, IAU 1976 precession and IAU 1980 nutation, ``erfa``).

:class:`EphemerisRun` has the interface of :class:`missionseq.propagation.propagator.Run` that
the ``Propagate`` command uses (``advance`` returning an ``AdvanceResult``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import numpy as np
from scipy.optimize import brentq

from missionseq.propagation.errors import PropagationError
from missionseq.propagation.events import Event, first_crossing

__all__ = ["EphemerisSource", "EphemerisSpanError", "TabulatedSource", "Segment", "SPKSource", "TLESource",
           "EphemerisRun", "NAIF_BODIES", "EPHEMERIS_TYPES"]

#: GMAT Propagator types that read an ephemeris rather than integrate.
EPHEMERIS_TYPES = ("CCSDS-OEM", "STK", "SPK", "SPICESGP4")
#: NAIF ids of the bodies the engine knows (SPK segment centres).
NAIF_BODIES = {10: "Sun", 199: "Mercury", 299: "Venus", 399: "Earth", 301: "Luna", 499: "Mars",
               599: "Jupiter", 699: "Saturn", 799: "Uranus", 899: "Neptune", 999: "Pluto",
               0: "SolarSystemBarycenter", 3: "EarthMoonBarycenter"}
#: epochs closer than this (s) to a span end count as inside it (GMAT's 1e-10 day)
SPAN_TOL_S = 1e-5
EVENT_TIME_TOL = 1e-7


class EphemerisSpanError(PropagationError):
    """A step would leave the span the ephemeris covers (GMAT: 'attempting to step outside of
    the span of the ephemeris data')."""

    code = "R314"


class EphemerisSource(Protocol):
    center: str
    span: tuple[float, float]

    def states(self, t: np.ndarray) -> np.ndarray:
        """(k,) TDB s -> (k, 6) km, km/s relative to ``center``, ICRF axes."""


# ---------------------------------------------------------------- tabulated files (OEM, STK)
@dataclass
class Segment:
    """Tabulated states of one file segment: ``t`` (n,) TDB s increasing, ``y`` (n, 6)."""

    t: np.ndarray
    y: np.ndarray
    method: str = "LAGRANGE"
    degree: int = 7


def _lagrange(ts: np.ndarray, ys: np.ndarray, tq: float) -> np.ndarray:
    """Lagrange polynomial through (ts, ys rows) at tq (times scaled about their middle)."""
    mid, scale = 0.5 * (ts[0] + ts[-1]), max(0.5 * (ts[-1] - ts[0]), 1e-300)
    x = (ts - mid) / scale
    xq = (tq - mid) / scale
    out = np.zeros(ys.shape[1])
    for j in range(len(x)):
        w = 1.0
        for m in range(len(x)):
            if m != j:
                w *= (xq - x[m]) / (x[j] - x[m])
        out += w * ys[j]
    return out


def _hermite(ts: np.ndarray, ys: np.ndarray, tq: float) -> np.ndarray:
    """Hermite interpolation of positions with velocities as their derivatives (and the
    velocity as the interpolant's derivative), through the points ``ts``."""
    from scipy.interpolate import KroghInterpolator

    xs = np.repeat(ts - ts[0], 2)
    out = np.empty(6)
    for q in range(3):
        vals = np.empty(2 * len(ts))
        vals[0::2] = ys[:, q]
        vals[1::2] = ys[:, q + 3]
        k = KroghInterpolator(xs, vals)
        d = k.derivatives(tq - ts[0], der=2)
        out[q], out[q + 3] = d[0], d[1]
    return out


def _window(n: int, i: int, npts: int) -> tuple[int, int]:
    """Indices [lo, hi) of ``npts`` samples centred on interval [i, i+1] of ``n`` samples."""
    npts = min(npts, n)
    lo = i + 1 - npts // 2
    lo = max(0, min(lo, n - npts))
    return lo, lo + npts


class TabulatedSource:
    """States interpolated in tabulated segments (OEM or STK ``.e``)."""

    def __init__(self, segments: Sequence[Segment], center: str, name: str = "ephemeris") -> None:
        segs = [s for s in segments if len(s.t) > 0]
        if not segs:
            raise ValueError(f"{name} holds no ephemeris points")
        for s in segs:
            if np.any(np.diff(s.t) < 0):
                raise ValueError(f"{name}: epochs are not in increasing order")
        self.segments = segs
        self.center = center
        self.name = name
        self.span = (float(segs[0].t[0]), float(max(s.t[-1] for s in segs)))

    def _segment(self, tq: float) -> Segment:
        for s in reversed(self.segments):  # a boundary epoch belongs to the later segment
            if s.t[0] - SPAN_TOL_S <= tq <= s.t[-1] + SPAN_TOL_S:
                return s
        raise EphemerisSpanError(f"{self.name}: epoch {tq:.6f} s is in no segment of the ephemeris", tq)

    def states(self, t: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((t.size, 6))
        for k, tq in enumerate(t):
            s = self._segment(float(tq))
            n = len(s.t)
            if n == 1:
                out[k] = s.y[0]
                continue
            i = int(np.clip(np.searchsorted(s.t, tq, side="right") - 1, 0, n - 2))
            j = np.flatnonzero(s.t == tq)
            if j.size:
                out[k] = s.y[j[0]]
                continue
            method = s.method.upper()
            if method == "LINEAR" or s.degree < 1:
                f = (tq - s.t[i]) / (s.t[i + 1] - s.t[i])
                out[k] = (1.0 - f) * s.y[i] + f * s.y[i + 1]
            elif method == "HERMITE":
                lo, hi = _window(n, i, max(2, (s.degree + 1) // 2))
                out[k] = _hermite(s.t[lo:hi], s.y[lo:hi], float(tq))
            else:
                lo, hi = _window(n, i, s.degree + 1)
                out[k] = _lagrange(s.t[lo:hi], s.y[lo:hi], float(tq))
        return out


# ---------------------------------------------------------------- SPICE kernels
class SPKSource:
    """A spacecraft (NAIF id ``naif_id``) in SPK kernels, read by CSPICE (``spiceypy``).

    The state is relative to the centre of the kernel's first segment for the object (so no
    planetary kernel is needed); the engine's DE421 then places that centre."""

    def __init__(self, kernels: Sequence[str], naif_id: int, name: str = "SPK") -> None:
        import spiceypy as sp

        self._sp = sp
        self.name = name
        self.naif_id = int(naif_id)
        centers: list[int] = []
        windows = []
        for k in kernels:
            try:
                sp.furnsh(str(k))
                ids = set(sp.spkobj(str(k)))
                if self.naif_id in ids:
                    windows.append(sp.spkcov(str(k), self.naif_id))
                    centers.extend(self._centers(str(k)))
            except sp.utils.exceptions.SpiceyError as exc:
                raise ValueError(f"{k}: {str(exc).strip().splitlines()[-1] if str(exc).strip() else exc}") from exc
        if not windows:
            raise ValueError(f"no SPK segment for NAIF id {self.naif_id} in {', '.join(map(str, kernels))}")
        lo = min(float(sp.wnfetd(w, 0)[0]) for w in windows)
        hi = max(float(sp.wnfetd(w, sp.wncard(w) - 1)[1]) for w in windows)
        self.span = (lo, hi)
        self._center_id = centers[0]
        if self._center_id not in NAIF_BODIES:
            raise ValueError(f"the SPK segments of NAIF id {self.naif_id} are relative to NAIF id "
                             f"{self._center_id}, which is not a body missionseq knows")
        self.center = NAIF_BODIES[self._center_id]

    def _centers(self, kernel: str) -> list[int]:
        sp = self._sp
        handle = sp.dafopr(kernel)
        out = []
        try:
            sp.dafbfs(handle)
            while sp.daffna():
                _, ic = sp.dafus(sp.dafgs(), 2, 6)
                if int(ic[0]) == self.naif_id:
                    out.append(int(ic[1]))
        finally:
            sp.dafcls(handle)
        return out

    def states(self, t: np.ndarray) -> np.ndarray:
        sp = self._sp
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((t.size, 6))
        for k, tq in enumerate(t):
            try:
                out[k] = sp.spkgeo(self.naif_id, float(tq), "J2000", self._center_id)[0]
            except sp.utils.exceptions.SpiceyError as exc:
                raise EphemerisSpanError(f"{self.name}: no SPK data for NAIF id {self.naif_id} at {tq:.6f} s "
                                         "TDB past J2000", float(tq)) from exc
        return out


# ---------------------------------------------------------------- two-line elements
class TLESource:
    """SGP4 on a two-line element set; TEME states rotated to ICRF axes.

    ``utc_jd(t)`` and ``tt_jd(t)`` map TDB seconds past J2000 to (jd1, jd2) pairs of UTC and TT
    Julian dates (the engine's time scales)."""

    def __init__(self, line1: str, line2: str, utc_jd: Callable, tt_jd: Callable, epoch_tdb: float,
                 name: str = "TLE") -> None:
        from sgp4.api import WGS72, Satrec

        self.sat = Satrec.twoline2rv(line1, line2, WGS72)
        self.name = name
        self.center = "Earth"
        self.span = (-np.inf, np.inf)
        self.epoch = float(epoch_tdb)
        self._utc_jd, self._tt_jd = utc_jd, tt_jd

    @staticmethod
    def teme_to_icrf(jd_tt1: float, jd_tt2: float) -> np.ndarray:
        """Rotation ICRF <- TEME: TEME -> true of date (equation of the equinoxes, 1994 form),
        then the transposed IAU 1976/1980 precession-nutation matrix."""
        import erfa

        ee = erfa.eqeq94(jd_tt1, jd_tt2)
        c, s = np.cos(ee), np.sin(ee)
        r3 = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # R3(-ee): TEME -> TOD
        return erfa.pnm80(jd_tt1, jd_tt2).T @ r3

    def teme(self, t: np.ndarray) -> np.ndarray:
        """SGP4's TEME states (k, 6) at TDB seconds ``t``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((t.size, 6))
        for k, tq in enumerate(t):
            u1, u2 = self._utc_jd(float(tq))
            err, r, v = self.sat.sgp4(u1, u2)
            if err != 0:
                from sgp4.api import SGP4_ERRORS

                raise PropagationError(f"{self.name}: SGP4 failed at {tq:.3f} s TDB past J2000: "
                                       f"{SGP4_ERRORS.get(err, err)}", float(tq))
            out[k, :3], out[k, 3:] = r, v
        return out

    def states(self, t: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = self.teme(t)
        for k, tq in enumerate(t):
            m = self.teme_to_icrf(*self._tt_jd(float(tq)))
            out[k, :3] = m @ out[k, :3]
            out[k, 3:] = m @ out[k, 3:]
        return out


# ---------------------------------------------------------------- the run
class EphemerisRun:
    """Steps one spacecraft along ``source`` every ``step`` seconds from ``t0``.

    ``shift(t) -> (k, 6)`` is added to the source's states to make them relative to the
    propagation's central body (zero when the source's centre is that body). ``clock`` is a
    pair (TDB -> uniform seconds, uniform -> TDB) in which the steps are counted (GMAT steps in
    A.1 seconds, the rate of TAI and TT; TDB seconds differ by up to 1.6e-8 relative, which
    over two days puts the last step 24 us past an ephemeris that ends on a UTC epoch)."""

    def __init__(self, source: EphemerisSource, t0: float, step: float, mass: float,
                 shift: Callable[[np.ndarray], np.ndarray] | None = None, label: str = "ephemeris",
                 clock: tuple[Callable, Callable] | None = None) -> None:
        self.source = source
        self.clock = clock
        self.step = float(step)
        self.shift = shift
        self.label = label
        self.t = float(t0)
        self.y = self._states(np.array([self.t]))[0]
        self.mass = float(mass)
        self.stm = None
        self.sens = None

    def _states(self, t: np.ndarray) -> np.ndarray:
        lo, hi = self.source.span
        bad = (t < lo - SPAN_TOL_S) | (t > hi + SPAN_TOL_S)
        if np.any(bad):
            tb = float(t[np.flatnonzero(bad)[0]])
            raise EphemerisSpanError(f"{self.label} is attempting to step outside of the span of the ephemeris "
                                     f"data (epoch {tb:.3f} s, span {lo:.3f} to {hi:.3f} s TDB past J2000)", tb)
        y = self.source.states(np.clip(t, lo, hi))
        return y if self.shift is None else y + self.shift(t)

    @property
    def states(self) -> np.ndarray:
        return self.y[None, :].copy()

    @property
    def masses(self) -> np.ndarray:
        return np.array([self.mass])

    def _result(self, fired, ts: np.ndarray, ys: np.ndarray, record: bool):
        from missionseq.propagation.propagator import AdvanceResult

        if not record:
            ts, ys = ts[[0, -1]] if len(ts) > 1 else ts, ys[[0, -1]] if len(ys) > 1 else ys
        return AdvanceResult(self.t, self.states, self.masses, None, fired, ts, ys[:, None, :],
                             np.full((len(ts), 1), self.mass), max(len(ts) - 1, 0), None)

    def advance(self, t_stop: float | None, events: Sequence[Event] = (), direction: int | None = None,
                record: bool = True, progress: Callable[[float], None] | None = None,
                one_step: bool = False):
        """Step to ``t_stop`` (None: until an event, within the ephemeris span), or take one step
        (``one_step``). Events are located between the steps on the ephemeris itself."""
        if direction is None:
            direction = 1 if t_stop is None or t_stop >= self.t else -1
        lo, hi = self.source.span
        if one_step:
            t_end = self.t + direction * self.step
        elif t_stop is None:
            t_end = hi if direction > 0 else lo
            if not np.isfinite(t_end):
                t_end = self.t + direction * 3650.0 * 86400.0
        else:
            t_end = float(t_stop)
        to_u, from_u = self.clock if self.clock is not None else (lambda x: x, lambda x: x)
        if one_step:
            t_end = float(from_u(to_u(self.t) + direction * self.step))
        u0, u1 = to_u(self.t), to_u(t_end)
        n = int(np.ceil(abs(u1 - u0) / self.step - 1e-9)) if t_end != self.t else 0
        ts = np.append(from_u(u0 + direction * self.step * np.arange(n)), t_end) if n else np.array([self.t])
        ts[0] = self.t
        t_start = self.t
        chunk = 2000
        out_t, out_y = [ts[:1]], [self.y[None, :]]
        for c0 in range(0, len(ts) - 1, chunk):
            seg_t = ts[c0:c0 + chunk + 1]
            seg_y = np.vstack([out_y[-1][-1:], self._states(seg_t[1:])])
            Y = np.concatenate([seg_y, np.full((len(seg_t), 1), self.mass)], axis=1)
            hit = None
            for j, ev in enumerate(events):
                gv = np.asarray(ev.g(seg_t, Y), dtype=float)
                i = first_crossing(gv, ev.direction * direction)
                if i is not None and (hit is None or i < hit[0] or
                                      (i == hit[0] and self._locate(ev, seg_t[i], seg_t[i + 1]) * direction
                                       < self._locate(events[hit[1]], seg_t[i], seg_t[i + 1]) * direction)):
                    hit = (i, j)
            if hit is not None:
                i, j = hit
                te = self._locate(events[j], seg_t[i], seg_t[i + 1])
                ye = self._states(np.array([te]))[0]
                out_t.append(np.append(seg_t[1:i + 1], te))
                out_y.append(np.vstack([seg_y[1:i + 1], ye[None, :]]))
                self.t, self.y = float(te), ye
                return self._result(j, np.concatenate(out_t), np.vstack(out_y), record)
            out_t.append(seg_t[1:])
            out_y.append(seg_y[1:])
            if progress is not None:
                progress(float(seg_t[-1]))
        if t_stop is None and not one_step and events:
            raise EphemerisSpanError(f"{self.label}: no stopping condition was met before the end of the ephemeris "
                                     f"({abs(t_end - t_start) / 86400.0:.6g} days from the start)", t_end)
        self.t, self.y = float(ts[-1]), out_y[-1][-1].copy()
        return self._result(None, np.concatenate(out_t), np.vstack(out_y), record)

    def _locate(self, ev: Event, a: float, b: float) -> float:
        def g(tq: float) -> float:
            y = self._states(np.array([tq]))
            return float(ev.g(np.array([tq]), np.concatenate([y, [[self.mass]]], axis=1))[0])

        lo, hi = min(a, b), max(a, b)
        try:
            return float(brentq(g, lo, hi, xtol=EVENT_TIME_TOL, rtol=4 * np.finfo(float).eps))
        except ValueError:
            return float(b)
