"""Covariance analyses around any black box: unscented transform, linear covariance, Monte Carlo.

Generic: knows nothing of spacecraft. The black box ``f(x) -> u`` maps an input vector (for the
study, the planning-epoch state) to an output vector (the planned maneuvers). See
``docs/covariance.md``.
"""
from missionseq.covariance.execution import Execution, ExecutionError, SampleExecutor, open_executor, run_samples
from missionseq.covariance.methods import (
    linear_covariance,
    monte_carlo,
    monte_carlo_inputs,
    sample_rng,
    unscented_transform,
)
from missionseq.covariance.progress import ProgressBar
from missionseq.covariance.results import CovarianceResult
from missionseq.covariance.samples import SampleOutcome, SampleRecord, evaluate_sample
from missionseq.covariance.sigma_points import (
    JulierSigmaPoints,
    ScaledSigmaPoints,
    SigmaPointSet,
    SimplexSigmaPoints,
    paper,
    scaled,
)
from missionseq.covariance.statistics import Interval
from missionseq.covariance.store import ResultsStore, StoredRun, StoreError
from missionseq.covariance.tables import summary_table
from missionseq.covariance.validation import (
    CovarianceError,
    RepairReport,
    repair_covariance,
    rotate_state_covariance,
    validate_covariance,
)

__all__ = [
    "CovarianceError", "CovarianceResult", "Execution", "ExecutionError", "Interval", "JulierSigmaPoints",
    "ProgressBar", "RepairReport", "ResultsStore", "SampleExecutor", "SampleOutcome", "SampleRecord",
    "ScaledSigmaPoints", "SigmaPointSet", "SimplexSigmaPoints", "StoreError", "StoredRun", "evaluate_sample",
    "linear_covariance", "monte_carlo", "monte_carlo_inputs", "open_executor", "paper", "repair_covariance",
    "rotate_state_covariance", "run_samples", "sample_rng", "scaled", "summary_table", "unscented_transform", "validate_covariance",
]
