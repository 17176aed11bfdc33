"""A small analytic ephemeris for frame tests (circular Keplerian Sun-Earth and Earth-Moon motion)."""
from __future__ import annotations

import numpy as np

from missionseq.frames.bodies import GMAT_BODIES

AU = 149597870.7
D_MOON = 384400.0
MU_S, MU_E, MU_M = (GMAT_BODIES[b].mu for b in ("Sun", "Earth", "Luna"))


def _circle(radius, omega, t, inc_deg, node_deg, phase):
    """Circular motion in a plane tilted by inc about the node line at angle node (ICRF)."""
    u = omega * t + phase
    p = np.stack([radius * np.cos(u), radius * np.sin(u), 0 * u], axis=-1)
    v = np.stack([-radius * omega * np.sin(u), radius * omega * np.cos(u), 0 * u], axis=-1)
    i, n = np.radians(inc_deg), np.radians(node_deg)
    Rx = np.array([[1, 0, 0], [0, np.cos(i), -np.sin(i)], [0, np.sin(i), np.cos(i)]])
    Rz = np.array([[np.cos(n), -np.sin(n), 0], [np.sin(n), np.cos(n), 0], [0, 0, 1]])
    M = Rz @ Rx
    return p @ M.T, v @ M.T


class FakeEphemeris:
    """Sun at the SSB; Earth-Moon barycentre on a circle around the Sun; Moon on a circle
    around the Earth (relative motion exactly Keplerian-circular, so r x a = 0)."""

    def _ssb(self, body, t):
        t = np.asarray(t, dtype=float)
        z = np.zeros(t.shape + (3,))
        if body in ("Sun", "SolarSystemBarycenter"):
            return z, z
        emb_r, emb_v = _circle(AU, np.sqrt((MU_S + MU_E + MU_M) / AU**3), t, 23.44, 0.0, 0.3)
        if body == "EarthMoonBarycenter":
            return emb_r, emb_v
        rel_r, rel_v = _circle(D_MOON, np.sqrt((MU_E + MU_M) / D_MOON**3), t, 28.0, 40.0, 1.1)
        f = MU_M / (MU_E + MU_M)
        if body == "Earth":
            return emb_r - f * rel_r, emb_v - f * rel_v
        if body == "Luna":
            return emb_r + (1 - f) * rel_r, emb_v + (1 - f) * rel_v
        if body == "Mars":
            return _circle(1.524 * AU, np.sqrt(MU_S / (1.524 * AU) ** 3), t, 24.7, 3.0, 2.0)
        raise KeyError(body)

    def posvel(self, body, center, t):
        rb, vb = self._ssb(body, t)
        rc, vc = self._ssb(center, t)
        return rb - rc, vb - vc
