"""Memory and time of two worst cases from issue 12 ("Nothing lost, nothing silent"):

* ``propagate``: a LEO ``Propagate`` whose stopping condition is never met runs the full 10 years
  (then R307); no output subscribes to its steps, so the propagator must keep none.
  Target: peak RSS < 200 MB.
* ``check``: ``missionseq check`` of a generated ~5 MB script (the 1,000-line script of
  ``check_speed.py`` repeated with new names). Target: < 20 s and < 500 MB.

Each case runs in a fresh process; peak RSS is that process's ``ru_maxrss`` (Linux: KiB).
Usage: ``python benchmarks/resources.py [propagate|check|all] [--mb 5] [--json]``.
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

NEVER_STOPS = """Create Spacecraft Sat
Sat.DateFormat = UTCGregorian
Sat.Epoch = '01 Jan 2025 12:00:00.000'
Sat.SMA = 7000
Sat.ECC = 0.001
Sat.INC = 28.5
Create Propagator P
BeginMissionSequence
Propagate P(Sat) {Sat.Earth.SMA = 100000}
"""


def big_script(megabytes: float) -> str:
    """Blocks of resources and commands with fresh names until the text reaches ``megabytes``."""
    res, cmds, size, i = [], [], 0, 0
    target = megabytes * 1e6
    while size < target:
        block_r = [f"Create Spacecraft S{i}", f"S{i}.SMA = {7000 + i % 1000}", f"S{i}.ECC = 0.01",
                   f"Create Variable v{i}"]
        block_c = [f"v{i} = S{i}.Earth.SMA * 2 + sqrt(v{i}^2 + 1)", f"If v{i} > 3 & S{i}.RMAG < 9000",
                   f"  Report R S{i}.X S{i}.Earth.TA v{i}", "EndIf", f"Propagate P(S{i}) {{S{i}.ElapsedSecs = 60}}",
                   f"% comment {i}"]
        res += block_r
        cmds += block_c
        size += sum(len(x) + 1 for x in block_r + block_c)
        i += 1
    return "\n".join(res + ["Create Propagator P", "Create ReportFile R", "BeginMissionSequence"] + cmds) + "\n"


def measured(cmd: list[str]) -> dict:
    """Wall time and the child's peak RSS of one fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if peak <= before:  # ru_maxrss is the max over children: run each case in its own benchmark process
        raise RuntimeError("peak RSS not separable; run one case per invocation")
    return {"wall_s": round(wall, 2), "peak_rss_mb": round(peak / 1024, 1), "returncode": p.returncode,
            "stderr_tail": p.stderr.strip().splitlines()[-1:] }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("case", choices=["propagate", "check"])
    ap.add_argument("--mb", type=float, default=5.0)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        if a.case == "propagate":
            script = Path(d) / "never_stops.mission"
            script.write_text(NEVER_STOPS)
            out = measured([sys.executable, "-m", "missionseq.cli", "run", str(script), "--out", str(Path(d) / "o"),
                            "-q"])
            out["case"] = "10-year Propagate, no outputs"
        else:
            script = Path(d) / "big.mission"
            text = big_script(a.mb)
            script.write_text(text)
            out = measured([sys.executable, "-m", "missionseq.cli", "check", "-q", str(script)])
            out.update(case="check", bytes=len(text.encode()), lines=text.count("\n"))
    print(json.dumps(out) if a.json else "\n".join(f"{k}: {v}" for k, v in out.items()))


if __name__ == "__main__":
    main()
