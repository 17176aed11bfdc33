"""Run scripts written for GMAT's optimizers (Yukon, VF13ad, SNOPT, FminconOptimizer) on IPOPT.

:func:`ipopt_options_for` maps the fields those resources share to IPOPT options and says, as
warnings, which fields have no IPOPT equivalent. :func:`derivative_method_for` reads the
finite-difference choice (``UseCentralDifferences``). Reporting fields (ShowProgress, ReportFile,
ReportStyle) belong to the interpreter and are ignored here without warning.
"""
from __future__ import annotations

from typing import Callable, Mapping

from missionseq.solvers.errors import SolverError


def _positive_int(field: str, value: object) -> int:
    number = float(value)  # type: ignore[arg-type]
    if not number.is_integer() or number < 1:
        raise SolverError(f"{field} must be an integer >= 1 (got {value!r})", field)
    return int(number)


def _positive_real(field: str, value: object) -> float:
    number = float(value)  # type: ignore[arg-type]
    if not number > 0.0:
        raise SolverError(f"{field} must be > 0 (got {value!r})", field)
    return number


_MAX_ITER = ("max_iter", _positive_int)
_TOL = ("tol", _positive_real)
_CONSTR = ("constr_viol_tol", _positive_real)

#: Per GMAT optimizer type: field -> (IPOPT option, converter).
FIELD_MAPS: Mapping[str, Mapping[str, tuple[str, Callable[[str, object], object]]]] = {
    "Yukon": {"MaximumIterations": _MAX_ITER, "OptimalityTolerance": _TOL,
              "FeasibilityTolerance": _CONSTR},
    "VF13ad": {"MaximumIterations": _MAX_ITER, "Tolerance": _TOL, "FeasibilityTolerance": _CONSTR},
    "SNOPT": {"MajorIterationsLimit": _MAX_ITER, "MajorOptimalityTolerance": _TOL,
              "MajorFeasibilityTolerance": _CONSTR},
    "FminconOptimizer": {"MaximumIterations": _MAX_ITER, "TolFun": _TOL, "TolCon": _CONSTR},
    "IpoptOptimizer": {"MaximumIterations": _MAX_ITER, "Tolerance": _TOL,
                       "OptimalityTolerance": _TOL, "FeasibilityTolerance": _CONSTR},
}

#: Fields handled elsewhere (reporting by the interpreter, derivatives by derivative_method_for).
HANDLED_ELSEWHERE = frozenset({"ShowProgress", "ReportFile", "ReportStyle", "UseCentralDifferences",
                               "DerivativeMethod", "SolverMode", "ShowProgressWindow"})

#: Fields known to have no IPOPT counterpart, with the reason given in the warning.
NO_EQUIVALENT: Mapping[str, str] = {
    "FunctionTolerance": "IPOPT has no objective-change test in its main criterion",
    "MaximumFunctionEvals": "IPOPT has no limit on function evaluations; use max_iter",
    "MaxFunEvals": "IPOPT has no limit on function evaluations; use max_iter",
    "HessianUpdateMethod": "IPOPT uses its limited-memory quasi-Newton update",
    "MaximumElasticWeight": "IPOPT handles infeasibility by its restoration phase",
    "UseFeasibility": "IPOPT always enforces the constraints",
    "MaximumLineSearches": "IPOPT's line search has its own limits",
    "CheckPhysicalTolerances": "not implemented",
    "TotalIterationsLimit": "IPOPT has no minor iterations",
    "SpecsFileName": "SNOPT specs files are not read",
    "OutputFileName": "SNOPT output files are not written",
    "OverrideSpecsFileValues": "SNOPT specs files are not read",
    "TolX": "IPOPT has no step-size termination test",
    "DiffMaxChange": "finite-difference steps come from each Vary's Perturbation",
    "DiffMinChange": "finite-difference steps come from each Vary's Perturbation",
}


def ipopt_options_for(gmat_type: str, fields: Mapping[str, object]) -> tuple[dict[str, object], list[str]]:
    """IPOPT options for a GMAT optimizer resource, and warnings about fields that do not map.

    Parameters
    ----------
    gmat_type : str
        ``"Yukon"``, ``"VF13ad"``, ``"SNOPT"``, ``"FminconOptimizer"`` or ``"IpoptOptimizer"``.
    fields : mapping
        The resource's fields as set in the script (GMAT names). For ``IpoptOptimizer``, any field
        that is not a GMAT name is passed through unchanged as an IPOPT option (IPOPT validates it
        when :func:`~missionseq.solvers.optimize` runs).

    Returns
    -------
    options : dict
        IPOPT options.
    warnings : list of str
        One per field that is ignored, naming it and why.

    Raises
    ------
    SolverError
        Unknown ``gmat_type`` or an invalid value for a mapped field.
    """
    if gmat_type not in FIELD_MAPS:
        raise SolverError(f"unknown optimizer type '{gmat_type}'; expected one of "
                          f"{', '.join(FIELD_MAPS)}", gmat_type)
    mapping = FIELD_MAPS[gmat_type]
    options: dict[str, object] = {}
    warnings: list[str] = []
    for name, value in fields.items():
        if name in mapping:
            option, convert = mapping[name]
            options[option] = convert(name, value)
        elif name in HANDLED_ELSEWHERE:
            continue
        elif gmat_type == "IpoptOptimizer":
            options[name] = value
        elif name in NO_EQUIVALENT:
            warnings.append(f"{gmat_type}.{name} is ignored on IPOPT: {NO_EQUIVALENT[name]}")
        else:
            warnings.append(f"{gmat_type}.{name} is ignored on IPOPT: no equivalent option")
    return options, warnings


def derivative_method_for(gmat_type: str, fields: Mapping[str, object]) -> str:
    """The finite-difference method a GMAT optimizer resource asks for.

    ``UseCentralDifferences = true`` (Yukon, VF13ad) gives ``"CentralDifference"``; an
    ``IpoptOptimizer`` may also set ``DerivativeMethod`` directly. Default ``"ForwardDifference"``.
    """
    if gmat_type not in FIELD_MAPS:
        raise SolverError(f"unknown optimizer type '{gmat_type}'", gmat_type)
    if "DerivativeMethod" in fields:
        return str(fields["DerivativeMethod"])
    central = fields.get("UseCentralDifferences", False)
    if isinstance(central, str):
        central = central.strip().lower() == "true"
    return "CentralDifference" if central else "ForwardDifference"
