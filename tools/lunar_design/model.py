"""Design-time model of the lunar CubeSat transfer (Earth, Moon, Sun point masses, DE421).

A thin layer over :mod:`missionseq.propagation` used by the design tools in this folder to FIND a
transfer; the deliverable is ``missions/lunar_cubesat/*.mission``, which re-solves it on its own.

Units: km, km/s, kg, TDB seconds past J2000. States are Earth-centred, ICRF (= MJ2000Eq) axes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from missionseq.dynamics.forces import ForceModelSpec
from missionseq.dynamics.thrust import ThrustSpec
from missionseq.ephem import DE421Ephemeris
from missionseq.propagation import IntegratorSpec, Propagator, PropagatorSpec
from missionseq.propagation.events import Event
from missionseq.time import from_tdb, to_tdb

MU_EARTH = 398600.4415
MU_MOON = 4902.8005821478
THRUST_N = 1.0e-3   #: N
MASS_KG = 14.0      #: constant mass (DecrementMass = false, as the paper's conversion)
DAY = 86400.0


def utc(text: str) -> float:
    """TDB s past J2000 of a GMAT UTCGregorian string ('16 Nov 2022 12:30:00.000')."""
    return float(to_tdb(text, "UTCGregorian"))


def greg(t: float) -> str:
    """UTCGregorian string of TDB s ``t``."""
    out = from_tdb(t, "UTCGregorian")
    return out if isinstance(out, str) else str(out[0]) if not isinstance(out, np.ndarray) else str(out.item())


@dataclass
class Model:
    """Propagator over the design span, with helpers for coasts, burns and the Moon's state."""

    t_span: tuple[float, float] = (utc("01 Nov 2022 00:00:00.000"), utc("01 Oct 2023 00:00:00.000"))
    accuracy: float = 1e-11
    thrust_n: float = THRUST_N   #: thruster force, N (continuation may raise it)

    def __post_init__(self) -> None:
        self.ephem = DE421Ephemeris()
        fm = ForceModelSpec("Earth", ("Luna", "Sun"), impact_check=True)
        ig = IntegratorSpec("RungeKutta89", accuracy=self.accuracy, max_step=86400.0)
        self.prop = Propagator(PropagatorSpec(ig, fm), self.ephem, self.t_span)

    def moon(self, t) -> np.ndarray:
        """Moon state (k, 6) relative to Earth at ``t`` (k,)."""
        return self.prop.body_states("Luna", np.atleast_1d(t))

    def sun(self, t) -> np.ndarray:
        """Sun state (k, 6) relative to Earth."""
        return self.prop.body_states("Sun", np.atleast_1d(t))

    def thrust(self, direction, axes: str = "MJ2000Eq", origin: str | None = None) -> list[ThrustSpec]:
        """One 1 mN thruster with constant mass."""
        return [ThrustSpec(tuple(float(c) for c in direction), axes=axes, thrust_n=self.thrust_n, isp_s=1500.0,
                           origin=origin, decrement_mass=False)]

    def run(self, t0: float, x0: np.ndarray, t1: float, thrust=None, record: bool = False,
            events: tuple[Event, ...] = (), stm: bool = False):
        """Propagate one state from t0 to t1 (either direction). Returns (t, x, AdvanceResult, run)."""
        r = self.prop.start(t0, np.asarray(x0, float), np.array([MASS_KG]),
                            thrust=[thrust] if thrust else None, stm=stm)
        res = r.advance(t1, events=list(events), record=record)
        return res.t, res.states[0].copy(), res, r

    def coast(self, t0, x0, t1, thrust=None) -> np.ndarray:
        """State at t1."""
        return self.run(t0, x0, t1, thrust)[1]

    def samples(self, t0, x0, t1, thrust=None):
        """(t (k,), x (k, 6)) samples at the accepted steps."""
        _, _, res, _ = self.run(t0, x0, t1, thrust, record=True)
        return np.asarray(res.samples_t), np.asarray(res.samples_states)[:, 0, :]


def unit(a: float, b: float) -> np.ndarray:
    """Unit vector from azimuth ``a`` and elevation ``b`` (rad)."""
    return np.array([np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b)])
