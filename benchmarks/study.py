"""Wall time, black-box calls and peak memory of a whole covariance study run from the CLI.

    python benchmarks/study.py [MISSION] [--workers 1 2] [--json]

Runs ``missionseq run MISSION --workers N`` in a fresh process for each N (default 1 and 2) and
reports per run: wall time (start-up and compilation from the on-disk cache included), the
methods' calls and wall times from ``run.json`` (``analyses``), and the peak resident memory
summed over the process tree (polled every 50 ms with psutil). The 1-worker run is the baseline
of the speed-up. Default mission: ``missions/examples/covariance_hohmann_retarget.mission``
(UT, linear covariance and a 500-sample Monte Carlo around a two-burn Target).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "missions" / "examples" / "covariance_hohmann_retarget.mission"


def tree_rss(p: psutil.Process) -> int:
    total = 0
    for q in [p, *p.children(recursive=True)]:
        try:
            total += q.memory_info().rss
        except psutil.Error:
            pass
    return total


def run_once(mission: Path, workers: int) -> dict:
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "missionseq.cli", "run", str(mission), "--out", out, "-q",
               "--workers", str(workers)]
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        ps = psutil.Process(proc.pid)
        peak = 0
        while proc.poll() is None:
            try:
                peak = max(peak, tree_rss(ps))
            except psutil.Error:
                pass
            time.sleep(0.05)
        wall = time.perf_counter() - t0
        err = proc.stderr.read() if proc.stderr else ""
        if proc.returncode != 0:
            raise SystemExit(f"missionseq run failed ({proc.returncode}):\n{err}")
        res = json.loads((Path(out) / "run.json").read_text())
    methods = [{"label": a["label"], "method": a["method"], "calls": a["calls"], "failed": a["failed"],
                "wall_s": a["wall_s"]} for a in res.get("analyses", [])]
    return {"workers": workers, "wall_s": wall, "peak_rss_mb": peak / 2**20, "methods": methods}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mission", nargs="?", default=str(DEFAULT))
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    mission = Path(args.mission)
    run_once(mission, 1)  # warm the numba cache so every timed run starts alike
    runs = [run_once(mission, w) for w in args.workers]
    base = runs[0]["wall_s"]
    for r in runs:
        r["speedup_vs_first"] = base / r["wall_s"]
    if args.json:
        print(json.dumps({"mission": mission.name, "runs": runs}))
        return
    print(f"{mission.name}")
    for r in runs:
        print(f"  --workers {r['workers']}: wall {r['wall_s']:.2f} s (x{r['speedup_vs_first']:.2f}), "
              f"peak RSS {r['peak_rss_mb']:.0f} MB")
        for m in r["methods"]:
            print(f"      {m['method']:20s} {m['calls']:6d} calls  {m['failed']:3d} failed  {m['wall_s']:7.2f} s  ({m['label']})")


if __name__ == "__main__":
    main()
