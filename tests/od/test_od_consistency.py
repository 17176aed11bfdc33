"""OD Monte Carlo and filter consistency (seeded): the NEES bounds against tabulated chi-square
quantiles, the linearised filter's recursion against filterpy's Kalman filter, the ensemble of a
well-tuned filter inside its bounds and a mis-tuned one outside, and the real extended Kalman
filter over 50 simulated data sets (slow)."""
from __future__ import annotations

import numpy as np
import pytest

from missionseq.od import stm_trajectory
from missionseq.od.consistency import (ekf_monte_carlo, linear_filter_monte_carlo, nees_bounds, reference_pass)
from missionseq.od.estimators import snc_process_noise
from missionseq.od.tracking import Layout, Link, simulate_rows
from missionseq.propagation import ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec

from tests.od.test_od_filters import OSC, SITES, T0, X_TRUE, _station, stepper

P0 = np.diag([1.0] * 3 + [1e-6] * 3)  # 1 km, 1 m/s
Q = np.eye(3) * 1e-18  # SNC: 1e-9 km/s^1.5 (1 mm/s per ~17 min)


@pytest.fixture(scope="module")
def case():
    prop = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89", accuracy=1e-13), ForceModelSpec("Earth")))
    links = [Link(_station(n), True, ("Range", "RangeRate"), (0.010, 1e-6)) for n in SITES]
    links.append(Link(_station("GDS"), False, ("RangeRate",), (15e-6,)))
    layout = Layout(tuple(links), OSC, T0)

    step = stepper(prop)
    times = T0 + np.arange(0.0, 86400.0 + 1.0, 600.0)
    rows = simulate_rows(layout, times, lambda t: stm_trajectory(prop, T0, X_TRUE, t), None)
    ref = reference_pass(layout, rows, step, X_TRUE)
    return layout, rows, step, ref


def test_nees_bounds_are_the_chi_square_quantiles():
    # tabulated: chi2(6) 2.5 % 1.2373, 97.5 % 14.4494; chi2(300) 2.5 % 253.9, 97.5 % 349.9 (/50)
    np.testing.assert_allclose(nees_bounds(1, 6), (1.2373, 14.4494), atol=1e-4)
    np.testing.assert_allclose(np.array(nees_bounds(50, 6)) * 50, (253.912, 349.874), atol=1e-2)


def test_linearised_filter_is_the_kalman_filter_of_filterpy(case):
    """The same recursion (predict with Φ and the SNC Q, Joseph update) run by filterpy's
    KalmanFilter on one run's measurements gives the same estimates and covariances."""
    from filterpy.kalman import KalmanFilter

    layout, rows, step, ref = case
    mc = linear_filter_monte_carlo(layout, rows, step, X_TRUE, P0, q=Q, runs=1, seed=5, reference=ref)
    n = mc.dim
    # rebuild run 0's measurements from its truth: y = H δp_true + noise is not stored, so replay the
    # generator exactly as the Monte Carlo draws it
    rng = np.random.default_rng(5)
    from missionseq.od.consistency import _chol, _full_prior
    P = _full_prior(layout, P0)
    truth = rng.standard_normal((1, n)) @ _chol(P).T
    kf = KalmanFilter(dim_x=n, dim_z=1)
    kf.x = np.zeros((n, 1))
    kf.P = P.copy()
    t = layout.t_ref
    for k, g in enumerate(ref.groups):
        F = np.eye(n)
        F[:6, :6] = ref.phis[k]
        Qk = np.zeros((n, n))
        Qk[:6, :6] = snc_process_noise(ref.epochs[k] - t, Q)
        truth = truth @ F.T
        truth[:, :6] += rng.standard_normal((1, 6)) @ _chol(snc_process_noise(ref.epochs[k] - t, Q)).T
        H = ref.H[k]
        y = truth @ H.T + rng.standard_normal((1, len(g))) * rows.sigma[g]
        kf.dim_z = len(g)
        kf.predict(F=F, Q=Qk)
        kf.update(y[0][:, None], R=np.diag(rows.sigma[g] ** 2), H=H)
        t = ref.epochs[k]
        if k in (0, len(ref.groups) // 2, len(ref.groups) - 1):
            np.testing.assert_allclose(np.sqrt(np.diag(kf.P)), mc.sigma[k], rtol=1e-6)
            np.testing.assert_allclose(kf.x[:, 0] - truth[0], mc.errors[0, k], rtol=1e-5,
                                       atol=1e-9 * np.abs(mc.sigma[k]).max())


def test_well_tuned_linearised_filter_is_consistent(case):
    """200 runs, truth process noise = the filter's SNC: NEES inside its 95 % bounds at >= 95 % of
    the 202 epochs, and the final errors' RMS is the formal sigma (sampling spread 1/sqrt(2N) = 5 %)."""
    layout, rows, step, ref = case
    mc = linear_filter_monte_carlo(layout, rows, step, X_TRUE, P0, q=Q, runs=200, seed=11, reference=ref)
    assert mc.epochs.size == 202 and mc.dim == 8
    assert mc.consistent() and mc.fraction_inside >= 0.95
    lo, hi = mc.bounds
    assert lo < np.mean(mc.nees) < hi
    rms = np.sqrt(np.mean(mc.errors[:, -1, :] ** 2, axis=0))
    np.testing.assert_allclose(rms / mc.sigma[-1], 1.0, atol=0.2)


def test_under_tuned_filter_is_caught(case):
    """The truth's process noise 100x (in sigma) the filter's: the NEES leaves its bounds."""
    layout, rows, step, ref = case
    mc = linear_filter_monte_carlo(layout, rows, step, X_TRUE, P0, q=Q, truth_q=Q * 1e4, runs=100, seed=3,
                                   reference=ref)
    assert not mc.consistent()
    assert mc.fraction_inside < 0.5 and np.median(mc.nees) > mc.bounds[1]


@pytest.mark.slow
def test_extended_kalman_filter_over_50_simulated_data_sets(case):
    """The real EKF (nonlinear light-time model and trajectory) on 50 data sets: NEES inside its 95 %
    bounds at >= 95 % of the epochs (measured 99.5 %), as the linearised ensemble predicts."""
    layout, rows, step, ref = case
    mc = ekf_monte_carlo(layout, rows, step, X_TRUE, P0, runs=50, seed=4, reference=ref)
    assert mc.consistent() and mc.fraction_inside >= 0.95
    lin = linear_filter_monte_carlo(layout, rows, step, X_TRUE, P0, runs=50, seed=4, reference=ref)
    # same covariance recursion to the linearisation: the formal sigmas agree
    np.testing.assert_allclose(mc.sigma[-1], lin.sigma[-1], rtol=1e-2)
    assert mc.extra["largest_epoch_difference_s"] < 1e-4  # the truth shifted along its velocity by < 0.1 ms


@pytest.mark.slow
def test_batch_over_50_simulated_data_sets_and_agreement_with_the_filter(case):
    """The iterated batch on 50 data sets: its NEES at the estimation epoch inside the 95 % bounds
    of chi2(400)/50 (measured 8.15 in [6.93, 9.15]); the EKF on the same data, mapped back, agrees
    with it within its covariance on every run (dᵀP⁻¹d: measured at most 0.32, mean 0.034)."""
    from missionseq.od.consistency import batch_monte_carlo

    layout, rows, step, ref = case
    prop = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89", accuracy=1e-13), ForceModelSpec("Earth")))
    mc = batch_monte_carlo(layout, rows, lambda x: (lambda t: stm_trajectory(prop, T0, x, t)), step, X_TRUE, P0,
                           runs=50, seed=6, reference=ref, compare_ekf=True)
    assert mc.consistent()
    assert mc.extra["ekf_vs_batch_max"] < 1.0 and mc.extra["ekf_vs_batch_mean"] < 0.1
