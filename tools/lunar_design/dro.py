"""Earth-Moon CR3BP distant retrograde orbit (DRO) and its transfer into the DE421 model.

The planar DRO is found by single shooting on the symmetric crossing: start on the x axis at
``x0 = 1 - mu - d`` (``d`` km on the Earth side of the Moon) with velocity ``(0, vy0)`` and
solve ``vx = 0`` at the next crossing of ``y = 0``. The state is carried into the ephemeris
model with the instantaneous Earth-Moon rotating frame (origin the barycentre, x from Earth to
the Moon, z along the Moon's orbital angular momentum, lengths scaled by the instantaneous
distance, times by the instantaneous angular rate).
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from model import MU_EARTH, MU_MOON, Model

MU = MU_MOON / (MU_EARTH + MU_MOON)


def cr3bp_rhs(t: float, s: np.ndarray) -> np.ndarray:
    """Planar CR3BP equations of motion (nondimensional)."""
    x, y, vx, vy = s
    r1 = np.hypot(x + MU, y)
    r2 = np.hypot(x - 1 + MU, y)
    ax = 2 * vy + x - (1 - MU) * (x + MU) / r1**3 - MU * (x - 1 + MU) / r2**3
    ay = -2 * vx + y - (1 - MU) * y / r1**3 - MU * y / r2**3
    return np.array([vx, vy, ax, ay])


def _half(vy0: float, x0: float):
    ev = lambda t, s: s[1]  # noqa: E731
    ev.terminal = True
    ev.direction = -1  # from y > 0 back through y = 0
    sol = solve_ivp(cr3bp_rhs, (0, 20), [x0, 0, 0, vy0], events=ev, rtol=1e-12, atol=1e-12)
    return sol.t_events[0][0], sol.y_events[0][0]


def dro(d_km: float = 60000.0, l_km: float = 384400.0) -> tuple[np.ndarray, float]:
    """Planar DRO crossing the Earth-Moon line ``d_km`` from the Moon on the Earth side.

    Returns
    -------
    s0 : (4,) nondimensional (x, y, vx, vy) at the Earth-side crossing
    period : float, nondimensional
    """
    x0 = 1 - MU - d_km / l_km
    vy0 = brentq(lambda v: _half(v, x0)[1][2], 0.45, 0.55, xtol=1e-14)
    th, _ = _half(vy0, x0)
    return np.array([x0, 0.0, 0.0, vy0]), 2 * th


def rotating_to_inertial(model: Model, t: float, s: np.ndarray) -> np.ndarray:
    """Earth-centred ICRF state (km, km/s) of the planar CR3BP state ``s`` at epoch ``t``."""
    moon = model.moon(t)[0]
    r, v = moon[:3], moon[3:]
    l = np.linalg.norm(r)
    h = np.cross(r, v)
    w = np.linalg.norm(h) / l**2
    xh = r / l
    zh = h / np.linalg.norm(h)
    yh = np.cross(zh, xh)
    R = np.column_stack([xh, yh, zh])
    rho = np.array([s[0] + MU, s[1], 0.0])          # from the Earth (the barycentre is at -MU)
    rhod = np.array([s[2], s[3], 0.0])
    # the instantaneous distance changes: include its rate in the scaling
    ldot = float(np.dot(r, v)) / l
    pos = R @ rho * l
    vel = R @ (rhod * l * w + rho * ldot) + np.cross(w * zh, pos)
    return np.concatenate([pos, vel])


def dro_state(model: Model, t: float, phase: float, d_km: float = 60000.0) -> np.ndarray:
    """Earth-centred state on the DRO at epoch ``t`` and phase ``phase`` (fraction of the period
    after the Earth-side crossing)."""
    s0, per = dro(d_km)
    if phase % 1.0 == 0.0:
        s = s0
    else:
        sol = solve_ivp(cr3bp_rhs, (0, (phase % 1.0) * per), s0, rtol=1e-12, atol=1e-12)
        s = sol.y[:, -1]
    return rotating_to_inertial(model, t, s)




def bounded(model: Model, t: float, x: np.ndarray, days: float = 90.0) -> tuple[float, float]:
    """(min, max) distance to the Moon (km) over ``days`` of coast from (t, x) in the full model."""
    _, _, res, _ = model.run(t, x, t + days * 86400.0, record=True)
    ts = np.asarray(res.samples_t)
    s = np.asarray(res.samples_states)[:, 0, :3]
    d = np.linalg.norm(s - model.moon(ts)[:, :3], axis=1)
    return float(d.min()), float(d.max())


if __name__ == "__main__":
    import sys
    from model import utc
    s0, per = dro()
    n = np.sqrt((MU_EARTH + MU_MOON) / 384400.0**3)
    print("x0", s0[0], "vy0", s0[3], "period days", per / n / 86400)
    if len(sys.argv) > 1:
        m = Model()
        t = utc(sys.argv[1])
        ph = float(sys.argv[2]) if len(sys.argv) > 2 else 0.0
        x = dro_state(m, t, ph)
        print("state EarthMJ2000Eq", repr(x))
        print("90-day Moon distance min/max km", bounded(m, t, x))
