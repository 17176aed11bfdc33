"""The one exception the solvers raise on purpose: misuse of the solver (bad input).

Non-convergence, a singular Jacobian or an IPOPT failure are *results* (``success=False``),
never exceptions; see :mod:`missionseq.solvers.results`.
"""
from __future__ import annotations

from missionseq.lang.diagnostics import MissionseqError


class SolverError(MissionseqError):
    """The solver was given input it cannot work with.

    Examples: an initial value outside its bounds, a zero perturbation, a non-positive tolerance,
    an unknown algorithm name, an IPOPT option IPOPT rejects, a residual of the wrong length.

    Parameters
    ----------
    message : str
        What is wrong, naming the variable, goal or option concerned.
    name : str, optional
        The variable, goal or option the problem is about (for the interpreter's diagnostics).
    """

    def __init__(self, message: str, name: str | None = None) -> None:
        self.message = message
        self.name = name
        super().__init__(message)


class EvaluationFailed(Exception):
    """``evaluate`` or ``gradient`` cannot give values at this trial point (e.g. the trajectory
    hits a body): the optimizer rejects the point and shortens its step (IPOPT's evaluation
    error), instead of ending the solve. At the initial point it is an error of the caller's."""
