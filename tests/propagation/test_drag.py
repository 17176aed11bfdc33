"""Atmospheric drag in the propagator, against outside truth: Vallado's exponential table, the
pymsis package's own NRLMSISE-00 densities, pyerfa's geodetic conversion, the closed-form decay
of a circular orbit, scipy on a right-hand side written here, and finite differences of the STM."""
import erfa
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from missionseq.dynamics.forces import DragSpec
from missionseq.kernels import drag as kd
from missionseq.kernels import rhs as kr
from missionseq.propagation import ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec

MU = 398600.4415
RE = 6378.1363
FLAT = 0.0033527  # GMAT's Earth flattening
W_EARTH = 7.29211585530066e-5
T0 = 0.0  # J2000: the Earth's pole is the ICRF z axis to 2e-4 rad
CD, AREA, MASS = 2.2, 15.0, 850.0


def drag_prop(model="Exponential", t1=T0 + 86400.0, accuracy=1e-12, **kw):
    fm = ForceModelSpec("Earth", drag=DragSpec(model, **kw))
    return Propagator(PropagatorSpec(IntegratorSpec(accuracy=accuracy), fm), None, (T0 - 3600.0, t1 + 3600.0))


def test_exponential_table_is_vallados():
    # Vallado (4th ed.) Table 8-4 at band bases and inside bands: rho0 exp(-(h - h0)/H)
    assert kd.exponential_density(0.0) == pytest.approx(1.225)
    assert kd.exponential_density(400.0) == pytest.approx(3.725e-12)
    assert kd.exponential_density(425.0) == pytest.approx(3.725e-12 * np.exp(-25.0 / 58.515))
    assert kd.exponential_density(1500.0) == pytest.approx(3.019e-15 * np.exp(-500.0 / 268.0))
    # GMAT's band lookup: 349.99 in the 300 km band, 350 in the 350 km band
    assert kd.exponential_density(349.99) == pytest.approx(2.418e-11 * np.exp(-49.99 / 53.628))
    assert kd.exponential_density(350.0) == pytest.approx(9.518e-12)


@pytest.mark.parametrize("lat,lon,h", [(0.0, 10.0, 400.0), (51.6, -120.0, 350.0), (-89.0, 45.0, 800.0),
                                       (30.0, 179.0, 0.5)])
def test_geodetic_against_erfa(lat, lon, h):
    xyz = erfa.gd2gce(RE, FLAT, np.radians(lon), np.radians(lat), h)
    hh, la, lo = kd.geodetic(np.asarray(xyz), RE, FLAT)
    # GMAT's iteration stops at a 1e-7 rad latitude change: height to about a millimetre
    assert hh == pytest.approx(h, abs=1e-5)
    assert np.degrees(la) == pytest.approx(lat, abs=1e-5)
    assert np.degrees(lo) == pytest.approx(lon, abs=1e-9)


def test_msis_density_is_pymsis():
    from pymsis import msis

    kd.init_msis()
    w = kd.msis_work()
    for date, lon, lat, alt, f107, f107a, ap in [("2020-03-01T06:00", 10.0, 20.0, 400.0, 150.0, 140.0, 15.0),
                                                 ("2015-07-14T18:30", -70.0, -45.0, 250.0, 90.0, 100.0, 4.0),
                                                 ("2003-10-29T00:00", 150.0, 80.0, 700.0, 250.0, 200.0, 300.0)]:
        d = np.datetime64(date)
        ref = msis.calculate(d, lon, lat, alt, f107, f107a, [[ap] * 7], version=0)[..., 0].item()
        doy = int((d.astype("datetime64[D]") - d.astype("datetime64[Y]")).astype(int)) + 1
        sod = float((d - d.astype("datetime64[D]")).astype("timedelta64[s]").astype(int))
        got = kd.msis_density(doy, sod, alt, lat, lon, f107a, f107, ap, *w)
        assert got == pytest.approx(ref, rel=1e-6)


def test_utc_day():
    assert kd.utc_day(-43200.0) == (1, 0.0)  # 2000-01-01 00:00
    doy, sod = kd.utc_day((np.datetime64("2024-12-31T06:00") - np.datetime64("2000-01-01T12:00")).astype(
        "timedelta64[s]").astype(float))
    assert (doy, sod) == (366, 21600.0)  # a leap year's last day


def test_kp_to_ap_is_gmats_table():
    assert kd.kp_to_ap(3.0) == 15.0
    assert kd.kp_to_ap(0.0) == 0.0
    assert kd.kp_to_ap(9.0) == 400.0
    assert kd.kp_to_ap(4.0 + 1.0 / 3.0) == 32.0


def test_acceleration_and_rotating_atmosphere():
    prop = drag_prop()
    m = prop.model(None, 1, drag=np.array([[CD, AREA]]))
    y = np.zeros(7)
    y[:6] = [RE + 400.0, 0.0, 0.0, 0.0, 7.6, 0.0]
    y[6] = MASS
    dy = np.zeros(7)
    kr.rhs(T0, y, dy, 1, 7, m)
    w = m[12][kr.X_DRAGP][kr.DP_W:kr.DP_W + 3]
    assert w == pytest.approx([0.0, 0.0, W_EARTH], abs=2e-8)  # the Earth's rate, about its pole
    vrel = y[3:6] - np.cross(w, y[:3])
    rho = kd.exponential_density(400.0)
    a_drag = -0.5 * CD * AREA / MASS * rho * np.linalg.norm(vrel) * vrel * 1e3
    a_grav = -MU * y[:3] / np.linalg.norm(y[:3]) ** 3
    assert dy[3:6] - a_grav == pytest.approx(a_drag, rel=1e-6, abs=1e-18)
    assert np.linalg.norm(a_drag) > 1e-9  # km/s^2: drag is on


def test_circular_orbit_decay_matches_closed_form():
    # equatorial circular orbit: vrel = v - w r stays tangential, so
    # da/dt = -rho(a - Re) B sqrt(mu a) (1 - w a / v)^2, B = Cd A / m (1e3 per km)
    h0 = 300.0
    a0 = RE + h0
    v0 = np.sqrt(MU / a0)
    t1 = T0 + 86400.0
    prop = drag_prop(t1=t1)
    res = prop.start(T0, [a0, 0, 0, 0, v0, 0], [MASS], drag=[[CD, AREA]]).advance(t1)
    r, v = res.states[0, :3], res.states[0, 3:]
    a_end = 1.0 / (2.0 / np.linalg.norm(r) - v @ v / MU)
    B = CD * AREA / MASS * 1e3

    def dadt(t, a):
        v = np.sqrt(MU / a[0])
        return [-kd.exponential_density(a[0] - RE) * B * np.sqrt(MU * a[0]) * (1 - W_EARTH * a[0] / v) ** 2]

    ref = solve_ivp(dadt, (T0, t1), [a0], rtol=1e-10, atol=1e-9).y[0, -1]
    assert a0 - a_end > 0.5  # km lost in a day at 300 km
    assert a_end == pytest.approx(ref, abs=1e-3 * (a0 - ref))


def test_msis_drag_against_scipy():
    from pymsis import msis

    t1 = T0 + 3 * 3600.0
    prop = drag_prop("NRLMSISE00", t1=t1, f107=120.0, f107a=110.0, kp=2.0)
    y0 = np.array([RE + 350.0, 0.0, 0.0, 0.0, 5.0, 5.8])
    res = prop.start(T0, y0, [MASS], drag=[[CD, AREA]]).advance(t1)
    orient = prop.orientation
    t_utc0 = np.datetime64("2000-01-01T12:00:00") - np.timedelta64(64184, "ms")  # J2000 TDB in UTC

    def f(t, y):
        R, Rd = orient.rotation(t)
        lon, lat, h = erfa.gc2gde(RE, FLAT, R @ y[:3])
        rho = msis.calculate(t_utc0 + np.timedelta64(int(round(t * 1e6)), "us"), np.degrees(lon), np.degrees(lat), h,
                             120.0, 110.0, [[7.0] * 7], version=0)[..., 0].item()
        wbf = -Rd @ R.T
        w = R.T @ np.array([wbf[2, 1], wbf[0, 2], wbf[1, 0]])
        vr = y[3:] - np.cross(w, y[:3])
        a = -MU * y[:3] / np.linalg.norm(y[:3]) ** 3 - 0.5e3 * CD * AREA / MASS * rho * np.linalg.norm(vr) * vr
        return np.r_[y[3:], a]

    ref = solve_ivp(f, (T0, t1), y0, method="DOP853", rtol=1e-11, atol=1e-9).y[:, -1]
    kep = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-12), ForceModelSpec("Earth"))).start(T0, y0).advance(t1)
    assert np.linalg.norm(kep.states[0, :3] - ref[:3]) > 0.1  # drag moves it by more than 100 m in 3 h
    assert np.linalg.norm(res.states[0, :3] - ref[:3]) < 2e-3  # km


@pytest.mark.parametrize("model", ["Exponential", "MSISE90"])
def test_stm_with_drag_against_finite_differences(model):
    t1 = T0 + 5400.0
    prop = drag_prop(model, t1=t1, accuracy=1e-12)
    y0 = np.array([RE + 270.0, 100.0, 50.0, 0.01, 5.98, 4.9])  # inside one band of the exponential table
    run = prop.start(T0, y0, [MASS], drag=[[CD, AREA]], stm=True)
    phi = run.advance(t1).stm[0]
    steps = [1e-3] * 3 + [1e-6] * 3
    fd = np.zeros((6, 6))
    for j in range(6):
        cols = []
        for sgn in (1, -1):
            y = y0.copy()
            y[j] += sgn * steps[j]
            cols.append(prop.start(T0, y, [MASS], drag=[[CD, AREA]]).advance(t1).states[0])
        fd[:, j] = (cols[0] - cols[1]) / (2 * steps[j])
    no_drag = Propagator(PropagatorSpec(IntegratorSpec(accuracy=1e-12), ForceModelSpec("Earth"))).start(
        T0, y0, stm=True).advance(t1).stm[0]
    err = np.abs(phi - fd).max() / np.abs(fd).max()
    assert np.abs(no_drag - fd).max() / np.abs(fd).max() > 20 * err  # the drag partials matter
    assert err < 1e-4


def test_drag_needs_spacecraft_parameters_and_earth():
    with pytest.raises(ValueError, match="Cd, area"):
        drag_prop().start(T0, [RE + 400, 0, 0, 0, 7.7, 0])
    with pytest.raises(ValueError, match="Earth-centred"):
        ForceModelSpec("Mars", drag=DragSpec("Exponential"))
