"""Finite-difference Jacobians with GMAT's rules for perturbations near bounds.

GMAT (``DifferentialCorrector::RunPerturbation``): a one-sided perturbation that would leave a
variable's bounds is taken on the other side instead; a central difference is applied anyway
(GMAT prints a warning). GMAT's flip for a *backward* step below the lower bound subtracts
``2 * perturbation`` again, moving further out; here the flip always goes to the other side, and if
both sides are outside (bounds narrower than the perturbation) the preferred side is used with a
warning.
"""
from __future__ import annotations

from typing import Callable, Mapping

import numpy as np
import scipy.sparse as sp

from missionseq.solvers.errors import SolverError
from missionseq.solvers.variables import ScaledVariables

#: Derivative methods by GMAT name: the perturbation directions each one evaluates.
DERIVATIVE_METHODS: Mapping[str, tuple[float, ...]] = {
    "ForwardDifference": (1.0,),
    "BackwardDifference": (-1.0,),
    "CentralDifference": (1.0, -1.0),
}


def check_derivative_method(name: str, allowed: tuple[str, ...] = tuple(DERIVATIVE_METHODS)) -> None:
    """Raise :class:`SolverError` unless ``name`` is one of ``allowed``."""
    if name not in allowed:
        raise SolverError(
            f"unknown DerivativeMethod '{name}'; expected one of {', '.join(allowed)}", name)


def _inside(value: float, lo: float, hi: float) -> bool:
    return lo <= value <= hi


def finite_difference_jacobian(
    fun: Callable[[np.ndarray], np.ndarray],
    s: np.ndarray,
    f0: np.ndarray,
    variables: ScaledVariables,
    method: str,
    warn: Callable[[str], None],
) -> np.ndarray:
    """Jacobian of ``fun`` at the scaled point ``s`` by finite differences.

    Parameters
    ----------
    fun : callable
        Scaled variables (n,) -> values (m,).
    s : ndarray (n,)
        Scaled point.
    f0 : ndarray (m,)
        ``fun(s)`` (not re-evaluated; unused by central differences).
    variables : ScaledVariables
        Supplies the scaled perturbations and bounds.
    method : str
        A key of :data:`DERIVATIVE_METHODS`.
    warn : callable
        Receives a message when a perturbation is applied outside a bound.

    Returns
    -------
    ndarray (m, n)
        d fun / d s.
    """
    directions = DERIVATIVE_METHODS[method]
    n = variables.n
    jac = np.empty((np.size(f0), n))
    for i in range(n):
        p = variables.perturbation[i]
        lo, hi = variables.lower[i], variables.upper[i]
        name = variables.names[i]
        if len(directions) == 2:
            points = []
            for d in directions:
                sp = s.copy()
                sp[i] = s[i] + d * p
                if not _inside(sp[i], lo, hi):
                    warn(f"central-difference perturbation of '{name}' is applied outside its "
                         f"bounds (as GMAT does)")
                points.append(np.asarray(fun(sp), dtype=float))
            jac[:, i] = (points[0] - points[1]) / (2.0 * p)
            continue
        d = directions[0]
        sp = s.copy()
        sp[i] = s[i] + d * p
        if not _inside(sp[i], lo, hi):
            if _inside(s[i] - d * p, lo, hi):
                d = -d
                sp[i] = s[i] + d * p
            else:
                warn(f"perturbation of '{name}' is applied outside its bounds: the bounds are "
                     f"narrower than the perturbation")
        jac[:, i] = (np.asarray(fun(sp), dtype=float) - f0) / (d * p)
    return jac


def column_groups(structure, m: int, n: int) -> list[np.ndarray] | None:
    """Columns that share no row of ``structure = (rows, cols)``, greedily grouped (Curtis-Powell-Reid).

    Returns the groups (arrays of column indices, together covering every column), or None when
    grouping saves less than a third of the perturbations (then plain sweeps are used).
    """
    rows, cols = structure
    pattern = sp.csc_matrix((np.ones(rows.size, dtype=bool), (rows, cols)), shape=(m, n))
    used: list[np.ndarray] = []
    members: list[list[int]] = []
    for j in range(n):
        r = pattern.indices[pattern.indptr[j]:pattern.indptr[j + 1]]
        for c, taken in enumerate(used):
            if not taken[r].any():
                break
        else:
            if len(used) > (2 * n) // 3:
                return None
            used.append(np.zeros(m, dtype=bool))
            members.append([])
            c = len(used) - 1
        used[c][r] = True
        members[c].append(j)
    if 3 * len(members) > 2 * n:
        return None
    return [np.array(g, dtype=np.int64) for g in members]


def grouped_finite_difference_jacobian(
    fun: Callable[[np.ndarray], np.ndarray],
    s: np.ndarray,
    f0: np.ndarray,
    variables: ScaledVariables,
    method: str,
    warn: Callable[[str], None],
    structure,
    groups: list[np.ndarray],
) -> sp.csc_matrix:
    """Finite differences at a sparsity structure, perturbing each group of :func:`column_groups`
    at once (one evaluation per group and direction instead of one per variable).

    Each variable keeps its own perturbation and GMAT's bound rule of
    :func:`finite_difference_jacobian`; the value of entry (i, j) is read from row i of the
    evaluation where column j was perturbed, so the structure must be right: a dependence it does
    not declare corrupts the derivatives of the columns grouped with it.
    """
    rows, cols = structure
    m, n = np.size(f0), variables.n
    pattern = sp.csc_matrix((np.arange(1, rows.size + 1), (rows, cols)), shape=(m, n))
    directions = DERIVATIVE_METHODS[method]
    step = np.empty(n)  # signed perturbation of each variable (one-sided methods)
    for i in range(n):
        p, lo, hi, name = (variables.perturbation[i], variables.lower[i], variables.upper[i],
                           variables.names[i])
        if len(directions) == 2:
            if not (_inside(s[i] + p, lo, hi) and _inside(s[i] - p, lo, hi)):
                warn(f"central-difference perturbation of '{name}' is applied outside its "
                     f"bounds (as GMAT does)")
            step[i] = p
            continue
        d = directions[0]
        if not _inside(s[i] + d * p, lo, hi):
            if _inside(s[i] - d * p, lo, hi):
                d = -d
            else:
                warn(f"perturbation of '{name}' is applied outside its bounds: the bounds are "
                     f"narrower than the perturbation")
        step[i] = d * p
    values = np.zeros(rows.size)
    for group in groups:
        if len(directions) == 2:
            plus, minus = s.copy(), s.copy()
            plus[group] += step[group]
            minus[group] -= step[group]
            diff = np.asarray(fun(plus), dtype=float) - np.asarray(fun(minus), dtype=float)
            denom = 2.0 * step
        else:
            sp_ = s.copy()
            sp_[group] += step[group]
            diff = np.asarray(fun(sp_), dtype=float) - f0
            denom = step
        for j in group:
            lo, hi = pattern.indptr[j], pattern.indptr[j + 1]
            values[pattern.data[lo:hi] - 1] = diff[pattern.indices[lo:hi]] / denom[j]
    return sp.csc_matrix((values, (rows, cols)), shape=(m, n))
