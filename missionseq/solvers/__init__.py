"""missionseq.solvers: GMAT's differential corrector and an IPOPT optimizer on plain callables.

Generic: nothing here knows about spacecraft. The interpreter turns a Target or Optimize body into
a callable of the varied quantities and hands it to :func:`solve` or :func:`optimize`.
"""
from missionseq.solvers.differential_corrector import CORRECTOR_ALGORITHMS, solve
from missionseq.solvers.errors import EvaluationFailed, SolverError
from missionseq.solvers.finite_difference import DERIVATIVE_METHODS
from missionseq.solvers.gmat_optimizers import derivative_method_for, ipopt_options_for
from missionseq.solvers.ipopt_optimizer import DEFAULT_IPOPT_OPTIONS, optimize
from missionseq.solvers.results import IterationRecord, OptimizeResult, SolveResult, SolverResult, Status
from missionseq.solvers.variables import VarySpec

__all__ = [
    "solve", "optimize", "VarySpec", "SolveResult", "OptimizeResult", "SolverResult", "IterationRecord", "Status",
    "SolverError", "EvaluationFailed", "ipopt_options_for", "derivative_method_for", "CORRECTOR_ALGORITHMS",
    "DERIVATIVE_METHODS", "DEFAULT_IPOPT_OPTIONS",
]
