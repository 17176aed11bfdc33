"""The 30-day reference problem of design/PERFORMANCE.md against an independent propagation:
scipy's DOP853 at rtol 1e-13 with jplephem evaluated directly in a Python right-hand side."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from missionseq.ephem import DE421Ephemeris
from missionseq.propagation import ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec, ThrustSpec

JD0 = 2458484.5  # 2019-01-01 00:00:00 TDB
T0 = (JD0 - 2451545.0) * 86400.0
T1 = T0 + 30 * 86400.0
Y0 = np.array([200000.0, 250000.0, 50000.0, -0.6, 0.5, 0.1])
# GMAT default GMs (GmatDefaults.hpp), typed here independently of the package
MU_E, MU_M, MU_S = 398600.4415, 4902.8005821478, 132712440017.99


def independent(thrust_n: float, mass: float) -> np.ndarray:
    from jplephem.ephem import Ephemeris
    import de421

    eph = Ephemeris(de421)
    k = 1.0 / (1.0 + eph.EMRAT)

    def f(t, y):
        dt = (t - T0) / 86400.0  # two-part Julian date for jplephem
        m = eph.position("moon", JD0, dt).ravel()  # geocentric Moon
        emb = eph.position("earthmoon", JD0, dt).ravel()
        s = eph.position("sun", JD0, dt).ravel() - (emb - k * m)  # geocentric Sun
        r, v = y[:3], y[3:]
        a = -MU_E * r / np.linalg.norm(r) ** 3
        for mu, b in ((MU_M, m), (MU_S, s)):
            a = a + mu * ((b - r) / np.linalg.norm(b - r) ** 3 - b / np.linalg.norm(b) ** 3)
        a = a + thrust_n * 1e-3 / mass * v / np.linalg.norm(v)
        return np.r_[v, a]

    return solve_ivp(f, (T0, T1), Y0, method="DOP853", rtol=1e-13, atol=1e-12).y[:, -1]


@pytest.fixture(scope="module")
def prop():
    spec = PropagatorSpec(IntegratorSpec("RungeKutta89"), ForceModelSpec("Earth", ("Luna", "Sun")))
    return Propagator(spec, DE421Ephemeris(), (T0, T1))


@pytest.mark.parametrize("thrust_n", [0.0, 1e-3])
def test_reference_problem_within_one_metre(prop, thrust_n):
    thr = [[ThrustSpec((1, 0, 0), "VNB", thrust_n=thrust_n, isp_s=1000.0)]] if thrust_n else None
    res = prop.start(T0, Y0, [14.0], thrust=thr).advance(T1)
    ref = independent(thrust_n, 14.0)
    assert np.linalg.norm(res.states[0, :3] - ref[:3]) * 1e3 < 1.0  # m
    assert np.linalg.norm(res.states[0, 3:] - ref[3:]) * 1e6 < 1.0  # mm/s
    # the thrust does matter at this level (so the comparison tests the thrust too)
    if thrust_n:
        ballistic = prop.start(T0, Y0, [14.0]).advance(T1).states[0, :3]
        assert np.linalg.norm(ballistic - res.states[0, :3]) > 100.0
