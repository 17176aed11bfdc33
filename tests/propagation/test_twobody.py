"""Two-body propagation against Kepler's equation solved independently (tests/propagation/kepler.py)."""
import numpy as np
import pytest
from kepler import kepler_propagate, period, time_to_periapsis

from missionseq.propagation import (AccuracyError, ForceModelSpec, ImpactError, IntegratorSpec,
                                    Propagator, PropagatorSpec, apoapsis, periapsis, radius_crossing)

MU = 398600.4415
R0 = np.array([7000.0, 1000.0, 200.0])
V0 = np.array([-1.0, 7.2, 1.1])
TYPES = ["RungeKutta89", "PrinceDormand78", "PrinceDormand45", "PrinceDormand853", "RungeKutta56", "RungeKutta68"]


def prop(typ="RungeKutta89", **kw):
    fm = kw.pop("fm", ForceModelSpec("Earth"))
    return Propagator(PropagatorSpec(IntegratorSpec(typ, **kw), fm))


@pytest.mark.parametrize("typ", TYPES)
def test_kepler_ten_orbits(typ):
    P = period(R0, V0, MU)
    rt, vt = kepler_propagate(R0, V0, MU, 10 * P)
    res = prop(typ).start(0.0, np.r_[R0, V0]).advance(10 * P)
    assert res.t == 10 * P
    assert np.linalg.norm(res.states[0, :3] - rt) / np.linalg.norm(rt) < 1e-9
    assert np.linalg.norm(res.states[0, 3:] - vt) / np.linalg.norm(vt) < 1e-9


def test_periapsis_and_apoapsis_timing():
    dt_p = time_to_periapsis(R0, V0, MU)
    P = period(R0, V0, MU)
    run = prop().start(100.0, np.r_[R0, V0])
    res = run.advance(100.0 + 3 * P, events=[periapsis()])
    assert res.fired == 0
    assert abs(res.t - (100.0 + dt_p)) < 1e-7
    # the stop state is integrated: it matches Kepler at the located time
    rt, vt = kepler_propagate(R0, V0, MU, res.t - 100.0)
    assert np.linalg.norm(res.states[0, :3] - rt) < 1e-6
    # next apoapsis half a period later; starting on the periapsis does not re-fire it
    res2 = run.advance(100.0 + 3 * P, events=[periapsis(), apoapsis()])
    assert res2.fired == 1
    assert abs(res2.t - (100.0 + dt_p + P / 2)) < 1e-7
    res3 = run.advance(100.0 + 3 * P, events=[periapsis()])
    assert abs(res3.t - (100.0 + dt_p + P)) < 1e-7


def test_event_with_recorded_samples_and_python_callable():
    rp = 6800.0  # between periapsis 6514 km and apoapsis 7079 km
    run = prop().start(0.0, np.r_[R0, V0])
    res = run.advance(20000.0, events=[radius_crossing(rp, +1)])
    assert res.fired == 0
    assert abs(np.linalg.norm(res.states[0, :3]) - rp) < 1e-6
    assert res.samples_t[0] == 0.0 and res.samples_t[-1] == res.t
    assert np.all(np.diff(res.samples_t) > 0)
    assert np.allclose(res.samples_states[-1], res.states)


@pytest.mark.parametrize("typ", ["RungeKutta89", "PrinceDormand853"])
def test_backprop_returns_to_initial_state(typ):
    run = prop(typ).start(0.0, np.r_[R0, V0], [50.0])
    run.advance(30000.0)
    res = run.advance(0.0, direction=-1)
    assert res.t == 0.0
    assert np.linalg.norm(res.states[0, :3] - R0) < 1e-5
    assert np.all(np.diff(res.samples_t) < 0)


def test_backprop_stops_at_the_previous_periapsis_and_apoapsis():
    # event directions refer to time: the same periapsis event works backwards
    dt_p = time_to_periapsis(R0, V0, MU)
    P = period(R0, V0, MU)
    run = prop().start(0.0, np.r_[R0, V0])
    res = run.advance(-2 * P, events=[periapsis()], direction=-1)
    assert res.fired == 0
    assert abs(res.t - (dt_p - P)) < 1e-7
    res = run.advance(-2 * P, events=[apoapsis()], direction=-1)
    assert abs(res.t - (dt_p - 1.5 * P)) < 1e-7


def test_backprop_direction_mismatch_is_an_error():
    run = prop().start(0.0, np.r_[R0, V0])
    with pytest.raises(ValueError):
        run.advance(-10.0, direction=+1)


def test_fixed_step_min_equals_max():
    # MinStep = MaxStep = 10 s with the accuracy check off (ErrorControl None): RK89 at 10 s
    p = prop("RungeKutta89", min_step=10.0, max_step=10.0, initial_step=10.0,
             fm=ForceModelSpec("Earth", error_control="None"))
    res = p.start(0.0, np.r_[R0, V0]).advance(6000.0)
    assert np.allclose(np.diff(res.samples_t), 10.0)
    rt, _ = kepler_propagate(R0, V0, MU, 6000.0)
    assert np.linalg.norm(res.states[0, :3] - rt) < 1e-7


def test_accuracy_violation_stops_with_clear_error():
    p = prop("PrinceDormand45", min_step=60.0, max_step=60.0, initial_step=60.0, accuracy=1e-13)
    run = p.start(0.0, np.r_[R0, V0])
    with pytest.raises(AccuracyError) as ei:
        run.advance(6000.0)
    assert "Accuracy" in str(ei.value)
    assert ei.value.result.samples_t[0] == 0.0
    # not stopping: accepted at MinStep with the warning semantics
    p2 = prop("PrinceDormand45", min_step=60.0, max_step=60.0, initial_step=60.0, accuracy=1e-13,
              stop_if_accuracy_violated=False)
    assert p2.start(0.0, np.r_[R0, V0]).advance(6000.0).t == 6000.0


def test_impact_with_central_body_located():
    # a ballistic fall: periapsis below the surface
    r0 = np.array([7000.0, 0.0, 0.0])
    v0 = np.array([0.0, 5.0, 0.0])
    run = prop().start(0.0, np.r_[r0, v0])
    with pytest.raises(ImpactError) as ei:
        run.advance(20000.0)
    err = ei.value
    assert err.body == "Earth"
    # independent: time when the Kepler orbit reaches the radius 6378.1363
    from scipy.optimize import brentq
    t_imp = brentq(lambda t: np.linalg.norm(kepler_propagate(r0, v0, MU, t)[0]) - 6378.1363, 1.0, 1400.0,
                   xtol=1e-10)
    assert abs(err.t - t_imp) < 1e-6
    assert abs(np.linalg.norm(run.states[0, :3]) - 6378.1363) < 1e-5
    assert err.result.samples_t[-1] == pytest.approx(err.t)


def test_several_spacecraft_advance_together():
    r1, v1 = np.array([42164.0, 0, 0]), np.array([0, 3.0746, 0.0])
    states = np.array([np.r_[R0, V0], np.r_[r1, v1]])
    res = prop().start(0.0, states, [1.0, 2.0]).advance(40000.0)
    for s, (r, v) in enumerate([(R0, V0), (r1, v1)]):
        rt, _ = kepler_propagate(r, v, MU, 40000.0)
        assert np.linalg.norm(res.states[s, :3] - rt) / np.linalg.norm(rt) < 1e-9
    assert np.allclose(res.masses, [1.0, 2.0])


def test_batch_equals_individual_runs():
    p = prop()
    rng = np.random.default_rng(1)
    states = np.r_[R0, V0] + rng.normal(size=(20, 6)) * np.r_[np.ones(3), 1e-3 * np.ones(3)]
    fin, _, _ = p.propagate_many(0.0, states, 5000.0)
    for i in (0, 7, 19):
        one = p.start(0.0, states[i]).advance(5000.0, record=False).states[0]
        assert np.allclose(fin[i], one, rtol=0, atol=1e-9)


def test_two_events_in_one_step_the_earlier_fires():
    # two radius crossings a few seconds apart (same step): the earlier one fires, whatever the order
    dt_p = time_to_periapsis(R0, V0, MU)
    rt, vt = kepler_propagate(R0, V0, MU, dt_p - 600.0)
    r_a = np.linalg.norm(rt)
    r_b = np.linalg.norm(kepler_propagate(R0, V0, MU, dt_p - 597.0)[0])
    p = prop(max_step=2700.0)
    for evs, expect in (([radius_crossing(r_b, -1), radius_crossing(r_a, -1)], 1),
                        ([radius_crossing(r_a, -1), radius_crossing(r_b, -1)], 0)):
        res = p.start(0.0, np.r_[R0, V0]).advance(3 * dt_p, events=evs)
        assert res.fired == expect
        assert abs(res.t - (dt_p - 600.0)) < 1e-6


def test_fly_through_a_body_within_one_step_is_an_impact(moon_table):
    # coarse fixed steps (1000 s) fly straight through a Moon-like body between two step ends
    from conftest import MOONLIKE, circular_body, circular_body_vel

    rad, per = MOONLIKE["Luna"]
    rm = circular_body(np.array([0.0]), rad, per)[0]
    vm = circular_body_vel(np.array([0.0]), rad, per)[0]
    u = -rm / np.linalg.norm(rm)
    y0 = np.r_[rm - 5000.0 * u, vm + 3.0 * u]  # 5000 km out, 3 km/s straight at the centre
    spec = PropagatorSpec(IntegratorSpec(initial_step=1000.0, min_step=1000.0, max_step=1000.0),
                          ForceModelSpec("Earth", ("Luna",), error_control="None"))
    p = Propagator(spec, table=moon_table)
    # every step end is outside the body
    free = Propagator(PropagatorSpec(spec.integrator, ForceModelSpec("Earth", ("Luna",), error_control="None",
                                                                     impact_check=False)), table=moon_table)
    res = free.start(0.0, y0).advance(6000.0)
    d = np.linalg.norm(res.samples_states[:, 0, :3] - circular_body(res.samples_t, rad, per), axis=1)
    assert d.min() > 1738.2
    with pytest.raises(ImpactError) as ei:
        p.start(0.0, y0).advance(6000.0)
    assert ei.value.body == "Luna"
    # straight-line estimate of the entry time (gravity speeds it up a little): 3262 km at >= 3 km/s
    assert 700.0 < ei.value.t < (5000.0 - 1738.2) / 3.0


def test_nystrom_stm_and_finite_burn_mass():
    """RungeKutta68 carries the STM as second-order rows (Kepler's Jacobian by central
    differences) and the mass through a constant-thrust burn (m0 - mdot t exactly)."""
    from kepler import central_differences

    from missionseq.dynamics.thrust import ThrustSpec

    dt = 5000.0
    run = prop("RungeKutta68").start(0.0, np.r_[R0, V0], stm=True)
    res = run.advance(dt)
    jac = central_differences(lambda y: np.concatenate(kepler_propagate(y[:3], y[3:], MU, dt)), np.r_[R0, V0],
                              1e-2, 1e-5)
    assert np.allclose(res.stm[0], jac, rtol=0, atol=2e-6 * np.abs(jac).max())
    # a 10 N inertial burn at Isp 300 s (g 9.81) on 1000 kg: mdot = F / (g Isp), the mass linear in time
    thrust = [[ThrustSpec(direction=(1.0, 0.0, 0.0), axes="MJ2000Eq", thrust_n=10.0, isp_s=300.0,
                          decrement_mass=True)]]
    res = prop("RungeKutta68").start(0.0, np.r_[R0, V0], masses=np.array([1000.0]), thrust=thrust).advance(600.0)
    assert res.masses[0] == pytest.approx(1000.0 - 600.0 * 10.0 / (9.81 * 300.0), abs=1e-10)
    ref = prop("RungeKutta89", accuracy=1e-13).start(0.0, np.r_[R0, V0], masses=np.array([1000.0]),
                                                    thrust=thrust).advance(600.0)
    assert np.allclose(res.states, ref.states, rtol=0, atol=1e-6)  # the thrusting arc as RungeKutta89 has it


def test_adams_bashforth_moulton_against_kepler():
    """GMAT's AdamsBashforthMoulton (4th-order PECE started with RungeKutta89 steps): 10 orbits
    and a located periapsis against Kepler; GMAT's LowerError < TargetError < Accuracy rule."""
    P = period(R0, V0, MU)
    kw = dict(accuracy=1e-10, lower_error=1e-14, target_error=1e-12, initial_step=30.0, min_step=1e-5,
              max_step=1000.0)
    rt, vt = kepler_propagate(R0, V0, MU, 10 * P)
    res = prop("AdamsBashforthMoulton", **kw).start(0.0, np.r_[R0, V0]).advance(10 * P)
    assert res.t == 10 * P
    assert np.linalg.norm(res.states[0, :3] - rt) / np.linalg.norm(rt) < 5e-9
    assert np.linalg.norm(res.states[0, 3:] - vt) / np.linalg.norm(vt) < 5e-9
    # a looser target takes fewer steps and errs more (the step control acts)
    loose = prop("AdamsBashforthMoulton", **{**kw, "accuracy": 1e-8, "lower_error": 1e-12,
                                            "target_error": 1e-10}).start(0.0, np.r_[R0, V0]).advance(10 * P)
    assert loose.nsteps < res.nsteps
    assert np.linalg.norm(loose.states[0, :3] - rt) > np.linalg.norm(res.states[0, :3] - rt)
    dt_p = time_to_periapsis(R0, V0, MU)
    ev = prop("AdamsBashforthMoulton", **kw).start(0.0, np.r_[R0, V0]).advance(2 * P, events=[periapsis()])
    assert ev.fired == 0 and abs(ev.t - dt_p) < 1e-6
    with pytest.raises(ValueError, match="LowerError < TargetError < Accuracy"):
        IntegratorSpec("AdamsBashforthMoulton", accuracy=1e-11, lower_error=1e-13, target_error=1e-11)
