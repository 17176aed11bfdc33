"""Lunar re-plans from perturbed planning-epoch states: exact (tangent/STM) against finite-difference
derivatives, in the same run.

    python benchmarks/replan.py [--draws 20] [--fd-draws N] [--seed 1] [--json]

Each draw is a planning-epoch state (deployment + 14 h, as in ``od_study.mission``) perturbed by a
sample of the study's orbit-error covariance (``Sat.OrbitErrorCovariance`` of
``missions/lunar_cubesat/od_study.mission``), seeded. For each draw a small script — the lunar
resources, the shipped planner (``planner_resources.inc`` + ``planner.inc``, arrival held as in the
study) and the perturbation as three position and three velocity assignments — runs twice in this
process: ``DC.DerivativeMethod = Analytic`` and ``= ForwardDifference``. The re-plan time is the
Target's own ``wall_s`` from ``run.json`` (one core; a warm-up re-plan of the nominal state
compiles the kernels first and is not counted).

With ``--gmat PATH`` (a GMAT checkout; nothing of GMAT is copied into the project) it also runs GMAT's
own multiple-shooting tutorial, ``application/samples/NeedVF13ad/Tut_MultipleShootingTutorial_Step1..5``
(an ``Optimize`` of 22 ``Vary``: three patch epochs, three spacecraft states, a burn), each as written
(finite differences, as GMAT) and with ``<Optimizer>.DerivativeMethod = Analytic`` added, in a fresh
process with ``--timeout`` seconds each, and adds a ``gmat_multiple_shooting`` table (status,
converged, iterations, passes, tangent passes, wall).

Printed (``--json``: one object): ``replan_median_s``, ``replan_max_s``, ``fd_median_s``,
``speedup_median`` (FD / exact on the draws run both ways), ``passes_per_newton_step`` (the exact
route's passes per correction: tangent + plain + fallback passes over iterations), ``fd_passes_per_newton_step``,
``converged`` (exact draws converged), ``fd_converged``, ``max_solution_difference`` (largest
|x_exact - x_fd| over the Vary values scaled by their perturbation, on draws both converged), and the
per-draw records.
"""
from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

LUNAR = ROOT / "missions" / "lunar_cubesat"

SCRIPT = """#Include 'resources.inc'
#Include 'planner_resources.inc'
DC.DerivativeMethod = {method};
DC.MaximumIterations = 30;
Create Variable PlanDays;
BeginMissionSequence;
T0 = Sat.TDBModJulian;
PlanDays = 14 / 24;
Propagate 'Deployment to the planning epoch' Prop(Sat) {{Sat.ElapsedDays = PlanDays}};
PreCoast = 1 - PlanDays;
FixArrival = 1;
Sat.X = Sat.X + {d[0]!r};
Sat.Y = Sat.Y + {d[1]!r};
Sat.Z = Sat.Z + {d[2]!r};
Sat.VX = Sat.VX + {d[3]!r};
Sat.VY = Sat.VY + {d[4]!r};
Sat.VZ = Sat.VZ + {d[5]!r};
#Include 'planner.inc'
"""


def study_covariance() -> np.ndarray:
    from missionseq.interp.build import collect
    from missionseq.lang.checker import check
    from missionseq.lang.parser import parse_file

    res = collect(check(parse_file(LUNAR / "od_study.mission")))
    return np.asarray(res.values["Sat"]["OrbitErrorCovariance"], dtype=float).reshape(6, 6)


def replan(work: Path, d: np.ndarray, method: str, tag: str) -> dict:
    import missionseq

    path = work / f"replan_{tag}.mission"
    path.write_text(SCRIPT.format(method=method, d=[float(v) for v in d]))
    results = missionseq.load(path).run(out=work / f"out_{tag}")
    (entry,) = results["solvers"]
    # the solver's passes (tangent passes with exact derivatives) plus any finite-difference fallback's
    passes = entry["function_evaluations"] + entry.get("fallback_passes", 0)
    corrections = max(entry["iterations"] - 1, 1)
    return {"method": method, "converged": bool(entry["converged"]), "wall_s": float(entry["wall_s"]),
            "iterations": int(entry["iterations"]), "passes": int(passes),
            "passes_per_newton_step": passes / corrections, "derivatives": entry["derivatives"],
            "x": [float(v) for v in entry["variables"].values()], "warnings": [w for w in results["warnings"] if "W40" in w]}


def gmat_tutorial(gmat: Path, timeout: float, work: Path) -> list[dict]:
    """Steps 1-5 of GMAT's multiple-shooting tutorial, as written and with Analytic derivatives."""
    import re
    import subprocess
    import time

    rows = []
    for k in range(1, 6):
        src = gmat / "application" / "samples" / "NeedVF13ad" / f"Tut_MultipleShootingTutorial_Step{k}.script"
        if not src.exists():
            rows.append({"step": k, "status": f"missing: {src}"})
            continue
        text = src.read_text()
        m = re.search(r"^Create\s+(VF13ad|Yukon|IpoptOptimizer|FminconOptimizer|SNOPT)\s+(\w+)", text, re.M)
        for method in ("as written", "Analytic"):
            body = text
            if method == "Analytic" and m:
                body = text[:m.end()] + f"\n{m.group(2)}.DerivativeMethod = Analytic;" + text[m.end():]
            path = work / f"ms_step{k}_{'a' if method == 'Analytic' else 'w'}.script"
            path.write_text(body)
            out = work / f"ms_out{k}_{method[0]}"
            t0 = time.perf_counter()
            try:
                proc = subprocess.run([sys.executable, "-m", "missionseq.cli", "run", str(path), "--out", str(out),
                                       "-q", "--overwrite"], capture_output=True, text=True, timeout=timeout,
                                      cwd=str(ROOT))
                wall = time.perf_counter() - t0
                res = json.loads((out / "run.json").read_text()) if (out / "run.json").exists() else {}
                entry = (res.get("solvers") or [{}])[0]
                err = proc.stderr.strip().splitlines()
                rows.append({"step": k, "method": method, "status": res.get("status", f"exit {proc.returncode}"),
                             "converged": entry.get("converged"), "iterations": entry.get("iterations"),
                             "passes": entry.get("function_evaluations"), "stm_passes": entry.get("stm_passes"),
                             "derivatives": entry.get("derivatives"), "solve_wall_s": entry.get("wall_s"),
                             "wall_s": wall, "error": next((e for e in err if "error[" in e), None),
                             "w403": next((w for w in res.get("warnings", []) if "W403" in w), None)})
            except subprocess.TimeoutExpired:
                rows.append({"step": k, "method": method, "status": f"timeout after {timeout:g} s"})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--draws", type=int, default=20)
    ap.add_argument("--fd-draws", type=int, default=None, help="draws also re-planned with finite "
                    "differences (default: all)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--gmat", type=Path, default=None, help="a GMAT checkout: also run its multiple-shooting "
                    "tutorial (Tut_MultipleShootingTutorial_Step1..5) both ways")
    ap.add_argument("--timeout", type=float, default=1200.0, help="seconds per tutorial run (--gmat)")
    args = ap.parse_args(argv)
    fd_draws = args.draws if args.fd_draws is None else min(args.fd_draws, args.draws)

    P = study_covariance()
    L = np.linalg.cholesky(P)
    rng = np.random.default_rng(args.seed)
    draws = [L @ rng.standard_normal(6) for _ in range(args.draws)]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for f in LUNAR.glob("*.inc"):
            shutil.copy(f, work / f.name)
        if args.draws:
            replan(work, np.zeros(6), "Analytic", "warmup")  # compiles the kernels; not counted
            replan(work, np.zeros(6), "ForwardDifference", "warmup_fd")
        records = []
        tutorial = gmat_tutorial(args.gmat, args.timeout, work) if args.gmat else None
        for i, d in enumerate(draws):
            rec = {"draw": i, "delta": [float(v) for v in d], "exact": replan(work, d, "Analytic", f"a{i}")}
            if i < fd_draws:
                rec["fd"] = replan(work, d, "ForwardDifference", f"f{i}")
            records.append(rec)
            if not args.json:
                e, f = rec["exact"], rec.get("fd")
                print(f"draw {i:2d}: exact {e['wall_s']:7.2f} s ({e['iterations']} it, {e['passes']} passes, "
                      f"{'ok' if e['converged'] else 'NOT converged'})"
                      + (f"   FD {f['wall_s']:7.2f} s ({f['iterations']} it, {f['passes']} passes, "
                         f"{'ok' if f['converged'] else 'NOT converged'})" if f else ""), flush=True)
    if not records:  # --draws 0: the tutorial table only
        summary = {"gmat_multiple_shooting": tutorial or []}
        print(json.dumps(summary, indent=1) if args.json else "\n".join(str(r) for r in summary["gmat_multiple_shooting"]))
        return 0
    exact = [r["exact"] for r in records]
    fds = [r["fd"] for r in records if "fd" in r]
    diffs = []
    for r in records:
        if "fd" in r and r["exact"]["converged"] and r["fd"]["converged"]:
            diffs.append(float(np.max(np.abs(np.subtract(r["exact"]["x"], r["fd"]["x"])))))
    speed = [r["fd"]["wall_s"] / r["exact"]["wall_s"] for r in records if "fd" in r]
    summary = {
        "draws": args.draws, "fd_draws": fd_draws, "seed": args.seed,
        "replan_median_s": statistics.median(e["wall_s"] for e in exact),
        "replan_max_s": max(e["wall_s"] for e in exact),
        "fd_median_s": statistics.median(f["wall_s"] for f in fds) if fds else None,
        "speedup_median": statistics.median(speed) if speed else None,
        "passes_per_newton_step": statistics.median(e["passes_per_newton_step"] for e in exact),
        "fd_passes_per_newton_step": statistics.median(f["passes_per_newton_step"] for f in fds) if fds else None,
        "converged": sum(e["converged"] for e in exact),
        "fd_converged": sum(f["converged"] for f in fds),
        "max_solution_difference": max(diffs) if diffs else None,
        "records": records,
    }
    if tutorial is not None:
        summary["gmat_multiple_shooting"] = tutorial
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        for k, v in summary.items():
            if k not in ("records", "gmat_multiple_shooting"):
                print(f"{k}: {v}")
        for row in summary.get("gmat_multiple_shooting", []):
            print(row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
