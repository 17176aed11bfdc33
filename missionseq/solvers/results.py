"""Result objects of the solvers: scipy-style (``x``, ``fun``, ``success``, ``status``,
``message``, ``nit``, ``nfev``) plus the per-iteration history the reports need.

A solve that does not converge is a result with ``success=False``; only misuse raises
:class:`~missionseq.solvers.errors.SolverError`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Mapping

import numpy as np


class Status(str, Enum):
    """How a solve ended. The value is the stable string used in reports."""

    CONVERGED = "converged"
    MAX_ITERATIONS = "max_iterations"
    SINGULAR_JACOBIAN = "singular_jacobian"
    NONFINITE_VALUE = "nonfinite_value"
    IPOPT_ACCEPTABLE = "ipopt_solved_to_acceptable_level"
    IPOPT_INFEASIBLE = "ipopt_infeasible_problem_detected"
    IPOPT_SEARCH_DIRECTION_TOO_SMALL = "ipopt_search_direction_becomes_too_small"
    IPOPT_DIVERGING = "ipopt_diverging_iterates"
    IPOPT_USER_STOP = "ipopt_user_requested_stop"
    IPOPT_FEASIBLE_POINT_FOUND = "ipopt_feasible_point_found"
    IPOPT_RESTORATION_FAILED = "ipopt_restoration_failed"
    IPOPT_STEP_COMPUTATION_ERROR = "ipopt_error_in_step_computation"
    IPOPT_CPU_TIME = "ipopt_maximum_cputime_exceeded"
    IPOPT_WALL_TIME = "ipopt_maximum_walltime_exceeded"
    IPOPT_TOO_FEW_DEGREES_OF_FREEDOM = "ipopt_not_enough_degrees_of_freedom"
    IPOPT_INVALID_PROBLEM = "ipopt_invalid_problem_definition"
    IPOPT_INVALID_OPTION = "ipopt_invalid_option"
    IPOPT_INVALID_NUMBER = "ipopt_invalid_number_detected"
    IPOPT_INTERNAL_ERROR = "ipopt_internal_error"

    def __str__(self) -> str:
        return self.value


def _empty() -> np.ndarray:
    return np.zeros(0)


@dataclass(frozen=True)
class IterationRecord:
    """One iteration of a solver, in the user's units.

    Attributes
    ----------
    iteration : int
        0 for the initial guess, then 1, 2, ... (differential corrector: nominal passes;
        IPOPT: its iteration counter).
    x : ndarray (n,)
        Variables at this iteration (user units).
    residual : ndarray (m,)
        Differential corrector: achieved - desired for each goal. Empty for IPOPT.
    constraints : ndarray (m,)
        IPOPT: value of each constraint's left-hand side. Empty for the corrector.
    errors : ndarray (m,)
        Corrector: ``|residual|``; IPOPT: violation of each constraint (>= 0, 0 if satisfied).
    objective : float or None
        IPOPT: objective value; None for the corrector.
    nfev : int
        User-function evaluations so far (including this iteration's).
    step : ndarray (n,) or None
        Corrector: the change applied to ``x`` after this iteration (user units, after MaxStep
        scaling and clamping to bounds); None on the last iteration and for IPOPT.
    step_scale : float
        Corrector: the uniform factor (<= 1) MaxStep imposed on the Newton step; 1.0 otherwise.
    jacobian : ndarray (m, n), scipy.sparse CSC matrix, or None
        Corrector: d(residual)/dx used for the step (user units; sparse when the analytic
        Jacobian was); None when the algorithm only keeps an inverse (ModifiedBroyden after its
        first iteration).
    info : Mapping[str, float]
        Solver-specific numbers (IPOPT: ``inf_pr``, ``inf_du``, ``mu``, ``alg_mod`` ...).
    """

    iteration: int
    x: np.ndarray
    residual: np.ndarray = field(default_factory=_empty)
    constraints: np.ndarray = field(default_factory=_empty)
    errors: np.ndarray = field(default_factory=_empty)
    objective: float | None = None
    nfev: int = 0
    step: np.ndarray | None = None
    step_scale: float = 1.0
    jacobian: object = None
    info: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class SolverResult:
    """Fields every solver result has (scipy-style names).

    Attributes
    ----------
    success : bool
    status : Status
    message : str
    nit : int
    nfev : int
        Calls of the user function.
    njev : int
        Calls of the user's analytic derivative function, if one was given.
    history : tuple[IterationRecord, ...]
    wall_s : float
        Wall-clock time of the solve (s).
    algorithm, derivative_method : str
    variable_names : tuple[str, ...]
    warnings : tuple[str, ...]
        Things the user should know (perturbation applied outside a bound, ignored MaxStep, ...).
    """

    success: bool
    status: Status
    message: str
    nit: int
    nfev: int
    njev: int
    history: tuple[IterationRecord, ...]
    wall_s: float
    algorithm: str
    derivative_method: str
    variable_names: tuple[str, ...]
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True, kw_only=True)
class SolveResult(SolverResult):
    """Outcome of :func:`missionseq.solvers.solve` (a Target with a differential corrector).

    Besides the :class:`SolverResult` fields:

    Attributes
    ----------
    x : ndarray (n,)
        Variables of the last nominal pass (user units): the solution when ``success``.
    fun : ndarray (m,)
        Residual (achieved - desired) at ``x``.
    success : bool
        Every ``|fun[i]| <= tolerances[i]``.
    nit : int
        Number of nominal passes (``len(history)``); corrections applied = ``nit - 1``.
    nfev : int
        Calls of the residual function (nominal and perturbed).
    goal_names : tuple[str, ...]
    tolerances : ndarray (m,)
    jacobian : ndarray (m, n), scipy.sparse CSC matrix, or None
        Last Jacobian d(residual)/dx (user units), when the algorithm has one (sparse when the
        analytic Jacobian was sparse or had a ``jacobian_structure``).
    conditioning : Mapping or None
        The last factorised Jacobian (:func:`missionseq.solvers.linalg.factorize`): ``method``
        (``dense-svd``, ``sparse-lu``, ``sparse-augmented``, ``sparse-lsmr``), ``sigma_max``,
        ``sigma_min``, ``ratio`` of the scaled and equilibrated Jacobian (estimates when
        ``estimated``), ``rank``, ``truncated`` (singular values dropped), ``rank_tolerance``,
        ``shape``, and on the sparse route ``fallback``, ``alpha``, ``lsmr_*``. JSON-ready values.
        None when no step was factorised (converged on the initial guess).
    """

    x: np.ndarray
    fun: np.ndarray
    goal_names: tuple[str, ...]
    tolerances: np.ndarray
    jacobian: object = None
    conditioning: Mapping[str, object] | None = None


@dataclass(frozen=True, kw_only=True)
class OptimizeResult(SolverResult):
    """Outcome of :func:`missionseq.solvers.optimize` (an Optimize with IPOPT).

    Besides the :class:`SolverResult` fields:

    Attributes
    ----------
    x : ndarray (n,)
        IPOPT's final point (user units).
    fun : float
        Objective at ``x``.
    constraints : ndarray (m,)
        Constraint left-hand sides at ``x``.
    constraint_errors : ndarray (m,)
        Violation of each constraint at ``x`` (>= 0).
    success : bool
        IPOPT status 0 (Solve_Succeeded) or 1 (Solved_To_Acceptable_Level).
    ipopt_status : int
        IPOPT's ApplicationReturnStatus code.
    nit : int
        IPOPT iterations.
    nfev : int
        Calls of the user's ``evaluate`` (distinct points; IPOPT's repeated requests are cached).
    algorithm : str
        ``"IPOPT"``.
    constraint_names : tuple[str, ...]
    constraint_kinds : tuple[str, ...]
    constraint_values : ndarray (m,)
    multipliers : ndarray (m,)
        IPOPT's constraint multipliers at ``x`` (Lagrangian ``f + multipliers @ g``).
    options : Mapping[str, object]
        IPOPT options actually set.
    """

    x: np.ndarray
    fun: float
    constraints: np.ndarray
    constraint_errors: np.ndarray
    ipopt_status: int
    constraint_names: tuple[str, ...]
    constraint_kinds: tuple[str, ...]
    constraint_values: np.ndarray
    multipliers: np.ndarray
    options: Mapping[str, object]
