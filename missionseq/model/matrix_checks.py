"""Small pure-Python matrix checks for literal values (the checker imports no numerics).

Only for the small matrices scripts contain (6x6 covariances): a cyclic Jacobi eigenvalue
iteration, accurate to round-off for symmetric matrices.
"""
from __future__ import annotations

import math
from typing import Sequence


def symmetric_eigenvalues(a: Sequence[Sequence[float]], sweeps: int = 60) -> list[float]:
    """Eigenvalues (ascending) of a real symmetric matrix by cyclic Jacobi rotations."""
    n = len(a)
    m = [list(map(float, row)) for row in a]
    for _ in range(sweeps):
        off = sum(m[i][j] ** 2 for i in range(n) for j in range(n) if i != j)
        scale = sum(m[i][i] ** 2 for i in range(n)) or 1.0
        if off <= 1e-30 * scale:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                if m[p][q] == 0.0:
                    continue
                theta = (m[q][q] - m[p][p]) / (2.0 * m[p][q])
                t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    mkp, mkq = m[k][p], m[k][q]
                    m[k][p] = c * mkp - s * mkq
                    m[k][q] = s * mkp + c * mkq
                for k in range(n):
                    mpk, mqk = m[p][k], m[q][k]
                    m[p][k] = c * mpk - s * mqk
                    m[q][k] = s * mpk + c * mqk
    return sorted(m[i][i] for i in range(n))


def asymmetry(a: Sequence[Sequence[float]]) -> float:
    """Largest |a_ij - a_ji| relative to the largest |a_ij|."""
    n = len(a)
    big = max((abs(x) for row in a for x in row), default=0.0) or 1.0
    return max((abs(a[i][j] - a[j][i]) for i in range(n) for j in range(i + 1, n)), default=0.0) / big


def psd_problem(a: Sequence[Sequence[float]], rel_tol: float = 1e-12) -> str | None:
    """Why ``a`` is not a valid covariance (symmetric positive semi-definite), or None.

    Eigenvalues down to ``-rel_tol * max|eig|`` count as zero (round-off).
    """
    if asymmetry(a) > 1e-12:
        return f"is not symmetric (largest relative asymmetry {asymmetry(a):.3g})"
    eig = symmetric_eigenvalues(a)
    top = max(abs(e) for e in eig) or 1.0
    if eig[0] < -rel_tol * top:
        return f"is not positive semi-definite: its smallest eigenvalue is {eig[0]:.6g}"
    return None
