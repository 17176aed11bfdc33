"""Covariance checks and repairs against published and constructed truth."""
import numpy as np
import pytest

from missionseq.covariance import CovarianceError, repair_covariance, validate_covariance
from missionseq.covariance.validation import inspect_covariance, nearest_correlation, sqrt_factor

# The paper's P_xx (km, km/s), upper triangle as printed (STUDY.md)
UPPER = np.array([
    [0.4, 0.07, 0.6, 9e-6, 3e-6, 7e-6],
    [0, 0.2, -1, -3e-6, 7e-6, -1e-5],
    [0, 0, 20, 1e-4, -4e-5, 2e-4],
    [0, 0, 0, 6e-10, -1e-10, 9e-10],
    [0, 0, 0, 0, 2e-10, -3e-10],
    [0, 0, 0, 0, 0, 2e-9],
])
PAPER_P = UPPER + np.triu(UPPER, 1).T
QUOTED_SIGMA = np.array([0.63, 0.49, 4.9, 25e-6, 15e-6, 47e-6])


def test_paper_matrix_is_rejected_with_name_and_smallest_eigenvalue():
    w = np.linalg.eigvalsh(PAPER_P)[0]
    assert w < 0
    with pytest.raises(CovarianceError) as info:
        validate_covariance(PAPER_P, "P_xx")
    msg = str(info.value)
    assert "P_xx" in msg and "not positive semi-definite" in msg
    assert f"{w:.6g}" in msg
    # the y/vy correlation exceeds 1, as STUDY.md says
    assert inspect_covariance(PAPER_P).max_abs_correlation > 1.0


def test_asymmetric_and_wrong_shape_are_rejected():
    A = np.eye(3)
    A[0, 1] = 0.1
    with pytest.raises(CovarianceError, match="not symmetric"):
        validate_covariance(A, "A")
    with pytest.raises(CovarianceError, match="square"):
        validate_covariance(np.ones((2, 3)), "B")
    with pytest.raises(CovarianceError, match="negative"):
        validate_covariance(np.diag([1.0, -1e-3]), "C")


def test_scale_invariant_check_catches_a_broken_small_block():
    # a velocity block 1e10 smaller than the position block, broken by itself
    P = np.zeros((4, 4))
    P[:2, :2] = np.eye(2)
    P[2:, 2:] = 1e-10 * np.array([[1.0, 1.2], [1.2, 1.0]])
    assert np.linalg.eigvalsh(P)[0] > -1e-9 * np.linalg.eigvalsh(P)[-1]  # hidden by an absolute test
    with pytest.raises(CovarianceError):
        validate_covariance(P, "P")


@pytest.mark.parametrize("method", ["nearest_psd", "correlation"])
def test_repair_of_paper_matrix_is_valid_and_reported(method):
    X, report = repair_covariance(PAPER_P, method)
    validate_covariance(X, "repaired")
    assert report.min_eigenvalue_before < 0 <= report.min_eigenvalue_after + 1e-20
    assert report.frobenius_change == pytest.approx(np.linalg.norm(X - PAPER_P))
    assert str(report).startswith(f"covariance repaired ({method})")
    if method == "correlation":
        np.testing.assert_allclose(np.sqrt(np.diag(X)), np.sqrt(np.diag(PAPER_P)), rtol=1e-12)


def test_correlation_repair_with_quoted_sigma_is_positive_definite():
    X, report = repair_covariance(PAPER_P, "correlation", sigma=QUOTED_SIGMA, floor=1e-8)
    np.linalg.cholesky(X)
    np.testing.assert_allclose(np.sqrt(np.diag(X)), QUOTED_SIGMA, rtol=1e-12)
    np.testing.assert_allclose(report.sigma_after, QUOTED_SIGMA, rtol=1e-12)


def test_nearest_correlation_matches_higham_2002_example():
    # Higham (2002), IMA J. Numer. Anal. 22, 329-343, section 4 example
    A = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]])
    X, _ = nearest_correlation(A)
    expected = np.array([[1.0, 0.7607, 0.1573], [0.7607, 1.0, 0.7607], [0.1573, 0.7607, 1.0]])
    np.testing.assert_allclose(X, expected, atol=1e-4)


def test_nearest_psd_is_nearest():
    rng = np.random.default_rng(7)
    B = rng.normal(size=(5, 5))
    B = 0.5 * (B + B.T)
    X, _ = repair_covariance(B, "nearest_psd")
    d = np.linalg.norm(X - B)
    assert np.linalg.eigvalsh(X)[0] > -1e-12
    for _ in range(200):  # no other PSD matrix is nearer
        G = rng.normal(size=(5, 5))
        Z = X + 0.05 * G @ G.T if rng.random() < 0.5 else (lambda H: H @ H.T)(rng.normal(size=(5, 5)))
        assert np.linalg.norm(Z - B) >= d - 1e-12


def test_sqrt_factor_singular_fallback():
    v = np.array([1.0, 2.0, -1.0])
    P = np.outer(v, v) + np.diag([0.0, 0.0, 0.0])
    S = sqrt_factor(P)
    np.testing.assert_allclose(S @ S.T, P, atol=1e-12)
    L = sqrt_factor(np.diag([4.0, 1.0]))
    np.testing.assert_array_equal(L, np.diag([2.0, 1.0]))  # Cholesky (lower) when PD
