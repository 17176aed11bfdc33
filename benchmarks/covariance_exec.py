"""Throughput of the covariance executors and their per-sample overhead.

    python benchmarks/covariance_exec.py [--samples 1000] [--ms 20] [--workers 2] [--json]

* CPU-bound toy planner (``BusyPlanner``, about ``--ms`` ms of pure-Python/numpy work per sample):
  samples per second serially, on a process pool and on a Dask LocalCluster, each with
  ``--workers`` processes; the ratios to serial are the speed-ups. Executors are opened and warmed
  up (worker start, imports, ``setup()``) before timing, so the figures are steady-state
  throughput; the start-up time of each executor is reported separately.
* Overhead: the same executors on a trivially cheap black box (returns its input), with and
  without the SQLite results store; overhead per sample = (wall x workers - time inside f) / N.
* Results are checked bitwise identical across executors.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

from missionseq.covariance import ResultsStore, open_executor, run_samples
from missionseq.covariance.toys import BusyPlanner, trivial


def calibrate(ms: float) -> BusyPlanner:
    probe = BusyPlanner(iterations=2000)
    x = np.full(6, 0.1)
    t0 = time.perf_counter()
    for _ in range(5):
        probe(x)
    per_iter = (time.perf_counter() - t0) / (5 * 2000)
    return BusyPlanner(iterations=max(1, int(ms * 1e-3 / per_iter)))


def timed(f, X, ex, store=None):
    t0 = time.perf_counter()
    recs = run_samples(f, X, executor=ex, store=store)
    wall = time.perf_counter() - t0
    return wall, recs


def digest(recs) -> bytes:
    return b"".join(r.outputs.tobytes() for r in recs)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--ms", type=float, default=20.0, help="work per sample of the CPU-bound planner (ms)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--overhead-samples", type=int, default=20000)
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    args = ap.parse_args(argv)
    f = calibrate(args.ms)
    X = np.random.default_rng(1).normal(scale=0.5, size=(args.samples, 6))
    Xc = np.random.default_rng(2).normal(size=(args.overhead_samples, 6))
    out: dict = {"samples": args.samples, "workers": args.workers, "cpu_count": os.cpu_count(),
                 "planner_iterations": f.iterations}
    digests = {}
    for kind in ("serial", "process", "dask"):
        w = 1 if kind == "serial" else args.workers
        t0 = time.perf_counter()
        ex = open_executor(kind, w, "local" if kind == "dask" else None)
        run_samples(f, X[: 4 * w], executor=ex)  # warm-up: worker start, imports, setup()
        start = time.perf_counter() - t0
        wall, recs = timed(f, X, ex)
        digests[kind] = digest(recs)
        f_time = sum(r.wall_s for r in recs)
        cw, crecs = timed(trivial, Xc, ex)
        cf = sum(r.wall_s for r in crecs)
        out[kind] = {
            "startup_s": round(start, 3),
            "wall_s": round(wall, 3),
            "samples_per_s": round(args.samples / wall, 2),
            "mean_f_ms": round(1e3 * f_time / args.samples, 3),
            "overhead_ms_per_sample_cpu_bound": round(1e3 * max(wall * w - f_time, 0.0) / args.samples, 3),
            "overhead_ms_per_sample_trivial": round(1e3 * max(cw * w - cf, 0.0) / args.overhead_samples, 4),
        }
        if kind == "serial":
            with tempfile.TemporaryDirectory() as d:
                store = ResultsStore(os.path.join(d, "s.sqlite"))
                run = store.open_run("bench", "x")
                sw, srecs = timed(trivial, Xc, ex, store=run)
                out[kind]["overhead_ms_per_sample_trivial_with_store"] = round(
                    1e3 * max(sw - sum(r.wall_s for r in srecs), 0.0) / args.overhead_samples, 4)
                store.close()
        ex.close()
    for kind in ("process", "dask"):
        out[kind]["speedup_vs_serial"] = round(out["serial"]["wall_s"] / out[kind]["wall_s"], 3)
    out["bitwise_identical"] = digests["serial"] == digests["process"] == digests["dask"]
    try:
        out["loadavg_1min"] = os.getloadavg()[0]
    except OSError:
        pass
    if args.json:
        print(json.dumps(out))
    else:
        print(f"CPU-bound planner: {out['serial']['mean_f_ms']:.1f} ms/sample, {args.samples} samples, "
              f"{args.workers} workers, {os.cpu_count()} CPUs")
        print(f"{'executor':8s} {'start s':>8s} {'wall s':>8s} {'samples/s':>10s} {'speed-up':>9s} "
              f"{'ovh ms (cpu)':>13s} {'ovh ms (trivial)':>17s}")
        for kind in ("serial", "process", "dask"):
            r = out[kind]
            print(f"{kind:8s} {r['startup_s']:8.2f} {r['wall_s']:8.2f} {r['samples_per_s']:10.2f} "
                  f"{r.get('speedup_vs_serial', 1.0):9.2f} {r['overhead_ms_per_sample_cpu_bound']:13.3f} "
                  f"{r['overhead_ms_per_sample_trivial']:17.4f}")
        print(f"serial with SQLite store, trivial f: {out['serial']['overhead_ms_per_sample_trivial_with_store']:.4f} ms/sample")
        print(f"bitwise identical across executors: {out['bitwise_identical']}")
        if "loadavg_1min" in out:
            print(f"load average (1 min) at the end: {out['loadavg_1min']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
