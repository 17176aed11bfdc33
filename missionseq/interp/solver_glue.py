"""``Target`` and ``Optimize`` blocks on the generic solvers of :mod:`missionseq.solvers`.

Each solver pass re-runs the block body from a snapshot of the spacecraft (variables are not
restored, as in GMAT) with the varied values set by the ``Vary`` commands where they stand. During
the iterations subscribers do not write; after the solve the body runs once more with the final
values, so reports and plots show the converged pass.
"""
from __future__ import annotations

import math
import time

import numpy as np

from missionseq.interp.executor import SolverPass, StopMission
from missionseq.lang import ast as A
from missionseq.lang.diagnostics import RunError

#: GMAT's defaults for a scripted Vary without options (Vary.cpp): perturbation 1e-4 is the GUI
#: default that the user guide documents; we use the documented one.
VARY_DEFAULTS = {"Perturbation": 1e-4, "Lower": -math.inf, "Upper": math.inf, "MaxStep": math.inf,
                 "AdditiveScaleFactor": 0.0, "MultiplicativeScaleFactor": 1.0}


def _collect(body, kinds) -> list:
    """Commands of the given classes in ``body``, in order, not descending into nested solver blocks."""
    out = []
    for s in body:
        if isinstance(s, kinds):
            out.append(s)
        if isinstance(s, A.IfBlock):
            out += _collect(s.body, kinds) + _collect(s.orelse, kinds)
        elif isinstance(s, (A.WhileBlock, A.ForBlock, A.ScriptBlock)):
            out += _collect(s.body, kinds)
    return out


def _option(ex, options, name, default):
    for o in options:
        if o.name == name:
            return ex.scalar(o.value, f"{name}") if not isinstance(o.value, A.Name) else o.value.dotted
    return default


def _block_option(s: A.SolverBlock, name: str, default: str) -> str:
    for o in s.options:
        if o.name == name:
            return o.value.dotted if isinstance(o.value, A.Name) else str(getattr(o.value, "value", default))
    return default


def run_solver_block(ex, s: A.SolverBlock) -> None:
    """Execute one ``Target``/``Optimize`` block."""
    from missionseq.solvers import SolverError, VarySpec

    world = ex.world
    solve_mode = _block_option(s, "SolveMode", "Solve")
    exit_mode = _block_option(s, "ExitMode", "DiscardAndContinue")
    varies = [v for v in _collect(s.body, (A.Vary,)) if v.solver == s.solver]
    memory = ex.ctx.__dict__.setdefault("_saved_solutions", {})
    start = world.snapshot()

    # initial guesses: as the Vary commands would set them, evaluated now
    specs = []
    for v in varies:
        if exit_mode == "SaveAndContinue" and (s, v) in memory:
            x0 = memory[(s, v)]
        elif v.initial is not None:
            x0 = ex.scalar(v.initial, "Vary's initial value")
        else:
            x0 = float(ex.value(v.target))
        opts = {k: float(_option(ex, v.options, k, d)) for k, d in VARY_DEFAULTS.items()}
        specs.append(VarySpec(name=_label(v.target), x0=x0, perturbation=opts["Perturbation"], lower=opts["Lower"],
                              upper=opts["Upper"], max_step=opts["MaxStep"],
                              additive_scale=opts["AdditiveScaleFactor"],
                              multiplicative_scale=opts["MultiplicativeScaleFactor"]))
    x0 = np.array([sp.x0 for sp in specs])

    def run_pass(x: np.ndarray, silent: bool) -> SolverPass:
        world.restore(start)
        p = SolverPass(s.solver, {v: float(xi) for v, xi in zip(varies, x)})
        ex.ctx.passes.append(p)
        was = ex.ctx.silent
        ex.ctx.silent = silent or was
        try:
            ex.run(s.body)
        finally:
            ex.ctx.silent = was
            ex.ctx.passes.pop()
        return p

    t_start = time.perf_counter()
    if solve_mode == "RunInitialGuess":
        run_pass(x0, silent=False)
        ex.ctx.solver_results.append({"label": s.label or s.solver, "solver": s.solver, "kind": s.kind,
                                      "algorithm": "RunInitialGuess", "converged": None, "status": "not_solved",
                                      "iterations": 0, "function_evaluations": 1,
                                      "variables": {sp.name: float(x) for sp, x in zip(specs, x0)},
                                      "wall_s": time.perf_counter() - t_start})
        return
    try:
        if s.kind == "Target":
            result, goals = _target(ex, s, specs, run_pass)
        else:
            result, goals = _optimize(ex, s, specs, run_pass)
    except SolverError as exc:
        raise RunError("R401", f"{s.kind} {s.solver}: {exc}", s.span) from exc
    # the final pass, with outputs
    final = run_pass(np.asarray(result.x), silent=False)
    for v, xi in zip(varies, result.x):
        memory[(s, v)] = float(xi)
    entry = {
        "label": s.label or s.solver, "solver": s.solver, "kind": s.kind, "algorithm": result.algorithm,
        "converged": bool(result.success), "status": str(result.status.value if hasattr(result.status, "value")
                                                       else result.status),
        "message": result.message, "iterations": int(result.nit), "function_evaluations": int(result.nfev),
        "variables": {sp.name: float(x) for sp, x in zip(specs, result.x)},
        "goals": goals(final), "wall_s": time.perf_counter() - t_start,
        "history": [_history(rec) for rec in result.history],
    }
    ex.ctx.solver_results.append(entry)
    _solver_report(ex, s, entry)
    if not result.success:
        ex.ctx.warnings.append(f"{s.span}: warning[W401]: {s.kind} {s.solver} did not converge: {result.message}")
    if exit_mode == "Stop":
        raise StopMission()


def _history(rec) -> dict:
    d = {"iteration": int(rec.iteration), "x": [float(v) for v in rec.x]}
    for k in ("residual", "constraints", "errors"):
        val = getattr(rec, k, None)
        if val is not None:
            d[k] = [float(v) for v in np.ravel(val)]
    if getattr(rec, "objective", None) is not None:
        d["objective"] = float(rec.objective)
    return d


def _target(ex, s, specs, run_pass):
    from missionseq.solvers import solve

    dc = ex.res.values[s.solver]
    achieves = [a for a in _collect(s.body, (A.Achieve,)) if a.solver == s.solver]
    if not achieves:
        raise RunError("R402", f"Target {s.solver} has no Achieve command", s.span)

    def desired(a):
        return ex.scalar(a.value, "Achieve's value")

    def residual(x):
        p = run_pass(x, silent=True)
        missing = [a for a in achieves if a not in p.achieved]
        if missing:
            raise RunError("R403", "this Achieve was not reached in a solver pass (is it inside an If?)",
                           missing[0].span)
        return np.array([p.achieved[a] - desired(a) for a in achieves])

    tolerances = np.array([float(_option(ex, a.options, "Tolerance", 0.1)) for a in achieves])
    result = solve(residual, specs, tolerances, goal_names=[_label(a.goal) for a in achieves],
                   algorithm=str(dc["Algorithm"]), derivative_method=str(dc["DerivativeMethod"]),
                   max_iterations=int(dc["MaximumIterations"]))

    def goals(final):
        return {_label(a.goal): {"desired": desired(a), "achieved": final.achieved.get(a, float("nan")),
                                 "tolerance": float(t)} for a, t in zip(achieves, tolerances)}
    return result, goals


def _optimize(ex, s, specs, run_pass):
    from missionseq.solvers import derivative_method_for, ipopt_options_for, optimize

    otype = ex.res.type_of(s.solver)
    fields = {k: v for k, v in ex.res.values[s.solver].items() if v is not None}
    assigned = set(ex.res.spans[s.solver])
    options, warnings = ipopt_options_for(otype, {k: v for k, v in fields.items() if k in assigned})
    for w in warnings:
        ex.ctx.warnings.append(f"{s.span}: warning[W204]: {w}")
    constraints = [c for c in _collect(s.body, (A.NonlinearConstraint,)) if c.solver == s.solver]
    kinds = [c.op for c in constraints]

    def evaluate(x):
        p = run_pass(x, silent=True)
        if p.objective is None:
            raise RunError("R404", f"Optimize {s.solver}: the pass reached no Minimize command", s.span)
        return p.objective, np.array([p.constraints.get(c, np.nan) for c in constraints])

    result = optimize(evaluate, specs, kinds, np.zeros(len(constraints)),
                      constraint_names=[_label(c.lhs) for c in constraints],
                      derivative_method=derivative_method_for(otype, fields), options=options)

    def goals(final):
        out = {"objective": final.objective}
        for c in constraints:
            out[f"{_label(c.lhs)} {c.op} {_label(c.rhs)}"] = final.constraints.get(c, float("nan"))
        return out
    return result, goals


def _solver_report(ex, s, entry) -> None:
    """Per-iteration lines in the solver's ReportFile, if it names one (GMAT's solver report)."""
    name = ex.res.values[s.solver].get("ReportFile")
    if not name:
        return
    from missionseq.io.paths import safe_output_path

    path, warning = safe_output_path(ex.ctx.out_dir, str(name))
    if warning:
        ex.ctx.warnings.append(f"{ex.res.span(s.solver, 'ReportFile')}: warning[W205]: {warning}")
    lines = [f"{s.kind} {entry['label']} ({entry['algorithm']}): {entry['status']} after "
             f"{entry['iterations']} iterations, {entry['function_evaluations']} evaluations"]
    names = list(entry["variables"])
    for h in entry["history"]:
        vals = "  ".join(f"{n} = {x:.16g}" for n, x in zip(names, h["x"]))
        res = h.get("residual") or h.get("constraints") or []
        lines.append(f"  iteration {h['iteration']}: {vals}  errors = {[f'{r:.6g}' for r in res]}")
    with open(path, "a", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")
    if path.as_posix() not in ex.ctx.outputs:
        ex.ctx.outputs.append(path.as_posix())


def _label(e) -> str:
    from missionseq.interp.executor import _label as lab

    return lab(e)
