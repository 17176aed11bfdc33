"""Sample statistics for Monte Carlo: moments in index order and 95 % confidence intervals.

Two kinds of interval are reported, because their assumptions differ:

* **normal theory** (``ci95``): for each standard deviation the exact chi-square interval,
  ``sigma in [sqrt(Q/chi2_{0.975,n-1}), sqrt(Q/chi2_{0.025,n-1})]`` with ``Q = sum (y - ybar)^2``,
  exact if the outputs are normal; for ``|delta| = sqrt(trace P)`` the Satterthwaite approximation
  ``trace(Q) ~ (trace Sigma)(n-1)/nu * chi2_nu`` with the plug-in ``nu = (n-1) tr(S)^2 / tr(S^2)``
  (which reduces to the exact interval when one component dominates).
* **bootstrap** (``ci95_bootstrap``): percentile intervals from resampling the samples with
  replacement; no normality assumed, but only asymptotically valid (poor for very small ``n``).

Neither depends on ``ddof``: both are intervals for the true ``sigma``, not for the estimator.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

BOOTSTRAP_RESAMPLES = 1000


@dataclass(frozen=True)
class Interval:
    """Lower and upper bounds, each a float or an array of shape ``(m,)``."""

    lo: NDArray[np.float64]
    hi: NDArray[np.float64]

    def contains(self, value: ArrayLike) -> NDArray[np.bool_]:
        v = np.asarray(value, dtype=float)
        return (self.lo <= v) & (v <= self.hi)


def sample_moments(Y: NDArray[np.float64], ddof: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean ``(m,)`` and covariance ``(m, m)`` of the rows of ``Y`` (sums in row order).

    ``ddof = 1`` divides by ``n - 1`` (unbiased); ``ddof = 0`` by ``n`` as in the paper's eq. 13.
    """
    n = Y.shape[0]
    mean = Y.sum(axis=0) / n
    D = Y - mean
    cov = (D.T @ D) / (n - ddof) if n - ddof > 0 else np.full((Y.shape[1],) * 2, np.nan)
    return mean, 0.5 * (cov + cov.T)


def chi2_sigma_interval(Q: ArrayLike, n: int, level: float = 0.95) -> Interval:
    """Interval for sigma from ``Q = sum (y - ybar)^2`` of ``n`` normal samples."""
    Qa = np.asarray(Q, dtype=float)
    a = 1.0 - level
    if n < 2:
        nan = np.full_like(Qa, np.nan)
        return Interval(nan, nan)
    return Interval(np.sqrt(Qa / stats.chi2.ppf(1 - a / 2, n - 1)), np.sqrt(Qa / stats.chi2.ppf(a / 2, n - 1)))


def satterthwaite_delta_interval(D: NDArray[np.float64], level: float = 0.95) -> Interval:
    """Normal-theory interval for ``sqrt(trace Sigma)`` from centred samples ``D`` (n, m)."""
    n = D.shape[0]
    if n < 2:
        return Interval(np.array(np.nan), np.array(np.nan))
    S = (D.T @ D) / (n - 1)
    tr, tr2 = float(np.trace(S)), float(np.sum(S * S))
    if tr <= 0.0 or tr2 <= 0.0:
        return Interval(np.array(0.0), np.array(0.0))
    nu = (n - 1) * tr * tr / tr2
    Q = (n - 1) * tr
    a = 1.0 - level
    lo = np.sqrt(Q * nu / ((n - 1) * stats.chi2.ppf(1 - a / 2, nu)))
    hi = np.sqrt(Q * nu / ((n - 1) * stats.chi2.ppf(a / 2, nu)))
    return Interval(np.array(lo), np.array(hi))


def normal_intervals(Y: NDArray[np.float64], level: float = 0.95) -> dict[str, Interval]:
    """``{"sigma": Interval (m,), "delta": Interval ()}`` under normality (see module notes)."""
    n = Y.shape[0]
    D = Y - Y.sum(axis=0) / n
    return {"sigma": chi2_sigma_interval(np.sum(D * D, axis=0), n, level), "delta": satterthwaite_delta_interval(D, level)}


def bootstrap_sigmas(
    Y: NDArray[np.float64], *, ddof: int, seed: int, resamples: int = BOOTSTRAP_RESAMPLES
) -> NDArray[np.float64]:
    """The standard deviation of every component in each of ``resamples`` bootstrap resamples of
    the rows of ``Y`` (n, m): shape ``(resamples, m)``. Reproducible from ``seed`` (drawn from its
    own stream, independent of the samples' streams); the same resamples for every caller with the
    same ``seed``, so statistics computed from them are paired."""
    n, m = Y.shape
    rng = np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(2**32 - 1, 0xB007)))
    sig = np.empty((resamples, m))
    batch = max(1, 2_000_000 // max(n * m, 1))
    for b0 in range(0, resamples, batch):
        b1 = min(resamples, b0 + batch)
        idx = rng.integers(0, n, size=(b1 - b0, n))
        Z = Y[idx]  # (b, n, m)
        Zc = Z - Z.mean(axis=1, keepdims=True)
        sig[b0:b1] = np.sqrt(np.sum(Zc * Zc, axis=1) / (n - ddof))
    return sig


def percentile_interval(values: NDArray[np.float64], level: float = 0.95, axis: int = 0) -> Interval:
    """Percentile interval of bootstrap replicates along ``axis``."""
    a = 100 * (1.0 - level) / 2
    lo, hi = np.percentile(values, [a, 100 - a], axis=axis)
    return Interval(np.asarray(lo), np.asarray(hi))


def bootstrap_intervals(
    Y: NDArray[np.float64], *, ddof: int, seed: int, resamples: int = BOOTSTRAP_RESAMPLES, level: float = 0.95
) -> dict[str, Interval]:
    """Percentile bootstrap intervals for each sigma and for ``sqrt(trace)``; reproducible from
    ``seed`` (see :func:`bootstrap_sigmas`)."""
    n, m = Y.shape
    if n < 2:
        nan = np.full(m, np.nan)
        return {"sigma": Interval(nan, nan), "delta": Interval(np.array(np.nan), np.array(np.nan))}
    sig = bootstrap_sigmas(Y, ddof=ddof, seed=seed, resamples=resamples)
    delta = np.sqrt(np.sum(sig**2, axis=1))
    return {"sigma": percentile_interval(sig, level), "delta": percentile_interval(delta, level)}


def running_sigma(Y: NDArray[np.float64], ddof: int = 1, level: float = 0.95) -> tuple[
    NDArray[np.int_], NDArray[np.float64], Interval, NDArray[np.float64], Interval
]:
    """Running estimates after the first ``n`` samples, ``n = 2..N``.

    Returns
    -------
    (n, sigma, sigma_interval, delta, delta_interval)
        ``sigma`` shape ``(N-1, m)``; ``delta`` shape ``(N-1,)``; intervals chi-square /
        Satterthwaite (normal theory) at each ``n``.
    """
    N, m = Y.shape
    c = Y - Y.mean(axis=0)  # shift for numerical stability of the running sums
    s1 = np.cumsum(c, axis=0)
    s2 = np.cumsum(c * c, axis=0)
    outer = np.cumsum(c[:, :, None] * c[:, None, :], axis=0) if m <= 16 else None
    ns = np.arange(1, N + 1)
    Q = s2 - s1 * s1 / ns[:, None]
    Q = np.maximum(Q, 0.0)[1:]
    n = ns[1:]
    sigma = np.sqrt(Q / (n - ddof)[:, None])
    a = 1.0 - level
    lo = np.sqrt(Q / stats.chi2.ppf(1 - a / 2, n - 1)[:, None])
    hi = np.sqrt(Q / stats.chi2.ppf(a / 2, n - 1)[:, None])
    tr = Q.sum(axis=1)
    delta = np.sqrt(tr / (n - ddof))
    if outer is not None:
        M = outer[1:] - s1[1:, :, None] * s1[1:, None, :] / n[:, None, None]
        tr2 = np.sum(M * M, axis=(1, 2))
        nu = np.where(tr2 > 0, (n - 1) * tr * tr / np.where(tr2 > 0, tr2, 1.0), n - 1)
    else:
        nu = (n - 1).astype(float)
    dlo = np.sqrt(tr * nu / ((n - 1) * stats.chi2.ppf(1 - a / 2, nu)))
    dhi = np.sqrt(tr * nu / ((n - 1) * stats.chi2.ppf(a / 2, nu)))
    return n, sigma, Interval(lo, hi), delta, Interval(dlo, dhi)
