"""Checking and repairing covariance matrices; their square roots.

A covariance handed to an analysis must be symmetric positive semi-definite (PSD). The check is
done on the *correlation* matrix ``R = D^-1/2 P D^-1/2`` (``D = diag P``) so that it does not depend
on units: a state covariance mixes km² (~1) and km²/s² (~1e-10) and an absolute eigenvalue
tolerance would hide a broken velocity block. Nothing is repaired silently; repairs are explicit
calls returning a :class:`RepairReport`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionseq.lang.diagnostics import MissionseqError

#: Relative tolerances used by :func:`validate_covariance` (on the correlation matrix).
SYMMETRY_RTOL = 1e-9
EIGEN_TOL = 1e-10


class CovarianceError(MissionseqError):
    """A covariance (or a covariance analysis) is unusable: not symmetric PSD, wrong shape, ..."""

    exit_code = 2


@dataclass(frozen=True)
class CovarianceCheck:
    """Facts about a covariance matrix (no judgement).

    Attributes
    ----------
    min_eigenvalue : float
        Smallest eigenvalue of the symmetric part of ``P`` (units of ``P``).
    min_correlation_eigenvalue : float
        Smallest eigenvalue of the correlation matrix (dimensionless; ``nan`` if a variance is
        negative).
    max_asymmetry : float
        ``max |P_ij - P_ji| / sqrt(|P_ii P_jj|)``.
    max_abs_correlation : float
        Largest off-diagonal ``|R_ij|`` (above 1 means the matrix cannot be a covariance).
    """

    min_eigenvalue: float
    min_correlation_eigenvalue: float
    max_asymmetry: float
    max_abs_correlation: float


def _scales(P: NDArray[np.float64]) -> NDArray[np.float64]:
    d = np.sqrt(np.abs(np.diag(P)))
    return np.where(d > 0.0, d, 1.0)


def correlation(P: NDArray[np.float64]) -> NDArray[np.float64]:
    """Correlation matrix of ``P`` (zero-variance components get a unit scale)."""
    s = _scales(P)
    return P / np.outer(s, s)


def inspect_covariance(P: ArrayLike) -> CovarianceCheck:
    """Eigenvalue, symmetry and correlation facts of a square matrix (see :class:`CovarianceCheck`)."""
    A = np.asarray(P, dtype=float)
    s = _scales(A)
    asym = float(np.max(np.abs(A - A.T) / np.outer(s, s))) if A.size else 0.0
    B = 0.5 * (A + A.T)
    min_eig = float(np.linalg.eigvalsh(B)[0]) if A.size else 0.0
    if np.any(np.diag(B) < 0.0):
        min_corr, max_corr = float("nan"), float("nan")
    else:
        R = correlation(B)
        min_corr = float(np.linalg.eigvalsh(R)[0])
        off = np.abs(R - np.diag(np.diag(R)))
        max_corr = float(off.max()) if off.size else 0.0
    return CovarianceCheck(min_eig, min_corr, asym, max_corr)


def validate_covariance(P: ArrayLike, name: str = "covariance", *, size: int | None = None) -> NDArray[np.float64]:
    """Return ``P`` as a symmetric float array, or raise :class:`CovarianceError` naming it.

    Parameters
    ----------
    P : array_like, shape (L, L)
        Candidate covariance.
    name : str
        How the error message names the matrix (e.g. ``"Sat.OrbitCovariance"``).
    size : int, optional
        Required dimension ``L``.

    Returns
    -------
    ndarray, shape (L, L)
        The symmetrised matrix ``(P + P.T) / 2``.

    Raises
    ------
    CovarianceError
        Not square / wrong size / non-finite / not symmetric (relative ``1e-9`` on the correlation
        scale) / not PSD (smallest correlation eigenvalue below ``-1e-10``). The message gives the
        smallest eigenvalue of ``P`` and of its correlation matrix and points at
        :func:`repair_covariance`.
    """
    A = np.asarray(P, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise CovarianceError(f"{name}: expected a square matrix, got shape {A.shape}")
    if size is not None and A.shape[0] != size:
        raise CovarianceError(f"{name}: expected a {size}x{size} matrix, got {A.shape[0]}x{A.shape[1]}")
    if not np.all(np.isfinite(A)):
        raise CovarianceError(f"{name}: contains non-finite entries")
    chk = inspect_covariance(A)
    if chk.max_asymmetry > SYMMETRY_RTOL:
        raise CovarianceError(
            f"{name} is not symmetric (largest relative asymmetry {chk.max_asymmetry:.3g}); "
            "give the full symmetric matrix"
        )
    if np.any(np.diag(A) < 0.0):
        k = int(np.argmin(np.diag(A)))
        raise CovarianceError(
            f"{name} is not positive semi-definite: variance [{k},{k}] = {A[k, k]:.6g} is negative; "
            f"smallest eigenvalue {chk.min_eigenvalue:.6g}"
        )
    if chk.min_correlation_eigenvalue < -EIGEN_TOL:
        raise CovarianceError(
            f"{name} is not positive semi-definite: smallest eigenvalue {chk.min_eigenvalue:.6g} "
            f"(smallest eigenvalue of its correlation matrix {chk.min_correlation_eigenvalue:.6g}, "
            f"largest |correlation| {chk.max_abs_correlation:.4g}); repair it explicitly with "
            "repair_covariance(P, method='nearest_psd' or 'correlation')"
        )
    return 0.5 * (A + A.T)


@dataclass(frozen=True)
class RepairReport:
    """What :func:`repair_covariance` changed.

    Attributes
    ----------
    method : str
        ``"nearest_psd"`` or ``"correlation"``.
    frobenius_change : float
        ``||P_fixed - P||_F`` (units of ``P``).
    relative_change : float
        ``||P_fixed - P||_F / ||P||_F``.
    min_eigenvalue_before, min_eigenvalue_after : float
        Smallest eigenvalue of ``P`` and ``P_fixed``.
    min_correlation_eigenvalue_before, min_correlation_eigenvalue_after : float
        Same for their correlation matrices.
    max_correlation_change : float
        Largest change of an off-diagonal correlation coefficient.
    sigma_before, sigma_after : ndarray, shape (L,)
        Square roots of the diagonals.
    iterations : int
        Alternating-projection iterations (0 for ``nearest_psd``).
    """

    method: str
    frobenius_change: float
    relative_change: float
    min_eigenvalue_before: float
    min_eigenvalue_after: float
    min_correlation_eigenvalue_before: float
    min_correlation_eigenvalue_after: float
    max_correlation_change: float
    sigma_before: NDArray[np.float64]
    sigma_after: NDArray[np.float64]
    iterations: int

    def __str__(self) -> str:
        return (
            f"covariance repaired ({self.method}): Frobenius change {self.frobenius_change:.4g} "
            f"({100 * self.relative_change:.3g} %), smallest eigenvalue {self.min_eigenvalue_before:.4g} -> "
            f"{self.min_eigenvalue_after:.4g}, smallest correlation eigenvalue "
            f"{self.min_correlation_eigenvalue_before:.4g} -> {self.min_correlation_eigenvalue_after:.4g}, "
            f"largest correlation change {self.max_correlation_change:.4g}, "
            f"sigma {np.array2string(self.sigma_before, precision=4)} -> "
            f"{np.array2string(self.sigma_after, precision=4)}"
        )


def _clip_eigen(A: NDArray[np.float64], floor: float) -> NDArray[np.float64]:
    w, V = np.linalg.eigh(0.5 * (A + A.T))
    X = (V * np.maximum(w, floor)) @ V.T
    return 0.5 * (X + X.T)


def nearest_correlation(
    R: ArrayLike, *, floor: float = 0.0, tol: float = 1e-12, max_iterations: int = 10_000
) -> tuple[NDArray[np.float64], int]:
    """Nearest correlation matrix in the Frobenius norm (Higham 2002, alternating projections).

    Dykstra-corrected alternation between the PSD cone (eigenvalues clipped at ``floor``) and the
    unit-diagonal matrices. The result is finally rescaled to an exact unit diagonal, which keeps it
    PSD.

    Parameters
    ----------
    R : array_like, shape (L, L)
        Symmetric matrix with (ideally) unit diagonal.
    floor : float
        Lower bound on the eigenvalues (``> 0`` gives a positive-definite result).
    tol : float
        Stop when successive iterates differ by less than ``tol`` (relative Frobenius).

    Returns
    -------
    (X, iterations)
    """
    A = np.asarray(R, dtype=float)
    A = 0.5 * (A + A.T)
    Y = A.copy()
    dS = np.zeros_like(A)
    it = 0
    for it in range(1, max_iterations + 1):
        Rk = Y - dS
        X = _clip_eigen(Rk, floor)
        dS = X - Rk
        Y_new = X.copy()
        np.fill_diagonal(Y_new, 1.0)
        done = np.linalg.norm(Y_new - Y) <= tol * max(np.linalg.norm(Y_new), 1.0) and np.linalg.norm(
            Y_new - X
        ) <= 1e3 * tol * np.linalg.norm(Y_new)
        Y = Y_new
        if done:
            break
    X = _clip_eigen(Y, floor)
    d = np.sqrt(np.diag(X))
    X = X / np.outer(d, d)
    np.fill_diagonal(X, 1.0)
    return 0.5 * (X + X.T), it


def repair_covariance(
    P: ArrayLike,
    method: str = "nearest_psd",
    *,
    sigma: ArrayLike | None = None,
    floor: float = 0.0,
) -> tuple[NDArray[np.float64], RepairReport]:
    """Replace a broken covariance by the nearest valid one, and say what changed.

    Parameters
    ----------
    P : array_like, shape (L, L)
        The matrix to repair (its symmetric part is used).
    method : {"nearest_psd", "correlation"}
        ``"nearest_psd"``: nearest symmetric PSD matrix in the Frobenius norm (Higham 1988: clip the
        negative eigenvalues of the symmetric part; in the units of ``P``, so the largest-variance
        block dominates). ``"correlation"``: keep the standard deviations (``sigma``, or the square
        roots of the diagonal) and replace the correlation matrix by the nearest correlation matrix
        (Higham 2002), then ``P = diag(sigma) R diag(sigma)``: unit-free, the usual choice for a
        state covariance.
    sigma : array_like, shape (L,), optional
        Standard deviations to impose (``"correlation"`` only), e.g. the published 1-sigma values
        when the printed matrix's diagonal was rounded.
    floor : float
        Eigenvalue floor (units of ``P`` for ``nearest_psd``, dimensionless for ``correlation``);
        ``> 0`` makes the result positive definite.

    Returns
    -------
    (P_fixed, report)
    """
    A = np.asarray(P, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or not np.all(np.isfinite(A)):
        raise CovarianceError(f"repair_covariance: expected a finite square matrix, got shape {A.shape}")
    B = 0.5 * (A + A.T)
    before = inspect_covariance(B)
    iterations = 0
    if method == "nearest_psd":
        X = _clip_eigen(B, floor)
    elif method == "correlation":
        if sigma is None:
            if np.any(np.diag(B) < 0.0):
                raise CovarianceError("repair_covariance: negative variance; give sigma= explicitly")
            s = np.sqrt(np.diag(B))
        else:
            s = np.asarray(sigma, dtype=float).reshape(-1)
            if s.shape != (A.shape[0],) or np.any(s < 0.0):
                raise CovarianceError(f"repair_covariance: sigma must be {A.shape[0]} non-negative values")
        Rc, iterations = nearest_correlation(correlation(B), floor=floor)
        X = Rc * np.outer(s, s)
    else:
        raise CovarianceError(f"repair_covariance: unknown method {method!r} (use 'nearest_psd' or 'correlation')")
    after = inspect_covariance(X)
    d = np.linalg.norm(X - B)
    Rb, Rx = correlation(B), correlation(X)
    off = ~np.eye(A.shape[0], dtype=bool)
    report = RepairReport(
        method=method,
        frobenius_change=float(d),
        relative_change=float(d / max(np.linalg.norm(B), np.finfo(float).tiny)),
        min_eigenvalue_before=before.min_eigenvalue,
        min_eigenvalue_after=after.min_eigenvalue,
        min_correlation_eigenvalue_before=before.min_correlation_eigenvalue,
        min_correlation_eigenvalue_after=after.min_correlation_eigenvalue,
        max_correlation_change=float(np.max(np.abs(Rx - Rb)[off])) if off.any() else 0.0,
        sigma_before=np.sqrt(np.abs(np.diag(B))),
        sigma_after=np.sqrt(np.diag(X)),
        iterations=iterations,
    )
    return X, report


def sqrt_factor(P: NDArray[np.float64]) -> NDArray[np.float64]:
    """A square root ``S`` with ``S @ S.T == P``: the lower Cholesky factor, as in the paper (eq. 6).

    If the Cholesky factorisation fails (a valid but singular PSD matrix) the symmetric eigen square
    root ``V diag(sqrt(max(w, 0)))`` is used instead; its columns span the same ellipsoid but are
    the principal axes rather than the Cholesky columns. ``P`` must already be validated.
    """
    try:
        return np.linalg.cholesky(P)
    except np.linalg.LinAlgError:
        w, V = np.linalg.eigh(P)
        return V * np.sqrt(np.maximum(w, 0.0))


def rotate_state_covariance(P: ArrayLike, axes: ArrayLike) -> NDArray[np.float64]:
    """A 6x6 position/velocity covariance given along local axes -> the same errors in the frame
    of ``axes``: ``T P Tᵀ`` with ``T = diag(A, A)``, ``A``'s columns the local unit axes in that
    frame. A rotation of the error components (how a covariance "in RIC" or "in VNB" is quoted);
    the local axes' rotation rate does not enter."""
    P = np.asarray(P, dtype=float)
    A = np.asarray(axes, dtype=float)
    if P.shape != (6, 6) or A.shape != (3, 3):
        raise CovarianceError(f"rotate_state_covariance needs a 6x6 covariance and 3x3 axes, got {P.shape}, {A.shape}")
    if not np.allclose(A.T @ A, np.eye(3), rtol=0, atol=1e-12):
        raise CovarianceError("rotate_state_covariance: the axes are not orthonormal")
    T = np.zeros((6, 6))
    T[:3, :3] = A
    T[3:, 3:] = A
    out = T @ P @ T.T
    return 0.5 * (out + out.T)
