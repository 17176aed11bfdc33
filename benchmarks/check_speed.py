"""How fast `missionseq check` answers a 1,000-line script, start-up included.

Baseline in the same run: `python -c pass` (the interpreter's own start-up), so the figure shows
what missionseq adds. Usage: ``python benchmarks/check_speed.py [--json]``.
"""
from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def make_script(n_blocks: int = 100) -> str:
    lines = []
    for i in range(n_blocks):
        lines += [f"Create Spacecraft S{i}", f"S{i}.SMA = {7000 + i}", f"S{i}.ECC = 0.01", f"Create Variable v{i}"]
    lines += ["Create Propagator P", "Create ReportFile R", "BeginMissionSequence"]
    for i in range(n_blocks):
        lines += [f"v{i} = S{i}.Earth.SMA * 2 + sqrt(v{i}^2 + 1)", f"If v{i} > 3 & S{i}.RMAG < 9000",
                  f"  Report R S{i}.X S{i}.Earth.TA v{i}", "EndIf", f"Propagate P(S{i}) {{S{i}.ElapsedSecs = 60}}",
                  f"% comment {i}"]
    return "\n".join(lines) + "\n"


def timed(cmd: list[str], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "big.mission"
        path.write_text(make_script())
        n_lines = len(path.read_text().splitlines())
        subprocess.run([sys.executable, "-m", "missionseq.cli", "check", str(path)], check=True, capture_output=True)
        check_s = timed([sys.executable, "-m", "missionseq.cli", "check", str(path)], 7)
        python_s = timed([sys.executable, "-c", "pass"], 7)
    out = {"lines": n_lines, "check_s": round(check_s, 4), "python_startup_s": round(python_s, 4),
           "ratio_to_startup": round(check_s / python_s, 2)}
    if "--json" in sys.argv:
        print(json.dumps(out))
    else:
        print(f"missionseq check of {n_lines} lines: {check_s:.3f} s (python start-up alone {python_s:.3f} s)")


if __name__ == "__main__":
    main()
