"""Consider parameters (Tapley, Schutz & Born §6.3): the batch consider covariance against an
independent propagation of every error source through the linear estimator and against a seeded
Monte Carlo over the considered parameter's true value; its ordering between the full solve-for
and the noise-only covariance; and the batch and Schmidt-Kalman estimators on light-time tracking
with a considered station bias, whose Monte Carlo errors match the consider covariance (and not
the noise-only one)."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.diagnostics import RunError
from missionseq.lang.parser import parse_text
from missionseq.od import ODError, stm_trajectory
from missionseq.od.consistency import batch_monte_carlo, ekf_monte_carlo, nees_bounds, reference_pass
from missionseq.od.estimators import batch_estimate, consider_covariance, ekf_estimate
from missionseq.od.tracking import Layout, Link, Oscillator, simulate_rows
from missionseq.propagation import ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec

from tests.od.test_od_filters import T0, X_TRUE, _station, stepper
from tests.od.test_od_scripts import _line


def _linear_problem(seed=3, m=40):
    """x (3) with a priori P̄, one considered bias c entering half the rows, noise σ."""
    rng = np.random.default_rng(seed)
    Hx = rng.standard_normal((m, 3))
    Hc = np.zeros((m, 2))
    Hc[: m // 2, 0] = 1.0  # a bias on the first half of the data
    Hc[:, 1] = np.linspace(-1.0, 1.0, m)  # a drift-like term on all of it
    sigma = np.full(m, 0.5)
    Pbar = np.diag([4.0, 1.0, 9.0])
    Pcc = np.diag([0.8**2, 0.3**2])
    return Hx, Hc, sigma, Pbar, Pcc


def _noise_covariance(Hx, sigma, Pbar):
    Hw = Hx / sigma[:, None]
    return np.linalg.inv(np.linalg.inv(Pbar) + Hw.T @ Hw)


def test_consider_covariance_is_the_propagated_error_covariance_of_the_linear_estimator():
    """x̂ = P (P̄⁻¹ x̄ + Hᵀ W y) ignoring c: its error is M [x̄ − x; c; v] with
    M = [P P̄⁻¹, P Hᵀ W H_c, P Hᵀ W], so Cov = M diag(P̄, P_cc, R) Mᵀ; a 20,000-run seeded Monte
    Carlo over x, c and v gives the same within its sampling interval, and rejects P_x alone."""
    Hx, Hc, sigma, Pbar, Pcc = _linear_problem()
    W = np.diag(1.0 / sigma**2)
    P = _noise_covariance(Hx, sigma, Pbar)
    Pc, S = consider_covariance(P, Hx / sigma[:, None], Hc / sigma[:, None], Pcc)
    np.testing.assert_allclose(S, -P @ Hx.T @ W @ Hc, rtol=1e-12)
    M = np.hstack([P @ np.linalg.inv(Pbar), P @ Hx.T @ W @ Hc, P @ Hx.T @ W])
    D = np.zeros((M.shape[1],) * 2)
    D[:3, :3], D[3:5, 3:5], D[5:, 5:] = Pbar, Pcc, np.diag(sigma**2)
    np.testing.assert_allclose(Pc, M @ D @ M.T, rtol=1e-12, atol=1e-14)

    rng = np.random.default_rng(11)
    N = 20000
    x = rng.multivariate_normal(np.zeros(3), Pbar, N)  # truth about the a priori x̄ = 0
    c = rng.standard_normal((N, 2)) * np.sqrt(np.diag(Pcc))
    y = x @ Hx.T + c @ Hc.T + rng.standard_normal((N, len(sigma))) * sigma
    xhat = (y @ W @ Hx) @ P  # P symmetric
    err = xhat - x
    sample = err.T @ err / N
    # sampling σ of a covariance element: sqrt((P_ij² + P_ii P_jj) / N); 4-σ interval
    tol = 4.0 * np.sqrt((Pc**2 + np.outer(np.diag(Pc), np.diag(Pc))) / N)
    assert np.all(np.abs(sample - Pc) < tol), np.max(np.abs(sample - Pc) / tol)
    # the noise-only covariance is well outside that interval: the consider term is real
    assert np.any(np.abs(sample - P) > 10 * tol)


def test_consider_covariance_lies_between_the_full_solve_and_the_noise_only_covariance():
    """P_x ≤ (augmented solve for x and c)_xx ≤ P_c (positive semi-definite differences): solving
    for c is the best linear estimator, ignoring it the worst of the three; P_c = P_x when P_cc = 0."""
    Hx, Hc, sigma, Pbar, Pcc = _linear_problem(seed=8)
    P = _noise_covariance(Hx, sigma, Pbar)
    Pc, _ = consider_covariance(P, Hx / sigma[:, None], Hc / sigma[:, None], Pcc)
    Ha = np.hstack([Hx, Hc]) / sigma[:, None]
    prior = np.zeros((5, 5))
    prior[:3, :3], prior[3:, 3:] = np.linalg.inv(Pbar), np.linalg.inv(Pcc)
    Pfull = np.linalg.inv(prior + Ha.T @ Ha)[:3, :3]
    scale = np.max(np.diag(Pc))
    assert np.linalg.eigvalsh(Pc - Pfull)[0] > -1e-12 * scale
    assert np.linalg.eigvalsh(Pfull - P)[0] > -1e-12 * scale
    assert np.trace(Pc - Pfull) > 0.1 * np.trace(Pfull - P) > 0.0  # strict here: c is correlated with x
    Pc0, _ = consider_covariance(P, Hx / sigma[:, None], Hc / sigma[:, None], np.zeros((2, 2)))
    np.testing.assert_array_equal(Pc0, 0.5 * (P + P.T))


RANGE_BIAS_SIGMA = 0.02  # km: the considered GDS two-way range bias (20 m against 10 m noise)
P0 = np.diag([1.0] * 3 + [1e-6] * 3)


@pytest.fixture(scope="module")
def tracking():
    prop = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89", accuracy=1e-13), ForceModelSpec("Earth")))
    links = (Link(_station("GDS"), True, ("Range", "RangeRate"), (0.010, 1e-6), bias_sigma=(RANGE_BIAS_SIGMA, np.inf),
                  consider_bias=(True, False)),
             Link(_station("MAD"), True, ("Range", "RangeRate"), (0.010, 1e-6)))
    layout = Layout(links, Oscillator(), T0)

    def trajectory_of(x):
        return lambda times: stm_trajectory(prop, T0, x, times)

    step = stepper(prop)
    times = T0 + np.arange(0.0, 43200.0 + 1.0, 600.0)
    rows = simulate_rows(layout, times, trajectory_of(X_TRUE), None)
    return layout, rows, trajectory_of, step, reference_pass(layout, rows, step, X_TRUE)


def test_layout_names_and_refuses_a_parameter_both_solved_for_and_considered(tracking):
    layout = tracking[0]
    assert layout.names() == ["X", "Y", "Z", "VX", "VY", "VZ"] and layout.n_extra == 0
    assert layout.consider_names() == ["GDS Range bias"]
    np.testing.assert_allclose(layout.consider_covariance(), [[RANGE_BIAS_SIGMA**2]])
    with pytest.raises(ODError, match="both solved for and considered"):
        Link(_station("GDS"), True, ("Range",), (0.01,), solve_bias=(True,), consider_bias=(True,), bias_sigma=(1.0,))
    with pytest.raises(ODError, match="needs a finite BiasSigma"):
        Link(_station("GDS"), True, ("Range",), (0.01,), consider_bias=(True,))
    with pytest.raises(ODError, match="oscillator bias is both"):
        Oscillator(solve_bias=True, consider_bias=True, bias_sigma=1e-6)


def test_batch_monte_carlo_errors_match_the_consider_covariance(tracking):
    """20 batch runs, each with its own true range bias drawn from its a priori σ: the NEES with
    the consider covariance is inside its 95 % χ² bounds, with the noise-only covariance far above."""
    layout, rows, trajectory_of, step, ref = tracking
    mc = batch_monte_carlo(layout, rows, trajectory_of, step, X_TRUE, P0, runs=20, seed=4, reference=ref)
    lo, hi = mc.bounds
    assert lo <= mc.nees[0] <= hi, (mc.nees[0], mc.bounds)
    one = batch_estimate(layout, rows, trajectory_of, X_TRUE, P0=P0)
    assert one.consider_names == ["GDS Range bias"]
    Pn = one.noise_covariance
    assert np.linalg.eigvalsh(one.covariance - Pn)[0] > -1e-12 * np.max(np.diag(Pn))
    e = mc.errors[:, 0, :]
    nees_noise = float(np.mean(np.einsum("ri,ri->r", e, np.linalg.solve(Pn, e.T).T)))
    assert nees_noise > 2 * hi, nees_noise
    # the consider term is a large part of the position uncertainty here
    assert np.trace(one.covariance[:3, :3]) > 1.5 * np.trace(Pn[:3, :3])


def test_schmidt_kalman_filter_errors_match_its_covariance(tracking):
    """30 Schmidt-Kalman runs, each with its own true range bias: NEES inside its bounds at ≥ 95 %
    of the epochs; the final errors against the covariance of the filter that knows the bias
    exactly (P_cc = 0) are far outside. (A priori 100 m, 10 cm/s: with 1 km the EKF's own
    linearisation, consider parameters or not, puts the first epochs' NEES at 9-13.)"""
    layout, rows, _, step, ref = tracking
    P0s = np.diag([0.01] * 3 + [1e-8] * 3)
    mc = ekf_monte_carlo(layout, rows, step, X_TRUE, P0s, runs=30, seed=6, reference=ref)
    assert mc.dim == 6 and mc.consistent(), mc.fraction_inside
    exact = Layout(tuple(replace(l, consider_bias=(False,) * len(l.kinds)) for l in layout.links), Oscillator(), T0)
    P_known = ekf_estimate(exact, rows, step, X_TRUE, P0s).covariance
    e = mc.errors[:, -1, :]
    nees_known = float(np.mean(np.einsum("ri,ri->r", e, np.linalg.solve(P_known, e.T).T)))
    assert nees_known > 1.5 * mc.bounds[1], nees_known  # 13.9 against 7.3 (seed 6)


EXAMPLE = Path(__file__).resolve().parents[2] / "missions" / "examples" / "od_simulate_estimate.mission"
CONSIDER = "RangeModel.NoiseSigma = 0.010;\nRangeModel.BiasSigma = 0.05;\nRangeModel.ConsiderParameters = {Bias};"


def _run(text, out):
    return [e for e in run_checked(check(parse_text(text, str(EXAMPLE))), out, quiet=True)["estimation"]
            if e.get("command") == "RunEstimator"]


def test_script_consider_parameters_reach_run_json_and_the_report(tmp_path):
    """The simulate-and-estimate example with its three stations' range biases considered (50 m):
    the batch estimate is the one without them, its noise-only covariance the plain run's, and its
    covariance larger by a positive semi-definite term; the Schmidt-Kalman filter's is not below the
    plain filter's."""
    plain = _run(EXAMPLE.read_text(), tmp_path / "plain")
    text = EXAMPLE.read_text().replace("RangeModel.NoiseSigma = 0.010;", CONSIDER)
    bat, ekf = _run(text, tmp_path / "consider")
    names = ["GDS Range bias", "CAN Range bias", "MAD Range bias"]
    for e in (bat, ekf):
        assert [c["name"] for c in e["consider_parameters"]] == names
        assert all(c["sigma"] == 0.05 and c["unit"] == "km" for c in e["consider_parameters"])
        assert e["estimated_parameters"] == []
    assert bat["consider_method"].startswith("consider covariance") and ekf["consider_method"] == "Schmidt-Kalman filter"
    assert plain[0]["consider_parameters"] == []
    np.testing.assert_allclose(bat["state"], plain[0]["state"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(bat["noise_only_sigma_position_km"], plain[0]["sigma_position_km"], rtol=1e-9)
    D = np.array(bat["covariance"]) - np.array(plain[0]["covariance"])
    assert np.linalg.eigvalsh(D)[0] > -1e-9 * np.max(np.diag(plain[0]["covariance"])) and np.trace(D) > 0
    assert bat["rss_position_km"] > 1.1 * plain[0]["rss_position_km"]  # 1.235 m against 1.062 m
    assert np.all(np.array(ekf["sigma_position_km"]) >= 0.999 * np.array(plain[1]["sigma_position_km"]))
    report = (tmp_path / "consider" / "od_simulate_estimate.txt").read_text()
    assert "consider parameters (not estimated; consider covariance" in report
    assert "from the data noise alone: σ position" in report and "Schmidt-Kalman filter, in the σ above" in report


@pytest.mark.parametrize("change, words", [
    ("RangeModel.SolveFors = {Bias};", "both in SolveFors and in ConsiderParameters"),
    ("RangeModel.BiasSigma = 1e70;", "needs its a priori sigma RangeModel.BiasSigma"),
])
def test_script_consider_errors_are_positioned(tmp_path, change, words):
    text = EXAMPLE.read_text().replace("RangeModel.NoiseSigma = 0.010;", CONSIDER + "\n" + change)
    with pytest.raises(RunError) as ei:
        _run(text, tmp_path)
    assert ei.value.code == "R701" and words in str(ei.value)
    assert ei.value.span.line == _line(text, "RangeModel.ConsiderParameters")


def test_run_covariance_analysis_warns_that_it_does_not_model_consider_parameters(tmp_path):
    from tests.od.test_od_scripts import _variant

    text = _variant(add="R.BiasSigma = 0.01\nR.ConsiderParameters = {Bias}")
    res = run_checked(check(parse_text(text, "od.mission")), tmp_path, quiet=True)
    line = _line(text, "R.ConsiderParameters")
    assert any(f":{line}:" in w and "warning[W207]" in w and "ConsiderParameters is not modelled by "
               "RunCovarianceAnalysis" in w for w in res["warnings"]), res["warnings"]
