"""The method-against-Monte-Carlo comparison, on black boxes whose true dispersion is known."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from missionseq.covariance import linear_covariance, monte_carlo, unscented_transform
from missionseq.covariance.comparison import compare_with_monte_carlo, comparison_table, verdict
from missionseq.covariance.statistics import bootstrap_intervals, chi2_sigma_interval

S = 0.3  # input sigma


def square(x):
    # u = (x1^2, x1 + x2): for x ~ N(0, S^2 I) the first output has sigma sqrt(2) S^2 exactly
    return np.array([x[0] ** 2, x[0] + x[1]])


def run_all(f, n_mc, seed=7):
    mean, P = np.zeros(2), S**2 * np.eye(2)
    ut = unscented_transform(f, mean, P, alpha=1.0, beta=0.0, kappa=1.0)  # kappa = 3 - n
    lc = linear_covariance(f, mean, P, steps=1e-3, scheme="forward")
    mc = monte_carlo(f, mean, P, samples=n_mc, seed=seed)
    return {"UT": ut, "LC": lc, "MC": mc}


def test_ut_exact_on_a_square_is_significantly_closer_than_the_linearisation():
    res = run_all(square, 2000)
    # outside truth: sigma(x^2) = sqrt(2) S^2 for a zero-mean normal x; the UT with n + kappa = 3
    # reproduces the normal fourth moment, so it is exact; the forward difference sees slope h
    assert res["UT"].sigma[0] == pytest.approx(math.sqrt(2) * S**2, rel=1e-12)
    assert res["LC"].sigma[0] == pytest.approx(1e-3 * S, rel=1e-9)
    (c,) = compare_with_monte_carlo(res, [("square", [0])])
    assert c["samples"] == 2000 and c["mc_delta"] == pytest.approx(res["MC"].sigma[0])
    (p,) = c["pairs"]
    assert (p["closer"], p["farther"]) == ("UT", "LC") and p["significant"] and p["ci"][0] > 0
    # the LC error is nearly all of sigma, the UT error only the MC sampling error
    assert c["methods"]["LC"]["abs_error"] == pytest.approx(c["mc_delta"] - 1e-3 * S)
    assert p["difference"] == pytest.approx(c["methods"]["LC"]["abs_error"] - c["methods"]["UT"]["abs_error"])
    text = verdict(p, c["mc_delta"])
    assert text.startswith("UT is closer to MC than LC by") and text.endswith(": significant")


def test_equal_methods_on_a_linear_output_are_equally_close():
    res = run_all(square, 400)
    (c,) = compare_with_monte_carlo(res, [("linear", [1])])
    (p,) = c["pairs"]
    # both methods are exact for a linear output (sigma sqrt(2) S): no difference in any resample
    assert res["UT"].sigma[1] == pytest.approx(math.sqrt(2) * S, rel=1e-12)
    assert abs(p["difference"]) < 1e-9 and not p["significant"]
    assert "equally close" in verdict(p, c["mc_delta"]) or "not significant" in verdict(p, c["mc_delta"])


def test_mc_delta_interval_agrees_with_the_exact_chi_square_interval():
    # normal outputs: the bootstrap interval of sigma approaches the exact chi-square one
    res = run_all(square, 2000)
    (c,) = compare_with_monte_carlo(res, [("linear", [1])])
    Y = res["MC"].outputs[res["MC"].ok][:, 1]
    exact = chi2_sigma_interval(np.sum((Y - Y.mean()) ** 2), Y.size)
    lo, hi = c["mc_delta_ci"]
    width = float(exact.hi - exact.lo)
    assert abs(lo - float(exact.lo)) < 0.1 * width and abs(hi - float(exact.hi)) < 0.1 * width
    # and the per-component intervals come from the same resamples as the reported ones
    b = bootstrap_intervals(res["MC"].outputs[res["MC"].ok], ddof=1, seed=res["MC"].seed, resamples=2000)
    assert float(b["sigma"].lo[1]) == pytest.approx(lo) and float(b["sigma"].hi[1]) == pytest.approx(hi)


def test_the_difference_interval_covers_at_its_level():
    # f(x) = x1 + 0.2 x1^2 (mild nonlinearity): over independent Monte Carlo runs of N = 200, the
    # 90 % interval of (error_LC - error_UT) covers the true difference (from the exact sigma)
    # about 90 % of the time
    a = 0.2

    def f(x):
        return np.array([x[0] + a * x[0] ** 2])

    true_sigma = math.sqrt(S**2 + 2 * a**2 * S**4)
    hits, runs = 0, 60
    for seed in range(runs):
        res = run_all(f, 200, seed=seed)
        (c,) = compare_with_monte_carlo(res, [("u", [0])], level=0.9, resamples=1000)
        ut, lc = res["UT"].sigma[0], res["LC"].sigma[0]
        true_d = abs(lc - true_sigma) - abs(ut - true_sigma)
        (p,) = c["pairs"]
        sign = 1.0 if (p["closer"], p["farther"]) == ("UT", "LC") else -1.0
        lo, hi = sign * np.array(p["ci"])
        hits += min(lo, hi) <= true_d <= max(lo, hi)
    # binomial(60, 0.9): 95 % of runs land in [49, 58]; the percentile bootstrap of n = 200 is a
    # little narrow, so the lower end is relaxed by the binomial's own 99.9 % quantile
    assert hits >= stats.binom.ppf(0.001, runs, 0.9)


def test_undefined_methods_are_listed_without_pairs_and_the_table_prints():
    def flaky(x):
        if x[0] > 0.4:
            raise ValueError("no convergence")
        return square(x)

    res = run_all(flaky, 300)
    assert not res["UT"].success  # a sigma point (x1 = sqrt(3) S = 0.52) failed
    (c,) = compare_with_monte_carlo(res, [("square", [0])])
    assert math.isnan(c["methods"]["UT"]["delta"]) and c["pairs"] == []
    text = comparison_table([c])
    assert "UT  undefined" in text and "LC" in text and f"N = {int(res['MC'].ok.sum())}" in text
    assert compare_with_monte_carlo({"UT": res["UT"], "LC": res["LC"]}, [("square", [0])]) == []


def test_an_output_the_black_box_holds_is_constant_and_not_compared():
    """An output fixed by the black box (a burn held at its design) varies by rounding only in the
    Monte Carlo: no verdict on which method is 'closer' to rounding noise."""
    def held(x):
        return np.array([34.38 + 1e-14 * x[0], x[0] + x[1]])

    res = run_all(held, 200)
    c_held, c_free = compare_with_monte_carlo(res, [("held", [0]), ("free", [1])])
    assert c_held["constant"] and c_held["pairs"] == []
    assert not c_free["constant"] and len(c_free["pairs"]) == 1
    text = comparison_table([c_held, c_free])
    assert "held: MC |delta|" in text and "constant in every sample" in text
    assert text.count("closer to MC") + text.count("equally close") == 1
