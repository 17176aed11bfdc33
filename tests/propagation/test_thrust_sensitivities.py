"""Sensitivities of the propagated state to finite-burn parameters (ThrustScaleFactor, the raw
ThrustDirection1..3) and to the initial mass, propagated with the STM (variational equations).

Truth: central finite differences of the propagation itself (Earth + Moon point masses, VNB,
LVLH and inertial thrust, DecrementMass on, burn switches and coasts), central differences of the
right-hand side in the parameters (with SRP, a Moon-relative VNB origin), and the closed-form
rocket-equation solution of a free-space burn.
"""
import numpy as np
import pytest
from conftest import MOONLIKE, make_table

from missionseq.dynamics.forces import build_model, thrust_table
from missionseq.ephem.constants import BodyConstants
from missionseq.kernels.rhs import ND_STM, NS_COL, rhs
from missionseq.propagation import (ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec, SRPSpec,
                                    ThrustSpec)

Y0 = np.array([20000.0, 25000.0, 5000.0, -2.6, 2.5, 0.3])
M0 = 500.0
D0 = (0.3, 0.9, 0.1)


def earth_moon(table, acc=1e-13):
    spec = PropagatorSpec(IntegratorSpec("RungeKutta89", accuracy=acc), ForceModelSpec("Earth", ("Luna",)))
    return Propagator(spec, table=table)


def engine(axes, sf=0.9, d=D0, key="E", **kw):
    return ThrustSpec(tuple(d), axes, thrust_n=2.0, isp_s=300.0, scale_factor=sf, decrement_mass=True,
                      key=key, **kw)


def final(run_fn, **kw):
    r = run_fn(**kw)
    return np.r_[r.states[0], r.masses[0]], r


def fd_columns(fun, sf=0.9, d=D0, m0=M0, h_m=1e-2, h_p=1e-4):
    """Central differences (7, 5) of ``fun(sf=, d=, m0=) -> [r v m]`` in m0, sf, d1, d2, d3."""
    cols = [(fun(m0=m0 + h_m, sf=sf, d=d) - fun(m0=m0 - h_m, sf=sf, d=d)) / (2 * h_m),
            (fun(m0=m0, sf=sf + h_p, d=d) - fun(m0=m0, sf=sf - h_p, d=d)) / (2 * h_p)]
    for q in range(3):
        dp, dm = np.array(d, float), np.array(d, float)
        dp[q] += h_p
        dm[q] -= h_p
        cols.append((fun(m0=m0, sf=sf, d=tuple(dp)) - fun(m0=m0, sf=sf, d=tuple(dm))) / (2 * h_p))
    return np.column_stack(cols)


def rel_col_errors(S, fd):
    return [np.linalg.norm(S[:, j] - fd[:, j]) / np.linalg.norm(fd[:, j]) for j in range(fd.shape[1])]


@pytest.fixture(scope="module")
def table():
    return make_table(-40 * 86400.0, 40 * 86400.0, MOONLIKE)


@pytest.mark.parametrize("axes", ["VNB", "LVLH", "MJ2000Eq"])
def test_thrusting_arc_against_central_differences(table, axes):
    p = earth_moon(table)
    t1 = 2 * 3600.0
    # a second, untracked thruster fires too: it enters A and da/dm, not the forcing
    other = ThrustSpec((0.0, 0.0, 1.0), "LVLH", thrust_n=0.5, isp_s=250.0, decrement_mass=True, key="F")

    def run(sf=0.9, d=D0, m0=M0, sens=False):
        return p.start(0.0, Y0, [m0], thrust=[[engine(axes, sf, d), other]],
                       sensitivities=[["E"]] if sens else None).advance(t1)

    def fun(**kw):
        return final(run, **kw)[0]

    y, res = final(run, sens=True)
    S = res.sens[0]
    assert S.shape == (7, 5)
    fd = fd_columns(fun)
    errs = rel_col_errors(S, fd)
    assert max(errs) < 1e-7, errs
    # mass: d m / d m0 = 1, and neither the scale factor nor the direction changes the mass flow
    assert S[6, 0] == 1.0
    assert np.all(S[6, 1:] == 0.0)
    assert np.abs(fd[6, 1:]).max() <= 8 * np.spacing(M0) / 2e-4  # rounding of m over other step sequences
    # carrying the sensitivities changes neither the state nor the STM
    plain = p.start(0.0, Y0, [M0], thrust=[[engine(axes), other]], stm=True).advance(t1)
    assert np.array_equal(plain.states, res.states) and np.array_equal(plain.stm, res.stm)


def test_chain_over_burn_switches_and_coasts(table):
    """Burn E (VNB), coast, burn E again together with G (LVLH, tracked), coast: the columns of a
    thruster that is off carry only through the STM part."""
    p = earth_moon(table)

    def run(sf=0.9, d=D0, m0=M0, sens=False, sf_g=1.1):
        g = ThrustSpec((0.2, 1.0, -0.4), "LVLH", thrust_n=1.0, isp_s=220.0, scale_factor=sf_g, decrement_mass=True,
                       key="G")
        r = p.start(0.0, Y0, [m0], thrust=[[engine("VNB", sf, d)]], sensitivities=[["E", "G"]] if sens else None)
        r.advance(1800.0)
        r.set_thrust(None)
        r.advance(9000.0)
        r.set_thrust([[engine("VNB", sf, d), g]])
        r.advance(12600.0)
        r.set_thrust(None)
        return r.advance(30000.0)

    y, res = final(run, sens=True)
    S = res.sens[0]
    assert S.shape == (7, 9)
    lab = p.start(0.0, Y0, [M0], sensitivities=[["E", "G"]]).sens_labels[0]
    assert lab[:3] == [(None, "InitialMass"), ("E", "ThrustScaleFactor"), ("E", "ThrustDirection1")]
    assert lab[5:7] == [("G", "ThrustScaleFactor"), ("G", "ThrustDirection1")]
    fd = fd_columns(lambda **kw: final(run, **kw)[0])
    errs = rel_col_errors(S[:, :5], fd)
    assert max(errs) < 1e-7, errs
    h = 1e-4
    fd_g = (final(run, sf_g=1.1 + h)[0] - final(run, sf_g=1.1 - h)[0]) / (2 * h)
    assert np.linalg.norm(S[:, 5] - fd_g) / np.linalg.norm(fd_g) < 1e-7
    # the same arc split into runs: the 7x7 transition [[Phi, s_m0], [0, 1]] chains them
    r1 = p.start(0.0, Y0, [M0], thrust=[[engine("VNB")]], sensitivities=[["E", "G"]])
    a = r1.advance(1800.0)
    r1.set_thrust(None)
    a = r1.advance(9000.0)
    r2 = p.start(a.t, a.states, a.masses, thrust=[[engine("VNB"), ThrustSpec(
        (0.2, 1.0, -0.4), "LVLH", thrust_n=1.0, isp_s=220.0, scale_factor=1.1, decrement_mass=True, key="G")]],
        sensitivities=[["E", "G"]])
    r2.advance(12600.0)
    r2.set_thrust(None)
    b = r2.advance(30000.0)
    T2 = np.eye(7)
    T2[:6, :6] = b.stm[0]
    T2[:6, 6] = b.sens[0][:6, 0]
    chained = T2 @ a.sens[0]
    chained[:, 1:] += b.sens[0][:, 1:]
    assert np.allclose(chained, S, rtol=1e-9, atol=1e-9 * np.abs(S).max())


def test_key_never_active_has_zero_columns(table):
    p = earth_moon(table, acc=1e-12)
    res = p.start(0.0, Y0, [M0], thrust=[[engine("VNB")]], sensitivities=[["E", "unused"]]).advance(3600.0)
    assert np.all(res.sens[0][:, 5:] == 0.0)
    assert np.any(res.sens[0][:, 1:5] != 0.0)


def test_free_space_burn_matches_the_rocket_equation():
    """No gravity (mu 1e-12), fixed inertial direction: v(t) = v0 + c(t) u with
    c = sf F / |mdot| ln(m0 / m(t)), r(t) = r0 + v0 t + C(t) u, C = int c; mdot = -F / (g Isp)."""
    fm = ForceModelSpec("Earth", constants={"Earth": BodyConstants("Earth", 1e-12, 1.0, 0.0)})
    p = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89", accuracy=1e-13), fm))
    F, isp, g, sf, m0, t = 20.0, 220.0, 9.80665, 0.8, 100.0, 1800.0
    d = np.array([1.0, 2.0, -2.0])
    th = ThrustSpec(tuple(d), "MJ2000Eq", thrust_n=F, isp_s=isp, decrement_mass=True, g=g, scale_factor=sf, key="E")
    y0 = np.array([1e4, 0.0, 0.0, 0.1, 0.2, 0.0])
    res = p.start(0.0, y0, [m0], thrust=[[th]], sensitivities=[["E"]]).advance(t)
    S = res.sens[0]
    q = F / (g * isp)  # |mdot|, kg/s
    m1 = m0 - q * t
    k = sf * F * 1e-3 / q  # km/s
    c = k * np.log(m0 / m1)
    C = k * (t * np.log(m0) - (m1 * np.log(m1) - m1 - m0 * np.log(m0) + m0) / -q)
    u = d / np.linalg.norm(d)
    assert np.allclose(res.states[0, 3:], y0[3:] + c * u, rtol=1e-12)
    assert np.allclose(res.states[0, :3], y0[:3] + y0[3:] * t + C * u, rtol=1e-12)
    # mass bookkeeping: dm/dm0 = 1, dm/dsf = 0 (the scale factor does not change the mass flow)
    assert S[6, 0] == 1.0 and S[6, 1] == 0.0
    # d/dsf: c and C are linear in sf
    assert np.allclose(S[3:6, 1], c / sf * u, rtol=1e-11)
    assert np.allclose(S[:3, 1], C / sf * u, rtol=1e-11)
    # d/dm0 of the closed forms (m1 = m0 - q t)
    dc_dm0 = k * (1.0 / m0 - 1.0 / m1)
    dC_dm0 = k * (t / m0 + np.log(m1 / m0) / q)
    assert np.allclose(S[3:6, 0], dc_dm0 * u, rtol=1e-10)
    assert np.allclose(S[:3, 0], dC_dm0 * u, rtol=1e-10)
    # d/dd: the normalisation's Jacobian (I - u u^T) / |d|
    P = (np.eye(3) - np.outer(u, u)) / np.linalg.norm(d)
    assert np.allclose(S[3:6, 2:5], c * P, rtol=1e-10, atol=1e-13 * c)
    assert np.allclose(S[:3, 2:5], C * P, rtol=1e-10, atol=1e-13 * C)


def test_short_arc_impulsive_limit(table):
    """With gravity, over a short arc the burn is nearly impulsive: dv/dd -> (F/m) dt R (I - u u^T)/|d|,
    dv/dsf -> (F_s/m) dt R u, with an error of first order in dt."""
    p = earth_moon(table)
    y0 = np.array([7000.0, 1200.0, -300.0, -1.1, 7.0, 0.9])
    d = np.array(D0)
    u = d / np.linalg.norm(d)
    V = y0[3:] / np.linalg.norm(y0[3:])
    N = np.cross(y0[:3], y0[3:])
    N /= np.linalg.norm(N)
    R = np.column_stack([V, N, np.cross(V, N)])
    errs = []
    for dt in (60.0, 15.0):
        S = p.start(0.0, y0, [M0], thrust=[[engine("VNB")]], sensitivities=[["E"]]).advance(dt).sens[0]
        a = 2.0e-3 / M0 * dt
        want_d = 0.9 * a * R @ (np.eye(3) - np.outer(u, u)) / np.linalg.norm(d)
        want_s = a * R @ u
        errs.append(max(np.abs(S[3:6, 2:5] - want_d).max() / np.abs(want_d).max(),
                        np.linalg.norm(S[3:6, 1] - want_s) / np.linalg.norm(want_s)))
    assert errs[0] < 0.05
    assert 3.0 < errs[0] / errs[1] < 5.0  # O(dt): a quarter of the arc, a quarter of the error


def test_forcing_against_right_hand_side_differences():
    """da/dp of the kernel (velocity rows of zero sensitivity columns) and da/dm (initial-mass
    column) equal central differences of the plain right-hand side, with SRP and a Moon-relative
    VNB origin."""
    tab = make_table(-2 * 86400.0, 2 * 86400.0, {"Luna": MOONLIKE["Luna"], "Sun": (1.496e8, 365.25 * 86400.0)})
    fm = ForceModelSpec("Earth", ("Luna", "Sun"), srp=SRPSpec(shadow_bodies=()))
    x = np.array([300000.0, 120000.0, 40000.0, -0.4, 0.9, 0.1])
    m = 40.0
    srp = np.array([[1.8, 12.0]])

    def model(sf, d, key="E"):
        ths = [ThrustSpec(tuple(d), "VNB", thrust_n=0.3, isp_s=1500.0, scale_factor=sf, decrement_mass=True,
                          origin="Luna", key=key),
               ThrustSpec((1.0, 0.0, 0.0), "MJ2000Eq", thrust_n=0.1, isp_s=900.0, decrement_mass=True, key="X")]
        thr = thrust_table([ths], 1, tab.bodies, "Earth", [{"E": 1}])
        return build_model(fm, tab, thr, None, srp, 1)

    def plain(sf=0.7, d=D0, mass=m):
        dy = np.empty(7)
        rhs(100.0, np.r_[x, mass], dy, 1, 7, model(sf, d))
        return dy

    nd = ND_STM + NS_COL * 5
    y = np.zeros(nd)
    y[:6], y[6] = x, m
    y[7:ND_STM] = np.eye(6).reshape(36)
    y[ND_STM + 6] = 1.0  # initial-mass column e_m; the others 0
    dy = np.empty(nd)
    rhs(100.0, y, dy, 1, nd, model(0.7, D0))
    assert np.allclose(dy[:7], plain(), rtol=1e-15, atol=0)
    cols = dy[ND_STM:].reshape(5, NS_COL)
    h = 1e-4
    da_dm = (plain(mass=m + h) - plain(mass=m - h)) / (2 * h)
    assert np.allclose(cols[0, 3:6], da_dm[3:6], rtol=1e-8, atol=0)
    da_ds = (plain(sf=0.7 + h) - plain(sf=0.7 - h)) / (2 * h)
    assert np.allclose(cols[1, 3:6], da_ds[3:6], rtol=1e-8, atol=0)
    for q in range(3):
        dp, dm_ = np.array(D0), np.array(D0)
        dp[q] += h
        dm_[q] -= h
        da = (plain(d=dp) - plain(d=dm_)) / (2 * h)
        assert np.allclose(cols[2 + q, 3:6], da[3:6], rtol=1e-7, atol=1e-9 * np.abs(da[3:6]).max())
    assert np.all(cols[:, :3] == 0.0) and np.all(cols[:, 6] == 0.0)  # s_r' = s_v = 0, s_m' = 0


def test_api_checks_and_reset(table):
    p = earth_moon(table, acc=1e-12)
    with pytest.raises(ValueError, match="one per spacecraft"):
        p.start(0.0, Y0, [M0], sensitivities=[["E"], ["E"]])
    with pytest.raises(ValueError, match="twice"):
        p.start(0.0, Y0, [M0], sensitivities=[["E", "E"]])
    stm_only = p.start(0.0, Y0, [M0], thrust=[[engine("VNB")]], stm=True).advance(600.0)
    assert stm_only.sens is None
    run = p.start(0.0, Y0, [M0], thrust=[[engine("VNB")]], sensitivities=[["E"]])
    out = run.advance(600.0)
    assert np.allclose(out.stm, stm_only.stm, rtol=0, atol=0)
    run.reset_stm()
    S = run.sens[0]
    assert S[6, 0] == 1.0 and np.count_nonzero(S) == 1
    assert np.array_equal(run.stm[0], np.eye(6))
