"""Mapping GMAT optimizer fields to IPOPT options; the mapped options must be real IPOPT options."""
from __future__ import annotations

import numpy as np
import pytest

from missionseq.solvers import SolverError, Status, VarySpec, derivative_method_for, ipopt_options_for, optimize


def rosen(x):
    return 100.0 * (x[1] - x[0] ** 2) ** 2 + (1.0 - x[0]) ** 2, np.zeros(0)


@pytest.mark.parametrize("gmat_type,fields", [
    ("Yukon", {"MaximumIterations": 4, "OptimalityTolerance": 1e-5, "FeasibilityTolerance": 1e-6}),
    ("VF13ad", {"MaximumIterations": 4, "Tolerance": 1e-5, "FeasibilityTolerance": 1e-6}),
    ("SNOPT", {"MajorIterationsLimit": 4, "MajorOptimalityTolerance": 1e-5,
               "MajorFeasibilityTolerance": 1e-6}),
    ("FminconOptimizer", {"MaximumIterations": 4, "TolFun": 1e-5, "TolCon": 1e-6}),
])
def test_common_fields_map_and_ipopt_accepts_them(gmat_type, fields):
    options, warnings = ipopt_options_for(gmat_type, fields)
    assert options == {"max_iter": 4, "tol": 1e-5, "constr_viol_tol": 1e-6}
    assert warnings == []
    res = optimize(rosen, [VarySpec("a", -1.2), VarySpec("b", 1.0)], [], [], options=options)
    assert res.status is Status.MAX_ITERATIONS and res.nit == 4  # IPOPT honoured max_iter


def test_unmappable_fields_warn_and_reporting_fields_are_silent():
    options, warnings = ipopt_options_for("Yukon", {
        "HessianUpdateMethod": "SelfScaledBFGS", "MaximumFunctionEvals": 1000,
        "ShowProgress": True, "ReportFile": "y.data", "ReportStyle": "Normal", "Weird": 1})
    assert options == {}
    assert len(warnings) == 3
    assert any("Yukon.HessianUpdateMethod" in w for w in warnings)
    assert any("Yukon.Weird" in w for w in warnings)


def test_ipopt_optimizer_passes_ipopt_names_through():
    options, warnings = ipopt_options_for("IpoptOptimizer", {
        "MaximumIterations": 30, "mu_strategy": "adaptive", "acceptable_tol": 1e-5})
    assert options == {"max_iter": 30, "mu_strategy": "adaptive", "acceptable_tol": 1e-5}
    assert warnings == []


def test_bad_values_and_types_raise():
    with pytest.raises(SolverError, match="MaximumIterations"):
        ipopt_options_for("Yukon", {"MaximumIterations": 2.5})
    with pytest.raises(SolverError, match="TolCon"):
        ipopt_options_for("FminconOptimizer", {"TolCon": -1.0})
    with pytest.raises(SolverError, match="unknown optimizer type"):
        ipopt_options_for("Gradient", {})


def test_derivative_method_for():
    assert derivative_method_for("Yukon", {}) == "ForwardDifference"
    assert derivative_method_for("Yukon", {"UseCentralDifferences": True}) == "CentralDifference"
    assert derivative_method_for("VF13ad", {"UseCentralDifferences": "true"}) == "CentralDifference"
    assert derivative_method_for("IpoptOptimizer", {"DerivativeMethod": "CentralDifference"}) == "CentralDifference"
