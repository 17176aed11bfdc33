"""IPOPT's ApplicationReturnStatus codes -> :class:`Status`, success flag and a clear message."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from missionseq.solvers.results import Status


@dataclass(frozen=True, slots=True)
class IpoptOutcome:
    """How one IPOPT return code is reported."""

    status: Status
    success: bool
    message: str


IPOPT_OUTCOMES: Mapping[int, IpoptOutcome] = {
    0: IpoptOutcome(Status.CONVERGED, True,
                    "IPOPT converged: optimal point found within tol"),
    1: IpoptOutcome(Status.IPOPT_ACCEPTABLE, True,
                    "IPOPT stopped at an acceptable point: acceptable_tol was met for acceptable_iter "
                    "iterations but tol was not"),
    2: IpoptOutcome(Status.IPOPT_INFEASIBLE, False,
                    "IPOPT found the constraints locally infeasible: no point near the iterates "
                    "satisfies them (check the constraint values and bounds)"),
    3: IpoptOutcome(Status.IPOPT_SEARCH_DIRECTION_TOO_SMALL, False,
                    "IPOPT stopped: the search direction became too small (noisy derivatives? try "
                    "larger Perturbation or CentralDifference)"),
    4: IpoptOutcome(Status.IPOPT_DIVERGING, False,
                    "IPOPT stopped: the iterates are diverging (the problem may be unbounded; add "
                    "bounds to the variables)"),
    5: IpoptOutcome(Status.IPOPT_USER_STOP, False, "IPOPT stopped on request of the callback"),
    6: IpoptOutcome(Status.IPOPT_FEASIBLE_POINT_FOUND, False,
                    "IPOPT found a feasible point but did not optimise (square problem mode)"),
    -1: IpoptOutcome(Status.MAX_ITERATIONS, False,
                     "IPOPT did not converge within max_iter iterations"),
    -2: IpoptOutcome(Status.IPOPT_RESTORATION_FAILED, False,
                     "IPOPT's feasibility restoration failed: it could not find a point reducing the "
                     "constraint violation (infeasible or badly scaled constraints)"),
    -3: IpoptOutcome(Status.IPOPT_STEP_COMPUTATION_ERROR, False,
                     "IPOPT could not compute a step (singular or badly scaled derivatives)"),
    -4: IpoptOutcome(Status.IPOPT_CPU_TIME, False, "IPOPT exceeded max_cpu_time"),
    -5: IpoptOutcome(Status.IPOPT_WALL_TIME, False, "IPOPT exceeded max_wall_time"),
    -10: IpoptOutcome(Status.IPOPT_TOO_FEW_DEGREES_OF_FREEDOM, False,
                      "IPOPT: not enough degrees of freedom: more equality constraints than free "
                      "variables"),
    -11: IpoptOutcome(Status.IPOPT_INVALID_PROBLEM, False, "IPOPT: invalid problem definition"),
    -12: IpoptOutcome(Status.IPOPT_INVALID_OPTION, False, "IPOPT rejected an option value"),
    -13: IpoptOutcome(Status.IPOPT_INVALID_NUMBER, False,
                      "IPOPT stopped: the objective, a constraint or a derivative is NaN or "
                      "infinite at the starting point or could not be recovered from"),
}

_INTERNAL = IpoptOutcome(Status.IPOPT_INTERNAL_ERROR, False, "IPOPT failed internally")


def ipopt_outcome(code: int) -> IpoptOutcome:
    """Outcome for an IPOPT return code (unknown and internal codes map to an internal error)."""
    found = IPOPT_OUTCOMES.get(int(code))
    if found is not None:
        return found
    return IpoptOutcome(_INTERNAL.status, False, f"{_INTERNAL.message} (status {int(code)})")
