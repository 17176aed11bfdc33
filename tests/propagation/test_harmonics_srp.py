"""Central-body harmonics and SRP wired into the propagator, against scipy DOP853 on right-hand
sides written here from textbook formulas (J2 in body-fixed axes; cannonball SRP)."""
import numpy as np
import pytest
from kepler import central_differences, kepler_propagate
from scipy.integrate import solve_ivp

from missionseq.dynamics.forces import SRPSpec
from missionseq.dynamics.gravity_field import GravityField
from missionseq.ephem import DE421Ephemeris
from missionseq.propagation import ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec

T0 = (2458484.5 - 2451545.0) * 86400.0
MU = 398600.4415
RE = 6378.1363
J2 = 1.0826269e-3


def j2_field() -> GravityField:
    C = np.zeros((3, 3))
    S = np.zeros((3, 3))
    C[2, 0] = -J2 / np.sqrt(5.0)  # fully normalised C20
    return GravityField("J2", MU, RE, C, S, 2, 0)


def test_j2_in_body_fixed_axes_against_scipy():
    fm = ForceModelSpec("Earth", gravity=j2_field())
    t1 = T0 + 86400.0
    prop = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-12), fm), None, (T0, t1))
    y0 = np.array([7000.0, 0.0, 1000.0, 0.0, 6.7, 3.8])
    res = prop.start(T0, y0).advance(t1)
    orient = prop.orientation

    def f(t, y):
        R, _ = orient.rotation(t)
        rb = R @ y[:3]
        x, yy, z = rb
        r = np.linalg.norm(rb)
        k = 1.5 * J2 * MU * RE**2 / r**5
        abf = -k * np.array([x * (1 - 5 * z * z / r**2), yy * (1 - 5 * z * z / r**2), z * (3 - 5 * z * z / r**2)])
        a = -MU * y[:3] / np.linalg.norm(y[:3]) ** 3 + R.T @ abf
        return np.r_[y[3:], a]

    ref = solve_ivp(f, (T0, t1), y0, method="DOP853", rtol=1e-12, atol=1e-10).y[:, -1]
    assert np.linalg.norm(res.states[0, :3] - ref[:3]) < 1e-3  # km
    # J2 does act: the two-body answer is kilometres away
    kep = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-12), ForceModelSpec("Earth"))).start(T0, y0).advance(t1)
    assert np.linalg.norm(kep.states[0, :3] - ref[:3]) > 10.0


def test_srp_cannonball_against_scipy():
    eph = DE421Ephemeris()
    fm = ForceModelSpec("Earth", ("Sun",), srp=SRPSpec())
    t1 = T0 + 5 * 86400.0
    prop = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-12), fm), eph, (T0, t1))
    y0 = np.array([200000.0, 250000.0, 50000.0, -0.6, 0.5, 0.1])  # far out: no eclipse
    cr, area, mass = 1.8, 4.0, 14.0
    res = prop.start(T0, y0, [mass], srp=[[cr, area]]).advance(t1)
    mu_s = 132712440017.99
    P = 1367.0 / 299792458.0
    au = 149597870.691

    def f(t, y):
        rs = eph.posvel("Sun", "Earth", t)[0]
        r = y[:3]
        d = r - rs
        a = -MU * r / np.linalg.norm(r) ** 3 + mu_s * (-d / np.linalg.norm(d) ** 3 - rs / np.linalg.norm(rs) ** 3)
        a = a + cr * P * area / mass * (au / np.linalg.norm(d)) ** 2 * d / np.linalg.norm(d) * 1e-3
        return np.r_[y[3:], a]

    ref = solve_ivp(f, (T0, t1), y0, method="DOP853", rtol=1e-12, atol=1e-10).y[:, -1]
    assert np.linalg.norm(res.states[0, :3] - ref[:3]) < 1e-3
    nosrp = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-12), ForceModelSpec("Earth", ("Sun",))), eph,
                       (T0, t1)).start(T0, y0).advance(t1)
    assert np.linalg.norm(nosrp.states[0, :3] - ref[:3]) > 0.1


def test_heliocentric_srp_is_a_reduced_solar_mu():
    # Sun-centred, no other bodies (no occulter): cannonball SRP is radial, k / r^2 with
    # k = Cr (flux/c) (A/m) AU^2, so a circular orbit of speed sqrt((mu - k)/r) stays circular and
    # returns after the period 2 pi sqrt(r^3 / (mu - k))
    fm = ForceModelSpec("Sun", (), srp=SRPSpec())
    mu_s = 132712440017.99
    cr, area, mass = 1.8, 40.0, 14.0
    au = 149597870.691
    k = cr * (1367.0 / 299792458.0) * (area / mass) * 1e-3 * au**2
    r0 = 1.2 * au
    period = 2 * np.pi * np.sqrt(r0**3 / (mu_s - k))
    y0 = np.array([r0, 0.0, 0.0, 0.0, np.sqrt((mu_s - k) / r0), 0.0])
    prop = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-12, max_step=86400.0 * 5), fm), DE421Ephemeris(),
                      (T0, T0 + period))
    res = prop.start(T0, y0, [mass], srp=[[cr, area]]).advance(T0 + period)
    assert np.linalg.norm(res.states[0, :3] - y0[:3]) < 1e-6 * r0
    assert abs(np.linalg.norm(res.states[0, :3]) - r0) < 1e-8 * r0
    # without SRP the same start is off the circle: the SRP term is really there
    plain = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-12, max_step=86400.0 * 5), ForceModelSpec("Sun", ())),
                       DE421Ephemeris(), (T0, T0 + period)).start(T0, y0).advance(T0 + period)
    assert np.linalg.norm(plain.states[0, :3] - y0[:3]) > 1e-4 * r0


def test_srp_needs_spacecraft_parameters():
    fm = ForceModelSpec("Earth", ("Sun",), srp=SRPSpec())
    prop = Propagator(PropagatorSpec(IntegratorSpec(), fm), DE421Ephemeris(), (T0, T0 + 100.0))
    with pytest.raises(ValueError, match="Cr"):
        prop.start(T0, [7000.0, 0, 0, 0, 7.5, 0])


def test_stm_with_harmonics_and_srp_against_finite_differences():
    # fixed steps (ErrorControl None): the propagated map is smooth in the initial state, so
    # central differences are a sharp reference for the variational equations. No shadow bodies:
    # the shadow function's own gradient is not in the partials (as in GMAT).
    eph = DE421Ephemeris()
    fm = ForceModelSpec("Earth", ("Luna", "Sun"), gravity=j2_field(), srp=SRPSpec(shadow_bodies=()),
                        error_control="None")
    t1 = T0 + 2 * 3600.0
    ig = IntegratorSpec(initial_step=20.0, min_step=20.0, max_step=20.0)
    prop = Propagator(PropagatorSpec(ig, fm), eph, (T0, t1))
    y0 = np.array([7000.0, 0.0, 1000.0, 0.0, 6.7, 3.8])
    kw = dict(srp=[[1.5, 20.0]])
    phi = prop.start(T0, y0, [10.0], stm=True, **kw).advance(t1).stm[0]
    fd = central_differences(lambda y: prop.start(T0, y, [10.0], **kw).advance(t1).states[0], y0, 1e-3, 1e-6)
    assert np.abs(phi - fd).max() / np.abs(fd).max() < 1e-7
    # and J2 matters for the STM at this level (so its partials are being tested)
    fm0 = ForceModelSpec("Earth", ("Luna", "Sun"), srp=SRPSpec(shadow_bodies=()), error_control="None")
    phi0 = Propagator(PropagatorSpec(ig, fm0), eph, (T0, t1)).start(T0, y0, [10.0], stm=True, **kw).advance(t1).stm[0]
    assert np.abs(phi0 - fd).max() / np.abs(fd).max() > 1e-4


def test_stm_two_body_against_analytic_kepler():
    y0 = np.array([7000.0, 0.0, 1000.0, 0.0, 6.7, 3.8])
    dt = 7200.0
    prop = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-13), ForceModelSpec("Earth")))
    phi = prop.start(0.0, y0, stm=True).advance(dt).stm[0]
    fd = central_differences(lambda y: np.concatenate(kepler_propagate(y[:3], y[3:], MU, dt)), y0, 1e-2, 1e-5)
    assert np.abs(phi - fd).max() / np.abs(fd).max() < 1e-8


def test_mars_j2_in_gmats_iau_axes_against_scipy():
    """Harmonics about Mars: the field turns with GMAT's linear IAU rotation of Mars (the frames
    package's ``iau_body_rotation``, written independently of the kernel's Chebyshev table)."""
    from missionseq.frames.orientation import iau_body_rotation

    mu, re, j2 = 42828.37, 3396.0, 1.9555e-3  # Mars (GMAT's mu and radius; J2 of the Mars50c class)
    C = np.zeros((3, 3))
    C[2, 0] = -j2 / np.sqrt(5.0)
    field_ = GravityField("MarsJ2", mu, re, C, np.zeros((3, 3)), 2, 0)
    fm = ForceModelSpec("Mars", gravity=field_)
    t1 = T0 + 86400.0
    prop = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-12), fm), None, (T0, t1))
    y0 = np.array([4000.0, 0.0, 1500.0, 0.0, 2.9, 1.4])
    res = prop.start(T0, y0).advance(t1)

    def f(t, y):
        R, _ = iau_body_rotation("Mars", t)
        rb = R @ y[:3]
        x, yy, z = rb
        r = np.linalg.norm(rb)
        k = 1.5 * j2 * mu * re**2 / r**5
        abf = -k * np.array([x * (1 - 5 * z * z / r**2), yy * (1 - 5 * z * z / r**2), z * (3 - 5 * z * z / r**2)])
        return np.r_[y[3:], -mu * y[:3] / np.linalg.norm(y[:3]) ** 3 + R.T @ abf]

    ref = solve_ivp(f, (T0, t1), y0, method="DOP853", rtol=1e-12, atol=1e-10).y[:, -1]
    assert np.linalg.norm(res.states[0, :3] - ref[:3]) < 1e-3  # km
    kep = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-12), ForceModelSpec("Mars"))).start(T0, y0).advance(t1)
    assert np.linalg.norm(kep.states[0, :3] - ref[:3]) > 10.0  # J2 acts
