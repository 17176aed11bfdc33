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
