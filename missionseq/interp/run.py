"""Run a checked script end to end and gather the results ``run.json`` holds."""
from __future__ import annotations

import contextlib
import gc
import time
from pathlib import Path

import numpy as np

from missionseq.interp.build import body_constants, collect, initial_world
from missionseq.interp.executor import Executor, RunContext, StopMission
from missionseq.interp.frames_adapter import EARTH_FRAME, FrameService
from missionseq.interp.outputs import OutputManager
from missionseq.lang.checker import CheckedScript
from missionseq.lang.diagnostics import MissionseqError, RunError


def _single_threaded_blas():
    """One BLAS thread while the mission runs (see missionseq/__init__.py for why); a no-op
    without threadpoolctl or when the user set OPENBLAS_NUM_THREADS themselves."""
    import os

    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - a dependency
        return contextlib.nullcontext()
    if os.environ.get("OPENBLAS_NUM_THREADS", "1") != "1":
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


@contextlib.contextmanager
def frozen_heap():
    """The objects alive when a run starts (modules, compiled kernels, the parsed script, the
    ephemeris tables) moved out of the cyclic garbage collector's reach while the mission runs
    (``gc.freeze``): its full collections then scan only what the run creates. Without it a full
    collection, every few re-plans, cost about 0.19 s against 0.13 s for a whole lunar re-plan
    (docs/performance.md). Undone at the end, so a long-lived process (tests, a notebook) does not
    keep them forever."""
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def _default_ephemeris():
    from missionseq.ephem import DE421Ephemeris

    return DE421Ephemeris()


def run_checked(checked: CheckedScript, out_dir: Path, *, quiet: bool = False, progress: bool = True,
                ephemeris_factory=_default_ephemeris, extra_warnings: list[str] | None = None,
                analysis=None) -> dict:
    """Execute ``checked``, writing every output under ``out_dir``; return the results dictionary.

    ``analysis`` (:class:`~missionseq.interp.analysis_glue.AnalysisOptions`) says how ``Analyze``
    blocks run their samples (serial, process pool, Dask; resume); default serial, fresh store.

    A run-time failure still writes what was produced and ``run.json`` (status ``"failed"``), then
    re-raises the :class:`RunError` with the results attached as ``exc.results``; an interrupt
    (Ctrl-C) writes ``run.json`` with status ``"interrupted"`` and re-raises.

    The output folder is locked for the run (:func:`missionseq.io.folder.claim_output_folder`): a
    second run on it raises :class:`~missionseq.io.folder.FolderInUse`; a folder holding stored
    ``Analyze`` samples needs ``analysis.resume`` or ``analysis.overwrite``
    (:class:`~missionseq.io.folder.StoredSamples` otherwise).
    """
    from missionseq.io.folder import claim_output_folder

    out_dir = Path(out_dir)
    claim = claim_output_folder(out_dir, resume=bool(analysis and analysis.resume),
                                overwrite=bool(analysis and analysis.overwrite))
    try:
        return _run_claimed(checked, out_dir, quiet, progress, ephemeris_factory, extra_warnings, analysis)
    finally:
        claim.release()


def _run_claimed(checked, out_dir, quiet, progress, ephemeris_factory, extra_warnings, analysis) -> dict:
    from missionseq.io.runjson import write_run_json

    ctx = RunContext(out_dir=out_dir, quiet=quiet, progress=progress)
    ctx.warnings.extend(extra_warnings or [])
    ctx.analysis = analysis
    res = collect(checked)
    frames = FrameService(res, body_constants(res), ephemeris_factory)
    world = initial_world(res, frames)
    outputs = OutputManager(res, out_dir, ctx, frames)
    outputs.renamed = world.report_filenames
    ex = Executor(res, world, frames, ctx, outputs)
    status, error, interrupted = "completed", None, False
    t0 = time.perf_counter()
    try:
        with _single_threaded_blas(), frozen_heap():
            ex.run(checked.script.mission)
    except StopMission:
        status = "stopped"
    except RunError as exc:
        status, error = "failed", exc
    except KeyboardInterrupt:
        status, interrupted = "interrupted", True
    finally:
        from missionseq.interp.analysis_options import close_analysis

        close_analysis(ctx)
        try:
            outputs.close()
        except (OSError, ValueError) as exc:  # an output that cannot be written is a run-time error
            if error is None:
                status, error = "failed", RunError("R501", f"writing outputs failed: {exc}")
    trade = None
    if ctx.estimation_results:
        from missionseq.interp.od_trade import od_strategies

        try:
            trade = od_strategies(ctx)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError, OSError) as exc:  # never lose the run
            ctx.warnings.append(f"warning[W608]: the OD strategy table or plot failed: {exc}")
    results = _results(checked, ex, ctx, status, error, time.perf_counter() - t0)
    if trade is not None:
        results["od"] = {"strategies": trade}
    path = out_dir / "run.json"
    results["outputs"].append(path.as_posix())
    write_run_json(path, results)
    if interrupted:
        raise KeyboardInterrupt
    if error is not None:
        error.results = results
        raise error
    return results


def _results(checked, ex, ctx, status, error, wall) -> dict:
    from missionseq.io.runjson import spacecraft_record
    from missionseq.time import from_tdb

    world = ex.world
    variables: dict[str, object] = {n: float(v) for n, v in world.variables.items()}
    variables.update({n: np.asarray(a).tolist() for n, a in world.arrays.items()})
    variables.update({n: s for n, s in world.strings.items()})
    spacecraft = {}
    for name, sc in world.spacecraft.items():
        rv = ex.frames.from_internal(sc.rv, sc.epoch, EARTH_FRAME)
        spacecraft[name] = spacecraft_record(
            epoch_utc=_utc_or_none(sc.epoch), epoch_tdb_mjd=from_tdb(sc.epoch, "TDBModJulian"), epoch_tdb_s=sc.epoch,
            frame=EARTH_FRAME, state=rv, total_mass_kg=sc.total_mass, dry_mass_kg=sc.dry_mass,
            tanks_kg={k: t.fuel_mass for k, t in sc.tanks.items()})
    out = {
        "script": checked.script.path, "status": status, "variables": variables, "spacecraft": spacecraft,
        "solvers": ctx.solver_results, "analyses": ctx.analysis_results, "outputs": list(ctx.outputs),
        "warnings": list(ctx.warnings), "wall_s": wall, "estimation": ctx.estimation_results,
        # solver executions that ended without converging (the CLI exits with code 4 if any)
        "unconverged": [f"{e['kind']} {e['label']}" for e in ctx.solver_results if e.get("converged") is False],
    }
    if error is not None:
        out["error"] = {"code": error.code, "message": error.message,
                        "where": str(error.span) if error.span else None}
    return out


def _utc_or_none(t: float) -> str | None:
    """UTC ISO text, or None for an epoch UTC cannot name (before 1961, the leap-second table's start)."""
    from missionseq.time import TimeError, utc_iso

    try:
        return utc_iso(t)
    except TimeError:
        return None


__all__ = ["run_checked", "MissionseqError"]
