"""Point masses (synthetic Chebyshev ephemeris), finite burns and the STM, against independent truth:
scipy's DOP853 on a hand-written right-hand side, the rocket equation, finite differences."""
import numpy as np
import pytest
from conftest import MOONLIKE, circular_body
from kepler import central_differences
from scipy.integrate import solve_ivp

from missionseq.ephem.constants import BodyConstants
from missionseq.propagation import (ForceModelSpec, IntegratorSpec, MassDepletedError, Propagator,
                                    PropagatorSpec, ThrustSpec)

MU_E = 398600.4415
MU_M = 4902.8005821478
G0_GMAT = 9.81


def earth_moon_prop(table, typ="RungeKutta89", acc=1e-12, **fm):
    spec = PropagatorSpec(IntegratorSpec(typ, accuracy=acc), ForceModelSpec("Earth", ("Luna",), **fm))
    return Propagator(spec, table=table)


def scipy_earth_moon(t0, y0, t1, thrust=None):
    rad, per = MOONLIKE["Luna"]

    def f(t, y):
        r, v = y[:3], y[3:6]
        rm = circular_body(np.array([t]), rad, per)[0]
        d = rm - r
        a = -MU_E * r / np.linalg.norm(r) ** 3 + MU_M * (d / np.linalg.norm(d) ** 3 - rm / np.linalg.norm(rm) ** 3)
        dm = 0.0
        if thrust is not None:
            F, isp, m = thrust[0], thrust[1], y[6]
            a = a + F * 1e-3 / m * v / np.linalg.norm(v)
            dm = -F / (G0_GMAT * isp)
        return np.r_[v, a, dm]

    return solve_ivp(f, (t0, t1), y0, method="DOP853", rtol=1e-13, atol=1e-12).y[:, -1]


Y0 = np.array([200000.0, 250000.0, 50000.0, -0.6, 0.5, 0.1])


def test_point_mass_moon_against_scipy(moon_table):
    t1 = 10 * 86400.0
    res = earth_moon_prop(moon_table).start(0.0, Y0).advance(t1)
    ref = scipy_earth_moon(0.0, np.r_[Y0, 14.0], t1)
    assert np.linalg.norm(res.states[0, :3] - ref[:3]) < 1e-3  # km


def test_vnb_burn_with_mass_flow_against_scipy_and_backward(moon_table):
    th = ThrustSpec((1.0, 0.0, 0.0), "VNB", thrust_n=0.05, isp_s=3000.0, decrement_mass=True)
    p = earth_moon_prop(moon_table)
    run = p.start(0.0, Y0, [14.0], thrust=[[th]])
    t1 = 3 * 86400.0
    res = run.advance(t1)
    ref = scipy_earth_moon(0.0, np.r_[Y0, 14.0], t1, thrust=(0.05, 3000.0))
    assert np.linalg.norm(res.states[0, :3] - ref[:3]) < 1e-3
    assert res.masses[0] == pytest.approx(ref[6], rel=1e-12)
    # backward with the same (forward-time) thrust: returns to the start, mass increases back
    back = run.advance(0.0)
    assert np.linalg.norm(back.states[0, :3] - Y0[:3]) < 1e-4
    assert back.masses[0] == pytest.approx(14.0, rel=1e-12)
    assert np.all(np.diff(back.samples_masses[:, 0]) > 0)
    # flipping the thrust for BackProp would be wrong: a braking burn backwards ends elsewhere
    run2 = p.start(t1, res.states, res.masses, thrust=[[ThrustSpec((-1.0, 0, 0), "VNB", thrust_n=0.05,
                                                                    isp_s=3000.0, decrement_mass=True)]])
    assert np.linalg.norm(run2.advance(0.0).states[0, :3] - Y0[:3]) > 100.0


def test_rocket_equation_free_space():
    # mu tiny: a free-space burn along a fixed inertial direction
    fm = ForceModelSpec("Earth", constants={"Earth": BodyConstants("Earth", 1e-12, 1.0, 0.0)})
    p = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89"), fm))
    th = ThrustSpec((0.0, 0.6, 0.8), "MJ2000Eq", thrust_n=20.0, isp_s=220.0, decrement_mass=True, g=9.80665)
    m0 = 100.0
    v0 = np.array([1e4, 0.0, 0.0, 0.0, 0.0, 0.0])
    res = p.start(0.0, v0, [m0], thrust=[[th]]).advance(1800.0)
    m1 = res.masses[0]
    assert m1 == pytest.approx(m0 - 20.0 / (9.80665 * 220.0) * 1800.0, rel=1e-13)
    dv = np.linalg.norm(res.states[0, 3:]) * 1e3
    assert dv == pytest.approx(220.0 * 9.80665 * np.log(m0 / m1), rel=1e-10)
    assert np.allclose(res.states[0, 3:] / np.linalg.norm(res.states[0, 3:]), [0, 0.6, 0.8], atol=1e-12)


def test_mass_flow_follows_the_float_epochs_at_a_modern_epoch():
    # at 2025 (TDB ~7.9e8 s past J2000) an epoch's ulp is 1.2e-7 s: every step must integrate over
    # exactly the representable interval it advances, so the mass spent equals mdot times the
    # elapsed float time at every step (no drift of half an ulp per step)
    fm = ForceModelSpec("Earth", constants={"Earth": BodyConstants("Earth", 1e-12, 1.0, 0.0)})
    p = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89", max_step=7.3), fm))
    th = ThrustSpec((0.0, 0.6, 0.8), "MJ2000Eq", thrust_n=20.0, isp_s=220.0, decrement_mass=True, g=9.80665)
    mdot = 20.0 / (9.80665 * 220.0)
    t0 = 789008643.568
    res = p.start(t0, np.array([1e4, 0.0, 0.0, 0.0, 0.0, 0.0]), [100.0], thrust=[[th]]).advance(t0 + 300.0)
    assert res.nsteps >= 40
    spent = 100.0 - res.samples_masses[:, 0]
    np.testing.assert_allclose(spent, mdot * (res.samples_t - t0), rtol=0, atol=1e-12)


def test_duty_cycle_and_scale_factor_gmat_semantics():
    th = ThrustSpec((1, 0, 0), "VNB", thrust_n=2.0, isp_s=200.0, duty_cycle=0.5, scale_factor=0.8,
                    decrement_mass=True)
    assert th.applied_thrust_n == pytest.approx(0.8)
    assert th.mass_flow == pytest.approx(-0.5 * 2.0 / (9.81 * 200.0))


def test_fuel_depletion_raises_with_located_epoch():
    p = Propagator(PropagatorSpec(IntegratorSpec(), ForceModelSpec("Earth")))
    th = ThrustSpec((1, 0, 0), "VNB", thrust_n=10.0, isp_s=200.0, decrement_mass=True)
    mdot = 10.0 / (9.81 * 200.0)
    run = p.start(0.0, [42164.0, 0, 0, 0, 3.07, 0], [100.0], thrust=[[th]], mass_limits=[99.0])
    with pytest.raises(MassDepletedError) as ei:
        run.advance(3600.0)
    assert ei.value.t == pytest.approx(1.0 / mdot, abs=1e-6)
    assert run.masses[0] == pytest.approx(99.0, abs=1e-9)


@pytest.mark.parametrize("thrust", [None, "VNB"])
def test_stm_against_finite_differences(moon_table, thrust):
    p = earth_moon_prop(moon_table, acc=1e-13)
    thr = None if thrust is None else [[ThrustSpec((0.3, 0.9, 0.1), thrust, thrust_n=0.2, isp_s=3000.0)]]
    t1 = 4 * 86400.0
    res = p.start(0.0, Y0, [14.0], thrust=thr, stm=True).advance(t1)
    phi = res.stm[0]
    fd = central_differences(lambda y: p.start(0.0, y, [14.0], thrust=thr).advance(t1).states[0], Y0, 1e-1, 1e-5)
    assert np.abs(phi - fd).max() / np.abs(fd).max() < 1e-6
    for j in range(6):
        assert np.linalg.norm(phi[:, j] - fd[:, j]) / np.linalg.norm(fd[:, j]) < 1e-5
    # the state itself is unchanged by carrying the STM
    plain = p.start(0.0, Y0, [14.0], thrust=thr).advance(t1).states[0]
    assert np.allclose(res.states[0], plain, atol=1e-6)


def test_impact_with_point_mass_names_the_body(moon_table):
    from missionseq.propagation import ImpactError
    rad, per = MOONLIKE["Luna"]
    rm = circular_body(np.array([0.0]), rad, per)[0]
    # start 5000 km from the moon centre falling towards it
    y0 = np.r_[rm * (1 - 5000.0 / rad), 0.0, 0.0, 0.0]
    y0[3:] = circular_body.__globals__["circular_body_vel"](np.array([0.0]), rad, per)[0] + rm / rad * 0.5
    with pytest.raises(ImpactError) as ei:
        earth_moon_prop(moon_table).start(0.0, y0).advance(86400.0)
    assert ei.value.body == "Luna"
    assert 0 < ei.value.t < 86400.0
