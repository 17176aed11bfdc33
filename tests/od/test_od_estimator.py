"""The batch least-squares estimator against its own formal covariance: a Monte Carlo of noisy
tracking (two-body Earth orbit, three DSN-like stations, range + range-rate with a solved-for
range-rate bias). If the partials, the STMs, the weights or the inversion were wrong, the scatter
of the estimates would not match Λ⁻¹."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from missionseq.od import (Strand, TrackingGeometry, batch_least_squares, design, formal_covariance,
                           information_matrix, map_covariance, sample_times, schedule, simulate, station_from_location,
                           stm_trajectory)
from missionseq.propagation import ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec

RE, F = 6378.1363, 0.0033527
SITES = {"GDS": (35.4267, -116.8900, 1.0), "MAD": (40.4314, -4.2481, 0.83), "CAN": (-35.4014, 148.9817, 0.69)}
T0 = 7.3e8  # estimation epoch (TDB s past J2000, early 2023): the END of the tracking arc
X_TRUE = np.array([-12000.0, 21000.0, 6000.0, -3.1, -1.2, 1.9])  # km, km/s: a = 23,000 km, e = 0.26


@pytest.fixture(scope="module")
def setup():
    prop = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89", accuracy=1e-13), ForceModelSpec("Earth")))
    strands = []
    for name, site in SITES.items():
        st = station_from_location(name, "Spherical", "Ellipsoid", site, RE, F, min_elevation_deg=10.0)
        strands.append(Strand(st, ("Range", "RangeRate"), (0.005, 1e-6), bias=(0.0, 3e-6 if name == "MAD" else 0.0),
                              solve_bias=(False, name == "MAD")))
    times = sample_times(T0 - 86400.0, T0, 600.0)
    geometry = TrackingGeometry.build(strands, times)

    def trajectory(x):
        return stm_trajectory(prop, T0, x, times)

    states, stm = trajectory(X_TRUE)
    obs = schedule(geometry, states)
    return geometry, trajectory, obs, states, stm


def test_schedule_respects_the_elevation_mask(setup):
    geometry, _, obs, states, _ = setup
    counts = obs.counts(geometry)
    assert all(c["Range"] == c["RangeRate"] > 0 for c in counts.values()), counts
    from missionseq.od import elevation_deg
    for i, s in enumerate(geometry.strands):
        el = elevation_deg(states, geometry.station_rv[i], geometry.station_enu[i])
        seen = set(obs.grid[obs.strand == i].tolist())
        assert seen == set(np.flatnonzero(el >= 10.0).tolist())
        assert sum(p[2] for p in obs.passes[i]) == len(seen)


def test_noise_free_estimate_is_the_truth_and_covariance_is_lambda_inverse(setup):
    geometry, trajectory, obs, states, stm = setup
    x_guess = X_TRUE + np.array([2.0, -1.0, 1.5, 1e-3, -2e-3, 1e-3])
    est = batch_least_squares(trajectory, x_guess, geometry, obs)
    assert est.converged and est.iterations <= 6
    np.testing.assert_allclose(est.state, X_TRUE, rtol=0, atol=1e-6)
    assert est.biases[0] == pytest.approx(3e-6, abs=1e-11)
    _, H = design(geometry, obs, states, stm)
    P = formal_covariance(information_matrix(H, obs.sigma))
    np.testing.assert_allclose(est.covariance, P, rtol=1e-6, atol=1e-20)


def test_monte_carlo_scatter_matches_formal_covariance(setup):
    geometry, trajectory, obs, states, stm = setup
    _, H = design(geometry, obs, states, stm)
    P = formal_covariance(information_matrix(H, obs.sigma))  # 7x7: state + MAD range-rate bias
    n = 300
    rng = np.random.default_rng(20261216)
    errors = np.empty((n, 7))
    for k in range(n):
        noisy = simulate(obs, rng)
        guess = X_TRUE + rng.normal(0.0, 1.0, 6) * np.array([1.0, 1.0, 1.0, 1e-4, 1e-4, 1e-4])
        est = batch_least_squares(trajectory, guess, geometry, noisy)
        assert est.converged
        errors[k] = np.concatenate([est.state - X_TRUE, est.biases - [3e-6]])
    # each sigma within its 99% interval (known mean: the sample variance is sigma^2 chi2_n / n)
    lo, hi = stats.chi2.ppf([0.005, 0.995], n) / n
    ratio = np.mean(errors**2, axis=0) / np.diag(P)
    assert np.all((lo < ratio) & (ratio < hi)), (ratio, lo, hi)
    # Mahalanobis distance of the state error: chi-square with 6 dof, mean 6 (sd of the mean sqrt(12/n))
    d2 = np.einsum("ki,ij,kj->k", errors[:, :6], np.linalg.inv(P[:6, :6]), errors[:, :6])
    assert abs(d2.mean() - 6.0) < 2.576 * np.sqrt(12.0 / n), d2.mean()
    # and the whole sample is chi-square(6): Kolmogorov-Smirnov
    assert stats.kstest(d2, "chi2", args=(6,)).pvalue > 0.01
    # unbiased: each mean error within 3 standard errors
    assert np.all(np.abs(errors.mean(axis=0)) < 3.0 * np.sqrt(np.diag(P) / n))
    # the covariance mapped to the start of the arc matches the scatter of the mapped errors
    Pm = map_covariance(P, np.linalg.inv(stm[0]))
    em = errors[:, :6] @ np.linalg.inv(stm[0]).T
    ratio0 = np.mean(em**2, axis=0) / np.diag(Pm)
    assert np.all((lo < ratio0) & (ratio0 < hi)), ratio0
