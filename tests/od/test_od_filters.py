"""Batch least squares and the extended Kalman filter on light-time tracking with the onboard
oscillator's bias and drift: recovery of the truth from noise-free data, agreement of the two
estimators on the same noisy data within their covariances, the SNC process noise against its
defining integral, and bad set-ups refused with the parameters named."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from missionseq.od import ODError, station_from_location, stm_trajectory
from missionseq.od.estimators import batch_estimate, ekf_estimate, snc_process_noise
from missionseq.od.tracking import Layout, Link, Oscillator, simulate_rows
from missionseq.propagation import ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec

RE, F = 6378.1363, 0.0033527
SITES = {"GDS": (35.4267, -116.8900, 1.0), "MAD": (40.4314, -4.2481, 0.83), "CAN": (-35.4014, 148.9817, 0.69)}
T0 = 7.3e8  # estimation epoch: the START of the tracking arc (the filter runs forward)
X_TRUE = np.array([-12000.0, 21000.0, 6000.0, -3.1, -1.2, 1.9])  # a = 23,000 km, e = 0.26
OSC = Oscillator(bias=5e-5, drift=1e-10, solve_bias=True, solve_drift=True, bias_sigma=1e-3, drift_sigma=1e-8)


def _station(name, site=None):
    return station_from_location(name, "Spherical", "Ellipsoid", site or SITES[name], RE, F, min_elevation_deg=10.0)


def stepper(prop):
    """``(t_a, x_a, t_b) -> (x_b, Φ(t_b, t_a))`` along ``prop``."""
    def step(ta, xa, tb):
        if tb == ta:
            return xa.copy(), np.eye(6)
        out = prop.start(ta, xa[None], stm=True).advance(tb, direction=1 if tb > ta else -1, record=False)
        return out.states[0].copy(), out.stm[0].copy()
    return step


@pytest.fixture(scope="module")
def setup():
    prop = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89", accuracy=1e-13), ForceModelSpec("Earth")))
    links = [Link(_station(n), True, ("Range", "RangeRate"), (0.010, 1e-6)) for n in SITES]
    links.append(Link(_station("GDS"), False, ("RangeRate",), (15e-6,)))  # one-way Doppler: the oscillator
    layout = Layout(tuple(links), OSC, T0)

    def trajectory_of(x):
        return lambda times: stm_trajectory(prop, T0, x, times)

    step = stepper(prop)
    times = T0 + np.arange(0.0, 86400.0 + 1.0, 600.0)
    return layout, trajectory_of, step, times


def test_noise_free_batch_recovers_state_oscillator_bias_and_drift(setup):
    layout, trajectory_of, _, times = setup
    rows = simulate_rows(layout, times, trajectory_of(X_TRUE), None)
    one_way = int(np.count_nonzero(rows.link == 3))
    assert one_way > 20 and len(rows) > 200
    x0 = X_TRUE + np.array([5.0, -3.0, 2.0, 2e-3, -1e-3, 1e-3])
    est = batch_estimate(layout, rows, trajectory_of, x0)
    assert est.converged and est.iterations <= 6
    np.testing.assert_allclose(est.state[:3], X_TRUE[:3], atol=1e-6)  # km
    np.testing.assert_allclose(est.state[3:], X_TRUE[3:], atol=1e-10)  # km/s
    np.testing.assert_allclose(est.params[6:], [OSC.bias, OSC.drift], rtol=1e-4)
    # every parameter within 1 % of its formal sigma (the iteration stops at a step of 1e-3 sigma or
    # a relative RMS change of 1e-4)
    err = est.params - np.concatenate([X_TRUE, layout.truth()])
    assert np.all(np.abs(err) < 0.01 * np.sqrt(np.diag(est.covariance)))
    assert est.names[6:] == ["oscillator bias", "oscillator drift"]
    assert est.weighted_rms < 1e-4  # noise free: the residuals are the model's numerical floor


def test_batch_and_kalman_filter_agree_within_their_covariances(setup):
    """With no process noise the filter, started from the batch's a priori, is the same linear
    estimator: estimates and covariances coincide up to the linearisation."""
    layout, trajectory_of, step, times = setup
    rows = simulate_rows(layout, times, trajectory_of(X_TRUE), np.random.default_rng(7))
    x0 = X_TRUE + np.array([1.0, -1.0, 0.5, 1e-3, -1e-3, 5e-4])
    P0 = np.diag([4.0] * 3 + [4e-6] * 3)
    b = batch_estimate(layout, rows, trajectory_of, x0, P0=P0)
    e = ekf_estimate(layout, rows, step, x0, P0, map_epoch=T0)
    d = e.params - b.params
    assert d @ np.linalg.solve(b.covariance, d) < 0.1  # measured 0.039
    np.testing.assert_allclose(np.sqrt(np.diag(e.covariance)), np.sqrt(np.diag(b.covariance)), rtol=1e-3)
    # both estimates are within 4 sigma of the truth (state and oscillator)
    truth = np.concatenate([X_TRUE, layout.truth()])
    for est in (b, e):
        err = est.params - truth
        assert err @ np.linalg.solve(est.covariance, err) < 26.1  # chi2(8) at 99.9 %
    # the filter's innovations are white with the predicted sigma (after the first passes)
    z = e.residuals / e.residual_sigma
    assert 0.8 < np.sqrt(np.mean(z[50:] ** 2)) < 1.2


def test_snc_process_noise_is_its_defining_integral():
    """Q(Δt) = ∫ Φ(Δt, s) B q Bᵀ Φ(Δt, s)ᵀ ds with Φ of a free particle, B = [0; I]."""
    q = np.array([[2.0, 0.3, 0.0], [0.3, 1.0, -0.2], [0.0, -0.2, 0.5]]) * 1e-18
    dt = 300.0

    def integrand(s, i, j):
        phi_b = np.vstack([(dt - s) * np.eye(3), np.eye(3)])
        return (phi_b @ q @ phi_b.T)[i, j]

    ref = np.array([[integrate.quad(integrand, 0.0, dt, args=(i, j))[0] for j in range(6)] for i in range(6)])
    np.testing.assert_allclose(snc_process_noise(dt, q), ref, rtol=1e-10, atol=1e-30)


def test_undetermined_oscillator_is_named(setup):
    """Two-way data only, with the oscillator solved for: its bias has no information."""
    layout, trajectory_of, _, times = setup
    two_way = Layout(layout.links[:3], Oscillator(solve_bias=True), T0)
    rows = simulate_rows(two_way, times, trajectory_of(X_TRUE), None)
    with pytest.raises(ODError, match="oscillator bias"):
        batch_estimate(two_way, rows, trajectory_of, X_TRUE)


def test_kalman_filter_needs_finite_bias_sigma(setup):
    layout, trajectory_of, step, times = setup
    free = Layout(layout.links, Oscillator(solve_bias=True), T0)
    rows = simulate_rows(free, times[:10], trajectory_of(X_TRUE), None)
    with pytest.raises(ODError, match="finite a priori sigma for oscillator bias"):
        ekf_estimate(free, rows, step, X_TRUE, np.eye(6))


def test_light_time_settles_at_the_float_resolution_of_late_epochs():
    """After 2038 (TDB s past J2000) two epochs one float spacing apart are 4.8e-7 s apart: more
    than T_HAT_TOL, and still as settled as the arithmetic allows."""
    from missionseq.od.tracking import T_HAT_TOL, settled

    t = np.array([2.2e9])
    assert np.spacing(t[0]) > T_HAT_TOL
    assert settled(t + np.spacing(t[0]), t)
    assert not settled(t + 1e-5, t)
    assert settled(np.array([7.3e8 + 2e-7]), np.array([7.3e8])) and not settled(np.array([7.3e8 + 5e-7]), np.array([7.3e8]))
