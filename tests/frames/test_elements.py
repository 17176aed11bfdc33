"""Tests of missionseq.frames.elements against textbook values and analytic identities."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from missionseq.frames.elements import (
    ORBIT_PARAMETERS,
    cartesian_to_keplerian,
    eccentric_to_true_anomaly,
    geodetic_latitude_altitude,
    gmat_fix_sma_ecc_signs,
    hyperbolic_to_true_anomaly,
    keplerian_to_cartesian,
    mean_to_true_anomaly,
    orbit_parameter,
    true_to_eccentric_anomaly,
    true_to_hyperbolic_anomaly,
    true_to_mean_anomaly,
)
from missionseq.frames.errors import ElementsError

MU_E = 398600.4415
MU_VALLADO = 398600.4418


# --------------------------------------------------------------------------- textbook cases
def test_vallado_example_2_5_rv2coe():
    # Vallado, Fundamentals of Astrodynamics and Applications, 4th ed. (2013), Example 2-5.
    k = cartesian_to_keplerian([6524.834, 6862.875, 6448.296, 4.901327, 5.533756, -1.976341], MU_VALLADO)
    assert k.SMA == pytest.approx(36127.343, abs=0.01)
    assert k.ECC == pytest.approx(0.832853, abs=1e-6)
    assert k.INC == pytest.approx(87.870, abs=1e-3)
    assert k.RAAN == pytest.approx(227.898, abs=1e-3)
    assert k.AOP == pytest.approx(53.38, abs=0.01)
    assert k.TA == pytest.approx(92.335, abs=1e-3)


def test_vallado_example_2_6_coe2rv():
    # Vallado 4th ed., Example 2-6: p = 11067.790 km, e = 0.83285, i = 87.87, RAAN = 227.89,
    # AOP = 53.38, TA = 92.335 deg -> r = (6525.368, 6861.532, 6449.119) km,
    # v = (4.902279, 5.533140, -1.975710) km/s.
    p, e = 11067.790, 0.83285
    s = keplerian_to_cartesian(p / (1 - e * e), e, 87.87, 227.89, 53.38, 92.335, MU_VALLADO)
    np.testing.assert_allclose(s[:3], [6525.368, 6861.532, 6449.119], atol=2e-3)
    np.testing.assert_allclose(s[3:], [4.902279, 5.533140, -1.975710], atol=2e-6)


def test_curtis_example_4_3_retrograde():
    # Curtis, Orbital Mechanics for Engineering Students, Example 4.3 (mu = 398600).
    k = cartesian_to_keplerian([-6045, -3490, 2500], [-3.457, 6.618, 2.533], 398600.0)
    assert k.INC == pytest.approx(153.2, abs=0.05)
    assert k.RAAN == pytest.approx(255.3, abs=0.05)
    assert k.ECC == pytest.approx(0.1712, abs=1e-4)
    assert k.AOP == pytest.approx(20.07, abs=0.01)
    assert k.TA == pytest.approx(28.45, abs=0.01)
    assert k.SMA == pytest.approx(8788, abs=1)
    assert orbit_parameter("OrbitPeriod", np.r_[[-6045, -3490, 2500], [-3.457, 6.618, 2.533]], 398600.0) == \
        pytest.approx(2.278 * 3600, rel=1e-3)
    assert orbit_parameter("HMAG", [-6045, -3490, 2500, -3.457, 6.618, 2.533]) == pytest.approx(58310, rel=1e-4)


def test_curtis_example_4_7_hyperbolic():
    # Curtis Example 4.7: h = 80000 km^2/s, e = 1.4, i = 30, RAAN = 40, AOP = 60, TA = 30 deg.
    mu, h, e = 398600.0, 80000.0, 1.4
    a = h * h / mu / (1 - e * e)
    assert a < 0
    s = keplerian_to_cartesian(a, e, 30, 40, 60, 30, mu)
    # the book prints 4 significant digits: agree to half a unit of the last digit
    assert np.all(np.abs(s[:3] - [-4040, 4815, 3629]) <= 0.5)
    assert np.all(np.abs(s[3:] - [-10.39, -4.772, 1.744]) <= [5e-3, 5e-4, 5e-4])
    k = cartesian_to_keplerian(s, mu)
    assert k.SMA == pytest.approx(a, rel=1e-12)
    assert k.TA == pytest.approx(30.0, abs=1e-10)
    # hyperbolic anomaly from tanh(H/2) = sqrt((e-1)/(e+1)) tan(nu/2)
    H = 2 * np.arctanh(np.sqrt((e - 1) / (e + 1)) * np.tan(np.radians(15)))
    assert k.HA == pytest.approx(np.degrees(H), rel=1e-12)
    assert k.MA == pytest.approx(np.degrees(e * np.sinh(H) - H), rel=1e-12)
    assert k.EA == 0.0  # GMAT reports EA = 0 for hyperbolas
    assert orbit_parameter("OrbitPeriod", s, mu) == 0.0
    assert orbit_parameter("C3Energy", s, mu) == pytest.approx(-mu / a, rel=1e-12)
    assert orbit_parameter("RadPer", s, mu) == pytest.approx(h * h / mu / (1 + e), rel=1e-12)


# --------------------------------------------------------------------------- round trips
def _rel(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b))


@settings(max_examples=200, deadline=None)
@given(
    sma=st.floats(6600, 500000),
    ecc=st.one_of(st.just(0.0), st.floats(1e-9, 0.95)),
    inc=st.floats(0.0, 180.0),
    raan=st.floats(0.0, 359.999),
    aop=st.floats(0.0, 359.999),
    ta=st.floats(0.0, 359.999),
)
def test_roundtrip_state_elliptic(sma, ecc, inc, raan, aop, ta):
    s = keplerian_to_cartesian(sma, ecc, inc, raan, aop, ta, MU_E)
    k = cartesian_to_keplerian(s, MU_E)
    s2 = keplerian_to_cartesian(k.SMA, k.ECC, k.INC, k.RAAN, k.AOP, k.TA, MU_E)
    assert _rel(s2[:3], s[:3]) < 1e-12
    assert _rel(s2[3:], s[3:]) < 1e-12


@settings(max_examples=100, deadline=None)
@given(
    rp=st.floats(6600, 50000),
    ecc=st.floats(1.01, 5.0),
    inc=st.floats(0.0, 180.0),
    raan=st.floats(0.0, 359.0),
    aop=st.floats(0.0, 359.0),
    frac=st.floats(-0.95, 0.95),
)
def test_roundtrip_state_hyperbolic(rp, ecc, inc, raan, aop, frac):
    sma = rp / (1 - ecc)
    ta = frac * np.degrees(np.arccos(-1 / ecc))
    s = keplerian_to_cartesian(sma, ecc, inc, raan, aop, ta, MU_E)
    k = cartesian_to_keplerian(s, MU_E)
    assert k.SMA < 0
    s2 = keplerian_to_cartesian(k.SMA, k.ECC, k.INC, k.RAAN, k.AOP, k.TA, MU_E)
    assert _rel(s2[:3], s[:3]) < 1e-11
    assert _rel(s2[3:], s[3:]) < 1e-11


def test_below_gmat_circular_threshold_periapsis_is_dropped():
    # 0 < ECC < 1e-11 counts as circular (GMAT): AOP is reported 0 and the periapsis direction is
    # lost, so the state comes back only to O(ECC), not to round-off
    s = keplerian_to_cartesian(6600.0, 2.8e-12, 0.0, 0.0, 50.0, 0.0, MU_E)
    k = cartesian_to_keplerian(s, MU_E)
    assert k.AOP == 0.0 and k.TA == pytest.approx(50.0, abs=1e-9)
    s2 = keplerian_to_cartesian(k.SMA, k.ECC, k.INC, k.RAAN, k.AOP, k.TA, MU_E)
    assert _rel(s2, s) < 1e-10


def test_roundtrip_elements_well_conditioned_batch():
    rng = np.random.default_rng(1)
    n = 500
    el = np.column_stack([
        rng.uniform(7000, 60000, n), rng.uniform(0.01, 0.9, n), rng.uniform(1, 179, n),
        rng.uniform(0, 360, n), rng.uniform(0, 360, n), rng.uniform(0, 360, n)])
    s = keplerian_to_cartesian(*el.T, MU_E)
    assert s.shape == (n, 6)
    k = cartesian_to_keplerian(s, MU_E)
    np.testing.assert_allclose(k.SMA, el[:, 0], rtol=1e-12)
    np.testing.assert_allclose(k.ECC, el[:, 1], rtol=1e-11)
    np.testing.assert_allclose(k.INC, el[:, 2], atol=1e-10)
    for got, want in ((k.RAAN, el[:, 3]), (k.AOP, el[:, 4]), (k.TA, el[:, 5])):
        d = (got - want + 180) % 360 - 180
        assert np.max(np.abs(d)) < 1e-9
    # batch equals element-wise
    one = cartesian_to_keplerian(s[7], MU_E)
    assert one.TA == k.TA[7] and one.SMA == k.SMA[7]


def test_anomaly_input_types_roundtrip():
    for ecc, sma in ((0.3, 9000.0), (0.9, 40000.0), (2.5, -8000.0)):
        s = keplerian_to_cartesian(sma, ecc, 28.5, 10, 20, 75.0, MU_E)
        k = cartesian_to_keplerian(s, MU_E)
        kind = "HA" if ecc > 1 else "EA"
        for anom_type, val in (("MA", k.MA), (kind, k.HA if ecc > 1 else k.EA)):
            s2 = keplerian_to_cartesian(sma, ecc, 28.5, 10, 20, val, MU_E, anomaly_type=anom_type)
            assert _rel(s2, s) < 1e-12


def test_kepler_equation_solution_satisfies_equation():
    rng = np.random.default_rng(3)
    e = rng.uniform(0, 0.99, 1000)
    M = rng.uniform(0, 360, 1000)
    nu = mean_to_true_anomaly(M, e)
    E = np.radians(true_to_eccentric_anomaly(nu, e))
    d = (np.degrees(E - e * np.sin(E)) - M + 180) % 360 - 180
    assert np.max(np.abs(d)) < 1e-9
    eh = rng.uniform(1.05, 10, 1000)
    Mh = rng.uniform(-200, 200, 1000)
    nuh = mean_to_true_anomaly(Mh, eh)
    H = np.radians(true_to_hyperbolic_anomaly(nuh, eh))
    np.testing.assert_allclose(np.degrees(eh * np.sinh(H) - H), Mh, atol=1e-9)
    np.testing.assert_allclose(true_to_mean_anomaly(nuh, eh), Mh, atol=1e-9)
    np.testing.assert_allclose(hyperbolic_to_true_anomaly(np.degrees(H), eh), nuh, atol=1e-9)
    np.testing.assert_allclose(eccentric_to_true_anomaly(np.degrees(E), e), nu, atol=1e-9)


# --------------------------------------------------------------------------- GMAT singular conventions
def test_circular_inclined_aop_zero_ta_is_argument_of_latitude():
    s = keplerian_to_cartesian(7000.0, 0.0, 45.0, 30.0, 0.0, 100.0, MU_E)
    k = cartesian_to_keplerian(s, MU_E)
    assert k.ECC < 1e-11
    assert k.AOP == 0.0
    assert k.RAAN == pytest.approx(30.0, abs=1e-10)
    assert k.TA == pytest.approx(100.0, abs=1e-10)
    # also when given a nonzero AOP: TA absorbs it (argument of latitude)
    k2 = cartesian_to_keplerian(keplerian_to_cartesian(7000.0, 0.0, 45.0, 30.0, 50.0, 100.0, MU_E), MU_E)
    assert k2.AOP == 0.0 and k2.TA == pytest.approx(150.0, abs=1e-10)


def test_equatorial_eccentric_raan_zero_aop_is_longitude_of_periapsis():
    s = keplerian_to_cartesian(9000.0, 0.2, 0.0, 40.0, 30.0, 10.0, MU_E)
    k = cartesian_to_keplerian(s, MU_E)
    assert k.INC == 0.0 and k.RAAN == 0.0
    assert k.AOP == pytest.approx(70.0, abs=1e-10)
    assert k.TA == pytest.approx(10.0, abs=1e-10)
    # retrograde: GMAT negates the longitude of periapsis (GMT-4446)
    s = keplerian_to_cartesian(9000.0, 0.2, 180.0, 0.0, 30.0, 10.0, MU_E)
    k = cartesian_to_keplerian(s, MU_E)
    assert k.INC == pytest.approx(180.0, abs=1e-12) and k.RAAN == 0.0
    assert k.AOP == pytest.approx(30.0, abs=1e-10)
    ang = np.degrees(np.arctan2(s[1], s[0])) % 360  # r is at angle -(AOP+TA) in the XY plane
    assert ang == pytest.approx((-(30.0 + 10.0)) % 360, abs=1e-10)


def test_circular_equatorial_ta_is_true_longitude():
    r = 7000.0
    v = np.sqrt(MU_E / r)
    lon = np.radians(123.0)
    s = np.array([r * np.cos(lon), r * np.sin(lon), 0, -v * np.sin(lon), v * np.cos(lon), 0])
    k = cartesian_to_keplerian(s, MU_E)
    assert (k.RAAN, k.AOP) == (0.0, 0.0)
    assert k.TA == pytest.approx(123.0, abs=1e-10)
    sr = s.copy()
    sr[3:] *= -1  # retrograde: TA = -longitude
    k = cartesian_to_keplerian(sr, MU_E)
    assert k.TA == pytest.approx(360 - 123.0, abs=1e-10)
    np.testing.assert_allclose(keplerian_to_cartesian(k.SMA, k.ECC, k.INC, k.RAAN, k.AOP, k.TA, MU_E), sr,
                               rtol=0, atol=1e-9)


def test_errors_parabolic_and_singular():
    r = 7000.0
    vesc = np.sqrt(2 * MU_E / r)
    with pytest.raises(ElementsError, match="parabolic"):
        cartesian_to_keplerian([r, 0, 0, 0, vesc, 0], MU_E)
    with pytest.raises(ElementsError, match="singular"):
        cartesian_to_keplerian([r, 0, 0, 1.0, 0, 0], MU_E)  # rectilinear
    with pytest.raises(ElementsError):
        keplerian_to_cartesian(7000, 1.5, 0, 0, 0, 0, MU_E)  # SMA sign
    with pytest.raises(ElementsError, match="asymptote"):
        keplerian_to_cartesian(-7000, 1.5, 0, 0, 0, 179.0, MU_E)
    assert gmat_fix_sma_ecc_signs(7000, 1.5)[:2] == (-7000, 1.5)
    assert gmat_fix_sma_ecc_signs(-7000, -0.5)[:2] == (7000, 0.5)


# --------------------------------------------------------------------------- parameters
def test_energy_period_vis_viva_identities():
    rng = np.random.default_rng(5)
    el = np.column_stack([rng.uniform(7000, 50000, 50), rng.uniform(0, 0.8, 50), rng.uniform(0, 180, 50),
                          rng.uniform(0, 360, 50), rng.uniform(0, 360, 50), rng.uniform(0, 360, 50)])
    s = keplerian_to_cartesian(*el.T, MU_E)
    a, e = el[:, 0], el[:, 1]
    np.testing.assert_allclose(orbit_parameter("Energy", s, MU_E), -MU_E / (2 * a), rtol=1e-12)
    np.testing.assert_allclose(orbit_parameter("C3Energy", s, MU_E), -MU_E / a, rtol=1e-11)
    np.testing.assert_allclose(orbit_parameter("OrbitPeriod", s, MU_E), 2 * np.pi * np.sqrt(a**3 / MU_E), rtol=1e-12)
    np.testing.assert_allclose(orbit_parameter("MM", s, MU_E), np.sqrt(MU_E / a**3), rtol=1e-12)
    np.testing.assert_allclose(orbit_parameter("RadPer", s, MU_E), a * (1 - e), rtol=1e-11)
    np.testing.assert_allclose(orbit_parameter("RadApo", s, MU_E), a * (1 + e), rtol=1e-11)
    rp, ra = a * (1 - e), a * (1 + e)
    # vis-viva at the apsides
    np.testing.assert_allclose(orbit_parameter("VelPeriapsis", s, MU_E), np.sqrt(MU_E * (2 / rp - 1 / a)), rtol=1e-11)
    np.testing.assert_allclose(orbit_parameter("VelApoapsis", s, MU_E), np.sqrt(MU_E * (2 / ra - 1 / a)), rtol=1e-10)
    # angular momentum: h = sqrt(mu p), and its direction
    p = a * (1 - e**2)
    np.testing.assert_allclose(orbit_parameter("HMAG", s), np.sqrt(MU_E * p), rtol=1e-12)
    np.testing.assert_allclose(orbit_parameter("SemilatusRectum", s, MU_E), p, rtol=1e-11)
    hz = orbit_parameter("HZ", s)
    np.testing.assert_allclose(hz, np.sqrt(MU_E * p) * np.cos(np.radians(el[:, 2])), atol=1e-6 * np.max(np.sqrt(MU_E * p)))
    hx, hy = orbit_parameter("HX", s), orbit_parameter("HY", s)
    np.testing.assert_allclose(np.arctan2(hx, -hy) % (2 * np.pi), np.radians(el[:, 3]), atol=1e-9)
    np.testing.assert_allclose(orbit_parameter("RMAG", s), p / (1 + e * np.cos(np.radians(el[:, 5]))), rtol=1e-12)
    np.testing.assert_allclose(orbit_parameter("TA", s, MU_E), el[:, 5], atol=1e-8)
    np.testing.assert_allclose(orbit_parameter("INC", s, MU_E), el[:, 2], atol=1e-10)


def test_outgoing_asymptote_dla_rla():
    # Equatorial hyperbola, periapsis on +X, prograde: outgoing asymptote at TA_inf = acos(-1/e)
    mu, e, rp = MU_E, 2.0, 7000.0
    s = keplerian_to_cartesian(rp / (1 - e), e, 0.0, 0.0, 0.0, 0.0, mu)
    assert orbit_parameter("DLA", s, mu) == pytest.approx(0.0, abs=1e-10)
    assert orbit_parameter("RLA", s, mu) == pytest.approx(np.degrees(np.arccos(-1 / e)), abs=1e-9)
    # the asymptote is the limit of the velocity direction far out on the trajectory
    s_far = keplerian_to_cartesian(rp / (1 - e), e, 35.0, 70.0, 15.0, 119.9, mu)
    s0 = keplerian_to_cartesian(rp / (1 - e), e, 35.0, 70.0, 15.0, 10.0, mu)
    vdir = s_far[3:] / np.linalg.norm(s_far[3:])
    assert orbit_parameter("DLA", s0, mu) == pytest.approx(np.degrees(np.arcsin(vdir[2])), abs=0.05)
    assert orbit_parameter("RLA", s0, mu) == pytest.approx(np.degrees(np.arctan2(vdir[1], vdir[0])), abs=0.05)
    assert np.isnan(orbit_parameter("DLA", keplerian_to_cartesian(8000, 0.1, 0, 0, 0, 0, mu), mu))


def test_beta_angle():
    s = keplerian_to_cartesian(7000, 0.0, 90.0, 0.0, 0.0, 0.0, MU_E)  # orbit normal along -Y
    assert orbit_parameter("BetaAngle", s, MU_E, sun_unit=[0, -1, 0]) == pytest.approx(90.0)
    assert orbit_parameter("BetaAngle", s, MU_E, sun_unit=[1, 0, 0]) == pytest.approx(0.0, abs=1e-12)


def test_geodetic_altitude_latitude():
    R, f = 6378.1363, 0.0033527
    b = R * (1 - f)
    lat, alt = geodetic_latitude_altitude([R + 100.0, 0, 0], R, f)
    assert lat == pytest.approx(0.0) and alt == pytest.approx(100.0, abs=1e-9)
    lat, alt = geodetic_latitude_altitude([0, 0, b + 250.0], R, f)
    assert lat == pytest.approx(90.0) and alt == pytest.approx(250.0, abs=1e-9)
    # a point at geodetic latitude phi and height h (standard ellipsoid formula)
    phi, h = np.radians(37.0), 412.0
    e2 = 2 * f - f * f
    N = R / np.sqrt(1 - e2 * np.sin(phi) ** 2)
    r = [(N + h) * np.cos(phi), 0.0, (N * (1 - e2) + h) * np.sin(phi)]
    lat, alt = geodetic_latitude_altitude(r, R, f)
    assert lat == pytest.approx(37.0, abs=1e-10) and alt == pytest.approx(412.0, abs=1e-8)
    assert orbit_parameter("Altitude", np.r_[r, 0, 0, 0], radius=R, flattening=f) == pytest.approx(412.0, abs=1e-8)
    with pytest.raises(ValueError):
        orbit_parameter("Altitude", np.r_[r, 0, 0, 0])


def test_registry_lists_required_parameters():
    need = "SMA ECC INC RAAN AOP TA MA EA HA RadPer RadApo RMAG VMAG Energy C3Energy OrbitPeriod HMAG HX HY HZ Altitude"
    assert set(need.split()) <= set(ORBIT_PARAMETERS)
    assert ORBIT_PARAMETERS["X"].dependency == "CoordinateSystem"
    assert ORBIT_PARAMETERS["SMA"].dependency == "CelestialBody"
    for info in ORBIT_PARAMETERS.values():
        s = keplerian_to_cartesian([7000.0, 8000.0], [0.1, 0.2], 30, 40, 50, [60, 70], MU_E)
        kw = dict(radius=6378.0, flattening=0.0, sun_unit=[1.0, 0, 0])
        out = orbit_parameter(info.name, s, MU_E, **kw)
        assert np.shape(out) == (2,), info.name
        assert orbit_parameter(info.name, s[1], MU_E, **kw) == pytest.approx(out[1], rel=1e-14, abs=1e-14, nan_ok=True)
