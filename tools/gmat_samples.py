"""Check (and optionally run) every sample script of a GMAT checkout; write ``docs/gmat_compatibility.md``.

Usage::

    python tools/gmat_samples.py PATH_TO_GMAT                 # check only (fast)
    python tools/gmat_samples.py PATH_TO_GMAT --run           # check, then run what checks clean
    python tools/gmat_samples.py PATH_TO_GMAT --run --timeout 180 --out docs/gmat_compatibility.md

``PATH_TO_GMAT`` is a GMAT source checkout or installation (the folder holding
``application/samples``, or ``samples`` directly, or the samples folder itself). Every ``*.script``
under it, sub-folders included, is checked in this process with :func:`missionseq.lang.checker.check`;
``--run`` runs each script that checks clean in a child process (``missionseq run -q``, output in a
temporary folder, working folder the script's) and kills it after ``--timeout`` seconds; when the
checkout has ``application/data``, the runs get ``MISSIONSEQ_GMAT_DATA`` pointing there, so gravity
potential files are read from GMAT's own copies; ``application/userfunctions/gmat`` becomes
``MISSIONSEQ_GMAT_FUNCTION_PATH`` (where GMAT functions are looked up) for checks and runs. The
samples folder is the include path of every check and run (``--include-path``), so a sample may
``#Include`` a file of a sibling folder (``'../SupportFiles/...'``), as GMAT's samples do.

The table is written between the markers ``<!-- BEGIN GENERATED: samples -->`` and
``<!-- END GENERATED: samples -->`` of the output file (created if missing), so hand-written text
around it is kept. ``--json FILE`` also writes the raw results (every error code of every script),
which is what the blocker summary is computed from.
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

BEGIN = "<!-- BEGIN GENERATED: samples -->"
END = "<!-- END GENERATED: samples -->"
_RUN_ERR = re.compile(r"error\[(R\d+|E\d+)\]: (.*)")


def samples_dir(path: Path) -> Path:
    for cand in (path / "application" / "samples", path / "samples", path):
        if cand.is_dir() and any(cand.rglob("*.script")):
            return cand
    raise SystemExit(f"error: no *.script files under {path} (expected PATH/application/samples)")


def check_one(path: Path, include: Path | None = None) -> dict:
    from missionseq.lang.checker import check
    from missionseq.lang.diagnostics import ScriptError
    from missionseq.lang.parser import parse_file

    t0 = time.perf_counter()
    try:
        checked = check(parse_file(path, [include] if include is not None else ()))
    except ScriptError as exc:
        errs = [{"code": d.code, "message": d.message, "line": d.span.line} for d in exc.diagnostics]
        return {"check": "error", "errors": errs, "warnings": len(exc.warnings),
                "check_s": time.perf_counter() - t0}
    except Exception as exc:  # noqa: BLE001 - a crash is a result to report, not a reason to stop
        return {"check": "crash", "errors": [{"code": "crash", "message": f"{type(exc).__name__}: {exc}",
                                              "line": 0}], "warnings": 0, "check_s": time.perf_counter() - t0}
    return {"check": "ok", "errors": [], "warnings": len(checked.warnings),
            "warning_codes": sorted({w.code for w in checked.warnings}), "check_s": time.perf_counter() - t0}


def run_one(path: Path, timeout: float, gmat_data: Path | None = None, include: Path | None = None) -> dict:
    with tempfile.TemporaryDirectory(prefix="gmat_sample_") as out:
        cmd = [sys.executable, "-c", "import sys; from missionseq.cli import main; sys.exit(main())",
               "run", str(path), "--out", out, "-q"]
        if include is not None:
            cmd += ["--include-path", str(include)]
        env = dict(os.environ)
        env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
        if gmat_data is not None and "MISSIONSEQ_GMAT_DATA" not in env:
            env["MISSIONSEQ_GMAT_DATA"] = str(gmat_data)  # GMAT's gravity files, found by name
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, cwd=str(path.parent), env=env, capture_output=True, text=True,
                                  timeout=timeout)
        except subprocess.TimeoutExpired:
            return {"run": "timeout", "run_s": time.perf_counter() - t0, "run_error": f"over {timeout:g} s"}
        dt = time.perf_counter() - t0
    status = {0: "completed", 1: "script error", 2: "failed", 3: "internal error"}.get(proc.returncode,
                                                                                     f"exit {proc.returncode}")
    err = ""
    if proc.returncode != 0:
        lines = proc.stderr.strip().splitlines()
        m = next((_RUN_ERR.search(ln) for ln in lines if _RUN_ERR.search(ln)), None)
        if m:
            err = f"{m.group(1)}: {m.group(2)}"
        elif lines:
            err = next((ln for ln in lines if ln.startswith(("internal error", "error"))), lines[-1])
    return {"run": status, "run_s": dt, "run_error": err}


def _cell(text: str, width: int = 110) -> str:
    text = str(text).replace("|", "\\|").replace("\n", " ")
    return text if len(text) <= width else text[: width - 1] + "…"


def render(results: dict[str, dict], ran: bool, timeout: float, source: str) -> str:
    n = len(results)
    ok = sum(r["check"] == "ok" for r in results.values())
    lines = [BEGIN, "", f"Source: `{source}` ({n} scripts). Generated by `python tools/gmat_samples.py"
             f"{' --run --timeout %g' % timeout if ran else ''}`.", ""]
    lines.append(f"- check clean: **{ok} / {n} ({100 * ok / n:.0f} %)**")
    if ran:
        runs = collections.Counter(r.get("run", "not run") for r in results.values() if r["check"] == "ok")
        done = runs.get("completed", 0)
        lines.append(f"- run to completion: **{done} / {n} ({100 * done / n:.0f} %)**; of the {ok} that check: "
                     + ", ".join(f"{v} {k}" for k, v in sorted(runs.items())))
    codes = collections.Counter()
    for r in results.values():
        for c in {e["code"] for e in r["errors"]}:
            codes[c] += 1
    if codes:
        lines.append("- scripts with at least one error of each code: "
                     + ", ".join(f"{c} ×{k}" for c, k in codes.most_common()))
    lines += ["", "| sample | check | first error | run | time (s) |", "|---|---|---|---|---|"]
    for name, r in sorted(results.items()):
        first = ""
        if r["errors"]:
            e = r["errors"][0]
            first = f"{e['code']} (line {e['line']}): {e['message']}"
        run = r.get("run", "")
        if r.get("run_error"):
            run = f"{run}: {r['run_error']}"
        t = f"{r['run_s']:.1f}" if "run_s" in r else ""
        lines.append(f"| `{name}` | {r['check']} | {_cell(first)} | {_cell(run, 90)} | {t} |")
    lines += ["", END]
    return "\n".join(lines)


def write_doc(out: Path, table: str) -> None:
    if out.exists():
        text = out.read_text(encoding="utf-8")
        if BEGIN in text and END in text:
            head, rest = text.split(BEGIN, 1)
            tail = rest.split(END, 1)[1]
            out.write_text(head + table + tail, encoding="utf-8")
            return
        out.write_text(text.rstrip() + "\n\n" + table + "\n", encoding="utf-8")
        return
    out.write_text("# GMAT compatibility: GMAT's sample scripts\n\n" + table + "\n", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("gmat", type=Path, help="GMAT checkout (holding application/samples)")
    p.add_argument("--run", action="store_true", help="also run every script that checks clean")
    p.add_argument("--timeout", type=float, default=180.0, help="seconds per run (default 180)")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "gmat_compatibility.md")
    p.add_argument("--json", type=Path, default=None, help="also write the raw results here")
    p.add_argument("--only", default=None, help="only scripts whose relative path contains this text")
    args = p.parse_args(argv)
    base = samples_dir(args.gmat)
    files = sorted(base.rglob("*.script"))
    gmat_data = base.parent / "data" if (base.parent / "data").is_dir() else None
    functions = base.parent / "userfunctions" / "gmat"
    if functions.is_dir() and "MISSIONSEQ_GMAT_FUNCTION_PATH" not in os.environ:
        os.environ["MISSIONSEQ_GMAT_FUNCTION_PATH"] = str(functions)  # GMAT's GMAT_FUNCTION_PATH
    if args.only:
        files = [f for f in files if args.only in f.relative_to(base).as_posix()]
    results: dict[str, dict] = {}
    for f in files:
        name = f.relative_to(base).as_posix()
        r = check_one(f, base)
        if args.run and r["check"] == "ok":
            r.update(run_one(f, args.timeout, gmat_data, base))
            print(f"{name}: {r['check']}, {r['run']} ({r['run_s']:.1f} s) {r.get('run_error', '')}", flush=True)
        results[name] = r
    ok = sum(r["check"] == "ok" for r in results.values())
    print(f"check clean: {ok}/{len(results)} ({100 * ok / max(len(results), 1):.0f} %)")
    if args.run:
        done = sum(r.get("run") == "completed" for r in results.values())
        print(f"run to completion: {done}/{len(results)} ({100 * done / max(len(results), 1):.0f} %)")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1), encoding="utf-8")
    if not args.only:
        write_doc(args.out, render(results, args.run, args.timeout, base.as_posix()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
