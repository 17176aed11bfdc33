"""Independent two-body truth for the propagation tests: Kepler's equation solved by Newton."""
from __future__ import annotations

import numpy as np


def kepler_propagate(r0: np.ndarray, v0: np.ndarray, mu: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Elliptic two-body state after ``dt`` seconds (f and g functions, eccentric anomaly)."""
    r0 = np.asarray(r0, float)
    v0 = np.asarray(v0, float)
    r = np.linalg.norm(r0)
    a = 1.0 / (2.0 / r - v0 @ v0 / mu)
    n = np.sqrt(mu / a**3)
    sig0 = r0 @ v0 / np.sqrt(mu)
    # eccentric-anomaly form: e cosE0 = 1 - r/a, e sinE0 = sig0/sqrt(a)
    ecosE0 = 1.0 - r / a
    esinE0 = sig0 / np.sqrt(a)
    M = n * dt
    dE = M  # solve dE - ecosE0 sin dE + esinE0 (1 - cos dE) = M
    for _ in range(100):
        f = dE - ecosE0 * np.sin(dE) + esinE0 * (1.0 - np.cos(dE)) - M
        fp = 1.0 - ecosE0 * np.cos(dE) + esinE0 * np.sin(dE)
        step = f / fp
        dE -= step
        if abs(step) < 1e-15:
            break
    rr = a + (r - a) * np.cos(dE) + sig0 * np.sqrt(a) * np.sin(dE)
    F = 1.0 - a / r * (1.0 - np.cos(dE))
    G = dt + (np.sin(dE) - dE) / n
    Fd = -np.sqrt(mu * a) / (rr * r) * np.sin(dE)
    Gd = 1.0 - a / rr * (1.0 - np.cos(dE))
    return F * r0 + G * v0, Fd * r0 + Gd * v0


def period(r0: np.ndarray, v0: np.ndarray, mu: float) -> float:
    a = 1.0 / (2.0 / np.linalg.norm(r0) - np.dot(v0, v0) / mu)
    return 2 * np.pi * np.sqrt(a**3 / mu)


def time_to_periapsis(r0: np.ndarray, v0: np.ndarray, mu: float) -> float:
    """Time from (r0, v0) to the next periapsis passage."""
    r0 = np.asarray(r0, float)
    v0 = np.asarray(v0, float)
    r = np.linalg.norm(r0)
    a = 1.0 / (2.0 / r - v0 @ v0 / mu)
    n = np.sqrt(mu / a**3)
    ecosE = 1.0 - r / a
    esinE = (r0 @ v0) / np.sqrt(mu * a)
    E = np.arctan2(esinE, ecosE)
    e = np.hypot(ecosE, esinE)
    M = E - e * np.sin(E)
    return ((2 * np.pi - M) % (2 * np.pi)) / n


def central_differences(fun, y0: np.ndarray, pos_step: float, vel_step: float) -> np.ndarray:
    """Jacobian (6, 6) of ``fun(y) -> (6,)`` at ``y0`` by central differences."""
    steps = np.r_[np.full(3, pos_step), np.full(3, vel_step)]
    jac = np.empty((6, 6))
    for j in range(6):
        yp, ym = y0.copy(), y0.copy()
        yp[j] += steps[j]
        ym[j] -= steps[j]
        jac[:, j] = (fun(yp) - fun(ym)) / (2 * steps[j])
    return jac
