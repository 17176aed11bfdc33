"""UT, linear covariance and Monte Carlo on closed-form maps."""
import numpy as np
import pytest
import scipy.linalg

from missionseq.covariance import (
    CovarianceError,
    JulierSigmaPoints,
    ScaledSigmaPoints,
    SimplexSigmaPoints,
    SampleOutcome,
    linear_covariance,
    monte_carlo,
    paper,
    sample_rng,
    scaled,
    unscented_transform,
)
from missionseq.covariance.toys import LinearMap, PolarToCartesian, QuadraticForm

RNG = np.random.default_rng(20240601)
M = RNG.normal(size=(4, 6))
_A = RNG.normal(size=(6, 6))
P6 = _A @ _A.T + 0.5 * np.eye(6)
M6 = RNG.normal(size=6)
LIN = LinearMap(tuple(map(tuple, M)), (1.0, -2.0, 0.5, 3.0))
TRUE = M @ P6 @ M.T


def rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


# scaled() has alpha = 1e-3: centre weight about -1e6, so round-off cancellation costs ~6 digits
@pytest.mark.parametrize("points,tol", [(paper(), 1e-12), (scaled(), 1e-6), (scaled(alpha=0.5), 1e-12),
                                        (JulierSigmaPoints(1.0, 0.0, 1.0), 1e-12), (SimplexSigmaPoints(), 1e-12)])
def test_ut_is_exact_for_a_linear_map(points, tol):
    r = unscented_transform(LIN, M6, P6, points=points)
    assert rel(r.cov, TRUE) < tol
    assert rel(r.mean, M @ M6 + LIN.c) < tol
    assert r.calls == points.n_points(6) and r.success and not r.indefinite


@pytest.mark.parametrize("scheme", ["forward", "central"])
@pytest.mark.parametrize("steps", [None, 1.0, [1.0, 1.0, 1.0, 5e-5, 5e-5, 5e-5]])
def test_lc_is_exact_for_a_linear_map(scheme, steps):
    r = linear_covariance(LIN, M6, P6, steps=steps, scheme=scheme)
    tol = 1e-12 if steps is not None and np.min(steps) >= 1 or steps is None else 1e-9
    assert rel(r.cov, TRUE) < tol
    assert rel(r.jacobian, M) < tol
    assert r.calls == (7 if scheme == "forward" else 13)


def test_mc_linear_map_within_its_interval_and_the_test_can_fail():
    r = monte_carlo(LIN, M6, P6, samples=4000, seed=11)
    true_sigma = np.sqrt(np.diag(TRUE))
    true_delta = np.sqrt(np.trace(TRUE))
    for ci in (r.ci95, r.ci95_bootstrap):
        assert ci["sigma"].contains(true_sigma).all()
        assert ci["delta"].contains(true_delta)
        # a 10 % error in sigma would be detected at this sample count
        assert not ci["sigma"].contains(1.1 * true_sigma).any()
        assert not ci["sigma"].contains(0.9 * true_sigma).any()
    assert np.all(np.abs(r.mean - (M @ M6 + LIN.c)) < 4 * true_sigma / np.sqrt(4000))


def test_chi_square_interval_coverage():
    f = LinearMap(((1.0, 0.0), (1.0, 1.0)))
    P = np.array([[1.0, 0.3], [0.3, 2.0]])
    T = np.array([[1, 0], [1, 1.0]]) @ P @ np.array([[1, 1], [0, 1.0]])
    hits_sigma = hits_delta = 0
    reps = 300
    for rep in range(reps):
        r = monte_carlo(f, np.zeros(2), P, samples=25, seed=1000 + rep, bootstrap=False)
        hits_sigma += r.ci95["sigma"].contains(np.sqrt(np.diag(T)))[1]
        hits_delta += r.ci95["delta"].contains(np.sqrt(np.trace(T)))
    # binomial(300, 0.95): 5th-95th percentile about 278-291
    assert 270 <= hits_sigma <= 297
    assert 270 <= hits_delta <= 297


@pytest.mark.parametrize("points", [paper(), scaled(), scaled(0.3, 2.0, 1.0), SimplexSigmaPoints()])
def test_ut_mean_exact_for_quadratic_map(points):
    A = RNG.normal(size=(6, 6))
    A = 0.5 * (A + A.T)
    r = unscented_transform(QuadraticForm(tuple(map(tuple, A))), M6, P6, points=points)
    exact = np.trace(A @ P6) + M6 @ A @ M6
    assert r.mean[0] == pytest.approx(exact, rel=1e-9 if not isinstance(points, ScaledSigmaPoints) or points.alpha > 0.1 else 1e-5)


def independent_ut(f, x, P, alpha, beta, kappa):
    """Direct transcription of the paper's eqs. 6-12 with scipy's Cholesky."""
    n = len(x)
    lam = alpha**2 * (n + kappa) - n
    U = scipy.linalg.cholesky((n + lam) * P, lower=False)  # rows of U = columns of the lower factor
    pts = [x] + [x + U[j] for j in range(n)] + [x - U[j] for j in range(n)]
    wm = [lam / (n + lam)] + [1 / (2 * (n + lam))] * (2 * n)
    wc = [lam / (n + lam) + 1 - alpha**2 + beta] + [1 / (2 * (n + lam))] * (2 * n)
    ys = [f(p) for p in pts]
    mean = sum(w * y for w, y in zip(wm, ys))
    cov = sum(w * np.outer(y - mean, y - mean) for w, y in zip(wc, ys))
    return mean, cov


PARAMS = [(1.0, 0.0, 0.0), (1.0, 0.0, 1.0), (0.5, 2.0, 0.0), (1e-2, 2.0, 0.0), (1.0, 2.0, 3.0)]


@pytest.mark.parametrize("alpha,beta,kappa", PARAMS)
def test_ut_matches_independent_implementation_polar(alpha, beta, kappa):
    x = np.array([1.0, 0.6])
    P = np.array([[0.02, 0.005], [0.005, 0.09]])
    r = unscented_transform(PolarToCartesian(), x, P, alpha=alpha, beta=beta, kappa=kappa)
    m_ref, c_ref = independent_ut(PolarToCartesian(), x, P, alpha, beta, kappa)
    np.testing.assert_allclose(r.mean, m_ref, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(r.cov, c_ref, rtol=1e-9, atol=1e-13)


@pytest.mark.parametrize("alpha,beta,kappa", PARAMS)
def test_ut_matches_filterpy(alpha, beta, kappa):
    filterpy = pytest.importorskip("filterpy.kalman")
    x = np.array([1.0, 0.6])
    P = np.array([[0.02, 0.005], [0.005, 0.09]])
    sp = filterpy.MerweScaledSigmaPoints(2, alpha=alpha, beta=beta, kappa=kappa)
    pts = sp.sigma_points(x, P)
    Y = np.array([PolarToCartesian()(p) for p in pts])
    m_ref, c_ref = filterpy.unscented_transform(Y, sp.Wm, sp.Wc)
    r = unscented_transform(PolarToCartesian(), x, P, alpha=alpha, beta=beta, kappa=kappa)
    np.testing.assert_allclose(r.inputs, pts, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(r.mean, m_ref, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(r.cov, c_ref, rtol=1e-9, atol=1e-13)


def test_simplex_points_match_filterpy():
    filterpy = pytest.importorskip("filterpy.kalman")
    P = P6[:3, :3]
    x = M6[:3]
    ref = filterpy.SimplexSigmaPoints(3)
    pts = SimplexSigmaPoints().points(x, P)
    np.testing.assert_allclose(pts, ref.sigma_points(x, P), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(SimplexSigmaPoints().weights(3)[0], ref.Wm)


def test_paper_weights_and_indefinite_output_are_reported():
    Wm, Wc = paper().weights(6)
    assert Wm[0] == pytest.approx(-1.0) and Wc[0] == pytest.approx(-1.0)
    np.testing.assert_allclose(Wm[1:], 1 / 6)
    # u = |x|^2, x ~ N(0, I6): UT mean 6 (exact), UT variance -36 + 12 * (3 - 6)^2 / 6 = -18
    r = unscented_transform(QuadraticForm(tuple(map(tuple, np.eye(6)))), np.zeros(6), np.eye(6))
    assert r.mean[0] == pytest.approx(6.0)
    assert r.cov[0, 0] == pytest.approx(-18.0)
    assert r.indefinite and r.min_eigenvalue == pytest.approx(-18.0)
    assert np.isnan(r.sigma[0])
    assert any("indefinite" in w for w in r.warnings) and any("W0c = -1" in w for w in r.warnings)
    # the same weights on a linear map are fine and not flagged
    assert not unscented_transform(LIN, M6, P6).indefinite


def test_bad_parameters_and_covariance_raise():
    with pytest.raises(CovarianceError, match="L \\+ lambda"):
        unscented_transform(LIN, M6, P6, alpha=1.0, beta=0.0, kappa=-6.0)
    bad = P6.copy()
    bad[0, 1] = bad[1, 0] = 10 * np.sqrt(bad[0, 0] * bad[1, 1])
    with pytest.raises(CovarianceError, match="OD covariance"):
        monte_carlo(LIN, M6, bad, samples=10, seed=1, cov_name="OD covariance")


class Flaky:
    """Fails in three different ways depending on the input."""

    def __call__(self, x):
        if x[0] > 1.0:
            raise RuntimeError("planner diverged")
        if x[0] < -1.5:
            return np.array([np.nan, 0.0])
        if x[1] > 1.5:
            return SampleOutcome(np.zeros(2), success=False, status="max iterations", iterations=50)
        return np.array([x[0] + x[1], x[0] * x[1]])


def test_mc_failures_are_recorded_and_excluded():
    r = monte_carlo(Flaky(), np.zeros(2), np.eye(2), samples=400, seed=5)
    statuses = [rec.status for rec in r.records]
    assert any(s.startswith("raised RuntimeError: planner diverged") for s in statuses)
    assert "non-finite output" in statuses and "max iterations" in statuses
    X = r.inputs
    bad = (X[:, 0] > 1.0) | (X[:, 0] < -1.5) | ((X[:, 1] > 1.5) & (X[:, 0] <= 1.0))
    assert r.failed == bad.sum() > 0
    np.testing.assert_array_equal(r.ok, ~bad)
    good = X[~bad]
    Y = np.column_stack([good[:, 0] + good[:, 1], good[:, 0] * good[:, 1]])
    np.testing.assert_allclose(r.cov, np.cov(Y.T, ddof=1), rtol=1e-12)
    assert f"{(~bad).sum()} of 400 samples used" in r.message and "excluded" in r.message


def test_ut_with_a_failed_point_is_undefined_not_fatal():
    r = unscented_transform(Flaky(), np.zeros(2), np.eye(2) * 4.0, kappa=1.0)
    assert not r.success and r.failed >= 1 and np.isnan(r.cov).all()
    assert "undefined" in r.message


def test_mc_sample_seeds_are_per_index():
    children = np.random.SeedSequence(99).spawn(30)
    for k in (0, 7, 29):
        np.testing.assert_array_equal(sample_rng(99, k).standard_normal(6), np.random.default_rng(children[k]).standard_normal(6))
    a = monte_carlo(LIN, M6, P6, samples=30, seed=99)
    b = monte_carlo(LIN, M6, P6, samples=12, seed=99)
    assert a.inputs[:12].tobytes() == b.inputs.tobytes()
    S = np.linalg.cholesky(P6)
    np.testing.assert_allclose(a.inputs[7], M6 + S @ sample_rng(99, 7).standard_normal(6), rtol=1e-14)


def test_ddof_paper_normalisation():
    a = monte_carlo(LIN, M6, P6, samples=10, seed=3, ddof=0, bootstrap=False)
    b = monte_carlo(LIN, M6, P6, samples=10, seed=3, ddof=1, bootstrap=False)
    np.testing.assert_allclose(a.cov * 10, b.cov * 9, rtol=1e-13)
    Y = a.outputs
    np.testing.assert_allclose(a.cov, (Y - Y.mean(0)).T @ (Y - Y.mean(0)) / 10, rtol=1e-12)  # eq. 13
