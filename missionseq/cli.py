"""``missionseq check | run``: the command line.

Exit codes: 0 success, 1 script error (nothing ran), 2 run-time failure (outputs so far kept),
3 internal error (a bug: please report it with the script), 4 a solver (Target,
Optimize) ended without converging, 5 output folder in use by another run,
6 output folder holds stored Analyze samples (give --resume or --overwrite), 130 interrupted.

``check`` imports no numerics, so it answers quickly.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from missionseq import __version__


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="missionseq", description="GMAT-style mission scripts: check and run.")
    p.add_argument("--version", action="version", version=f"missionseq {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check", help="parse and check scripts without running them")
    c.add_argument("files", nargs="+", type=Path)
    c.add_argument("-q", "--quiet", action="store_true", help="print errors only, no warnings")
    c.add_argument("--include-path", action="append", type=Path, default=[], metavar="DIR",
                   help="a folder #Include may read besides the script's own folder tree (repeatable)")
    r = sub.add_parser("run", help="run a script")
    r.add_argument("file", type=Path)
    r.add_argument("--out", type=Path, default=None, help="output folder (default output/<script stem>/)")
    r.add_argument("--include-path", action="append", type=Path, default=[], metavar="DIR",
                   help="a folder #Include may read besides the script's own folder tree (repeatable)")
    r.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bar, no summary (warnings and errors are still printed)")
    r.add_argument("--workers", type=int, default=None,
                   help="worker processes for Analyze samples (a local pool; with --dask local, the cluster size). "
                        "Small analyses still run in this process, where a pool's start-up would cost more than "
                        "it saves: a UnscentedTransform or LinearCovariance of at most 13 points (2n+1, n=6) and "
                        "any method with fewer points than workers (see --parallel-small)")
    r.add_argument("--parallel-small", action="store_true",
                   help="send small analyses to the workers too (run.json's analyses entries record the executor "
                        "each method used)")
    r.add_argument("--dask", default=None, metavar="ADDRESS",
                   help="run covariance samples on a Dask scheduler at ADDRESS ('local' starts a LocalCluster)")
    r.add_argument("--resume", action="store_true",
                   help="continue an interrupted analysis from the output folder's results store")
    r.add_argument("--overwrite", action="store_true",
                   help="discard the Analyze samples stored in the output folder (without this or --resume "
                        "a run on such a folder is refused, exit code 6)")
    return p


def _check(files: list[Path], quiet: bool, include_path: list[Path] = ()) -> int:
    from missionseq.lang.checker import check
    from missionseq.lang.diagnostics import ScriptError, SourceCache
    from missionseq.lang.parser import parse_file

    status = 0
    cache = SourceCache()
    for f in files:
        try:
            checked = check(parse_file(f, include_path))
        except ScriptError as exc:
            print(exc.render(cache), file=sys.stderr)
            status = 1
            continue
        if not quiet:
            for w in checked.warnings:
                print(w.render(cache), file=sys.stderr)
        print(f"{f}: ok")
    return status


def _run(args) -> int:
    from missionseq.api import load
    from missionseq.lang.diagnostics import RunError, ScriptError, SourceCache

    cache = SourceCache()
    try:
        mission = load(args.file, include_path=args.include_path)
    except ScriptError as exc:
        print(exc.render(cache), file=sys.stderr)
        return 1
    for w in mission.warnings:  # warnings are never hidden: -q hides the progress bar and the summary
        print(w.render(cache), file=sys.stderr)
    n_check = len(mission.warnings)
    out = args.out if args.out is not None else Path("output") / args.file.stem
    analysis = _analysis_options(args)
    if analysis is None:
        return 1
    try:
        from missionseq.interp.run import run_checked

        results = run_checked(mission.checked, out, quiet=args.quiet, progress=not args.quiet,
                              extra_warnings=[w.render(cache) for w in mission.warnings], analysis=analysis)
    except ScriptError as exc:  # values that are only checkable with numerics (epochs, states)
        print(exc.render(cache), file=sys.stderr)
        return 1
    except RunError as exc:
        _run_warnings(getattr(exc, "results", None), n_check)
        print(exc.render(cache), file=sys.stderr)
        print(f"outputs so far are in {out}/", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"interrupted; outputs so far are in {out}/", file=sys.stderr)
        return 130
    _run_warnings(results, n_check)
    if not args.quiet:
        _summary(results, out)
    if results.get("unconverged"):
        went = "the mission stopped there" if results["status"] == "stopped" else \
            "the mission went on from its last iterate (IPOPT: its best)"
        counts: dict[str, int] = {}
        for name in results["unconverged"]:  # a solver in a loop is listed once, with its count
            counts[name] = counts.get(name, 0) + 1
        names = ", ".join(n if k == 1 else f"{n} ({k} times)" for n, k in counts.items())
        print(f"error: {names} did not converge; {went} (exit code 4)", file=sys.stderr)
        return 4
    return 0


def _run_warnings(results: dict | None, n_check: int) -> None:
    """Print the warnings the run added (the check warnings were printed before it started)."""
    for w in (results or {}).get("warnings", [])[n_check:]:
        print(w, file=sys.stderr)


def _analysis_options(args):
    """``--workers/--dask/--resume`` -> AnalysisOptions (None after printing a usage error)."""
    import os

    from missionseq.interp.analysis_options import AnalysisOptions

    if args.resume and args.overwrite:
        print("error: --resume and --overwrite contradict each other: give one", file=sys.stderr)
        return None
    if args.workers is not None and args.workers < 1:
        print("error: --workers must be at least 1", file=sys.stderr)
        return None
    small = args.parallel_small
    if args.dask is not None:
        workers = args.workers if args.workers is not None else max(1, min(os.cpu_count() or 1, 4))
        return AnalysisOptions("dask", workers, args.dask, args.resume, parallel_small=small, overwrite=args.overwrite)
    if args.workers is not None and args.workers > 1:
        return AnalysisOptions("process", args.workers, None, args.resume, parallel_small=small, overwrite=args.overwrite)
    return AnalysisOptions("serial", 1, None, args.resume, parallel_small=small, overwrite=args.overwrite)


def _summary(results: dict, out: Path) -> None:
    print(f"{results['script']}: {results['status']} in {results['wall_s']:.2f} s")
    for s in results["solvers"]:
        state = "converged" if s.get("converged") else s.get("status")
        print(f"  {s['kind']} {s['label']}: {state}, {s['iterations']} iterations, "
              f"{s['function_evaluations']} evaluations")
    for a in results.get("analyses", []):
        print(f"  Analyze {a['label']} {a['resource']} ({a['method']}): {a['samples']} used, {a['failed']} failed, "
              f"{a['wall_s']:.2f} s")
    for e in results.get("estimation", []):
        if e.get("command") == "RunSimulator":
            print(f"  RunSimulator {e['label']} {e['simulator']}: {e['total_measurements']} measurements")
            continue
        print(f"  {e.get('command', 'RunCovarianceAnalysis')} {e['label']} {e['estimator']}: {e['total_measurements']} "
              f"measurements, 1-σ RSS {e['rss_position_km']:.6g} km, {e['rss_velocity_km_s'] * 1e6:.6g} mm/s")
    for name, sc in results["spacecraft"].items():
        r = sc["state"]
        print(f"  {name}: {sc['epoch_utc']} UTC  r = [{r[0]:.6f}, {r[1]:.6f}, {r[2]:.6f}] km  "
              f"mass {sc['total_mass']:.6g} kg")
    print(f"  outputs in {out}/")


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from missionseq.lang.diagnostics import MissionseqError

    try:
        if args.command == "check":
            return _check(args.files, args.quiet, args.include_path)
        return _run(args)
    except MissionseqError as exc:  # an error without a better place to be reported
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - a traceback must never reach the user
        print(f"internal error: {type(exc).__name__}: {exc}\n"
              "This is a bug in missionseq; please report it with the script that caused it.", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
