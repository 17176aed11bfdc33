"""Stopping conditions (events) located on the propagated trajectory.

An :class:`Event` is a switching function ``g(t, y) -> g`` vectorised over ``k`` samples
(``t`` (k,) TDB s, ``y`` (k, 7): position km, velocity km/s, mass kg of one spacecraft); the
event is a zero of ``g`` crossed in ``direction`` (+1: ``g`` increasing with time, -1: decreasing
with time, 0 either) - with respect to time, not to the integration direction, so a periapsis
is found the same way in forward and backward (BackProp) propagation.
A zero exactly at the start of an ``advance`` does not fire (GMAT ignores stopping conditions
at the initial epoch of a Propagate). Two zeros within one integration step are not seen.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["Event", "periapsis", "apoapsis", "radius_crossing", "first_crossing"]

GFunc = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Event:
    """A stopping condition on spacecraft ``spacecraft``.

    Attributes
    ----------
    g : callable
        ``g(t (k,), y (k, 7)) -> (k,)`` vectorised switching function.
    direction : int
        +1 fire where ``g`` increases with time, -1 where it decreases, 0 on both (the same in
        backward propagation).
    spacecraft : int
        Index of the spacecraft in the run.
    name : str
        Label for messages.
    """

    g: GFunc
    direction: int = 0
    spacecraft: int = 0
    name: str = "event"


def _rdotv(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.einsum("ki,ki->k", y[:, 0:3], y[:, 3:6])


def periapsis(spacecraft: int = 0) -> Event:
    """Periapsis about the central body: r.v crosses zero increasing."""
    return Event(_rdotv, +1, spacecraft, "Periapsis")


def apoapsis(spacecraft: int = 0) -> Event:
    """Apoapsis about the central body: r.v crosses zero decreasing."""
    return Event(_rdotv, -1, spacecraft, "Apoapsis")


def radius_crossing(radius_km: float, direction: int = 0, spacecraft: int = 0) -> Event:
    """|r| about the central body equals ``radius_km``."""
    def g(t: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.linalg.norm(y[:, 0:3], axis=1) - radius_km
    return Event(g, direction, spacecraft, f"RMAG={radius_km}")


def first_crossing(gv: np.ndarray, direction: int) -> int | None:
    """Index ``i`` of the first interval ``[i, i+1]`` of samples ``gv`` where ``g`` crosses zero
    in ``direction`` (None if none). An interval starting exactly on zero never counts, so a
    zero at the start (or one already fired on) is not found again."""
    if len(gv) < 2:
        return None
    g0 = gv[:-1]
    g1 = gv[1:]
    up = (g0 < 0.0) & (g1 >= 0.0)
    down = (g0 > 0.0) & (g1 <= 0.0)
    hit = up if direction > 0 else down if direction < 0 else (up | down)
    idx = np.flatnonzero(hit)
    return int(idx[0]) if idx.size else None
