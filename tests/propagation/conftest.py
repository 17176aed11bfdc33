"""Shared fixtures: a synthetic Chebyshev ephemeris (third body on an analytic circular orbit)."""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from numpy.polynomial import chebyshev as C

sys.path.insert(0, str(Path(__file__).parent))


@dataclass(frozen=True)
class SynthTable:
    bodies: tuple
    center: str
    t0: float
    seg_len: float
    coef: np.ndarray


def circular_body(t: np.ndarray, radius: float, period: float, incl: float = 0.3) -> np.ndarray:
    """Position (k, 3) km of a body on a circular inclined orbit about the centre."""
    w = 2 * np.pi / period
    c, s = np.cos(w * t), np.sin(w * t)
    return np.stack([radius * c, radius * s * np.cos(incl), radius * s * np.sin(incl)], axis=-1)


def circular_body_vel(t: np.ndarray, radius: float, period: float, incl: float = 0.3) -> np.ndarray:
    w = 2 * np.pi / period
    c, s = np.cos(w * t), np.sin(w * t)
    return np.stack([-radius * w * s, radius * w * c * np.cos(incl), radius * w * c * np.sin(incl)], axis=-1)


def make_table(t0: float, t1: float, bodies: dict, seg_len: float = 86400.0, ncoef: int = 16) -> SynthTable:
    """Fit Chebyshev coefficients per segment to ``bodies = {name: (radius, period)}``."""
    nseg = int(np.ceil((t1 - t0) / seg_len))
    coef = np.zeros((len(bodies), nseg, 3, ncoef))
    x = np.cos(np.pi * (np.arange(64) + 0.5) / 64)
    for b, (radius, per) in enumerate(bodies.values()):
        for k in range(nseg):
            tt = t0 + k * seg_len + (x + 1) * 0.5 * seg_len
            p = circular_body(tt, radius, per)
            for i in range(3):
                coef[b, k, i] = C.chebfit(x, p[:, i], ncoef - 1)
    return SynthTable(tuple(bodies), "Earth", t0, seg_len, coef)


#: a Moon-like third body
MOONLIKE = {"Luna": (384400.0, 27.321661 * 86400.0)}


@pytest.fixture(scope="session")
def moon_table() -> SynthTable:
    return make_table(-40 * 86400.0, 40 * 86400.0, MOONLIKE)
