"""Sigma-point sets for the unscented transform.

Every set implements :class:`SigmaPointSet`: ``points(mean, cov)`` gives the points as rows,
``weights(L)`` the mean and covariance weights. The points are built from the lower Cholesky
factor ``S`` of ``cov`` (``cov = S S^T``), using its *columns* as the paper does (eq. 6); a singular
but valid PSD covariance falls back to the eigen square root (:func:`sqrt_factor`).

The paper's set (eqs. 6-10, with ``lambda = alpha^2 (L + kappa) - L``) is already van der Merwe's
*scaled* unscented transform; Julier and Uhlmann's original 1997 set is its ``alpha = 1, beta = 0``
case (then ``lambda = kappa``). So :class:`JulierSigmaPoints` and :class:`ScaledSigmaPoints` share one
formula and differ only in their defaults; :func:`paper` and :func:`scaled` are the named presets.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionseq.covariance.validation import CovarianceError, sqrt_factor, validate_covariance


@runtime_checkable
class SigmaPointSet(Protocol):
    """A deterministic set of sample points with weights reproducing a mean and covariance."""

    def n_points(self, L: int) -> int:
        """Number of points for an ``L``-dimensional input."""
        ...

    def weights(self, L: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(Wm, Wc)``, each shape ``(n_points(L),)``: mean and covariance weights."""
        ...

    def points(self, mean: ArrayLike, cov: ArrayLike) -> NDArray[np.float64]:
        """The points, shape ``(n_points(L), L)``, row ``k`` is point ``k``."""
        ...

    def describe(self) -> str:
        """One line naming the set and its parameters (for reports and run fingerprints)."""
        ...


def _mean_cov(mean: ArrayLike, cov: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    m = np.asarray(mean, dtype=float).reshape(-1)
    P = validate_covariance(cov, "input covariance", size=m.size)
    return m, P


@dataclass(frozen=True)
class JulierSigmaPoints:
    """The paper's ``2L+1`` set (eqs. 6-10).

    ``chi_0 = m``, ``chi_{j} = m + sqrt(L+lambda) S[:, j]``, ``chi_{L+j} = m - sqrt(L+lambda) S[:, j]``
    with ``lambda = alpha^2 (L + kappa) - L``; ``W0m = lambda/(L+lambda)``,
    ``W0c = W0m + 1 - alpha^2 + beta``, ``Wk = 1/(2(L+lambda))``.

    Parameters
    ----------
    alpha : float
        Spread of the points (``> 0``).
    beta : float
        Prior knowledge of the distribution (2 is optimal for a Gaussian).
    kappa : float
        Secondary scaling. ``L + lambda`` must be positive.

    Notes
    -----
    Defaults are the paper's ``alpha = 1, beta = 0, kappa = -3``: for ``L = 6`` that gives
    ``lambda = -3``, ``W0 = -1``, ``Wk = 1/6``. A negative centre weight can make the output
    covariance indefinite; :func:`~missionseq.covariance.unscented_transform` reports it.
    """

    alpha: float = 1.0
    beta: float = 0.0
    kappa: float = -3.0

    def lam(self, L: int) -> float:
        """``lambda = alpha^2 (L + kappa) - L`` (eq. 10)."""
        return self.alpha**2 * (L + self.kappa) - L

    def _spread(self, L: int) -> float:
        c = L + self.lam(L)
        if not (self.alpha > 0.0) or not (c > 0.0) or not np.isfinite(c):
            raise CovarianceError(
                f"{self.describe()}: L + lambda = {c:.6g} for L = {L}; it must be positive "
                "(choose alpha > 0 and kappa > -L)"
            )
        return c

    def n_points(self, L: int) -> int:
        return 2 * L + 1

    def weights(self, L: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        c = self._spread(L)
        lam = self.lam(L)
        Wm = np.full(2 * L + 1, 1.0 / (2.0 * c))
        Wc = Wm.copy()
        Wm[0] = lam / c
        Wc[0] = lam / c + (1.0 - self.alpha**2 + self.beta)
        return Wm, Wc

    def points(self, mean: ArrayLike, cov: ArrayLike) -> NDArray[np.float64]:
        m, P = _mean_cov(mean, cov)
        L = m.size
        D = np.sqrt(self._spread(L)) * sqrt_factor(P)  # columns: the paper's sqrt((L+lambda) P)_j
        return np.vstack([m[None, :], m[None, :] + D.T, m[None, :] - D.T])

    def describe(self) -> str:
        return f"{type(self).__name__}(alpha={self.alpha!r}, beta={self.beta!r}, kappa={self.kappa!r})"


@dataclass(frozen=True)
class ScaledSigmaPoints(JulierSigmaPoints):
    """Van der Merwe's scaled set: the same formula as :class:`JulierSigmaPoints` with the usual
    Gaussian defaults ``alpha = 1e-3, beta = 2, kappa = 0`` (points close to the mean; a large
    negative centre weight, exact for linear maps and second-order accurate otherwise)."""

    alpha: float = 1e-3
    beta: float = 2.0
    kappa: float = 0.0


def paper() -> JulierSigmaPoints:
    """The paper's choice (section 6.4): ``alpha = 1, beta = 0, kappa = -3``."""
    return JulierSigmaPoints(1.0, 0.0, -3.0)


def scaled(alpha: float = 1e-3, beta: float = 2.0, kappa: float = 0.0) -> ScaledSigmaPoints:
    """The scaled unscented transform with small ``alpha``, ``beta = 2``, ``kappa = 0``."""
    return ScaledSigmaPoints(alpha, beta, kappa)


@dataclass(frozen=True)
class SimplexSigmaPoints:
    """``L+1`` equally weighted points on a regular simplex (Julier 2003; as filterpy's set).

    The unit simplex ``C`` (shape ``(L, L+1)``) has zero row means and ``C C^T / (L+1) = I``;
    the points are ``m + S C[:, k]``. Fewest points that match mean and covariance; no symmetry,
    so odd moments are not matched.
    """

    def n_points(self, L: int) -> int:
        return L + 1

    def weights(self, L: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        w = np.full(L + 1, 1.0 / (L + 1))
        return w, w.copy()

    @staticmethod
    def unit_simplex(L: int) -> NDArray[np.float64]:
        """Standardised points as columns, shape ``(L, L+1)``."""
        lam = L / (L + 1.0)
        C = np.array([[-1.0 / np.sqrt(2.0 * lam), 1.0 / np.sqrt(2.0 * lam)]])
        for d in range(2, L + 1):
            row = np.full((1, C.shape[1] + 1), 1.0 / np.sqrt(lam * d * (d + 1)))
            row[0, -1] = -d / np.sqrt(lam * d * (d + 1))
            C = np.vstack([np.hstack([C, np.zeros((C.shape[0], 1))]), row])
        return np.sqrt(L) * C

    def points(self, mean: ArrayLike, cov: ArrayLike) -> NDArray[np.float64]:
        m, P = _mean_cov(mean, cov)
        return m[None, :] + (sqrt_factor(P) @ self.unit_simplex(m.size)).T

    def describe(self) -> str:
        return "SimplexSigmaPoints()"
