"""``Analyze`` through the command line: serial, a process pool and Dask give the same bits; a run
killed with SIGKILL and resumed gives the same ``run.json`` analyses as an uninterrupted one, without
recomputing a stored sample."""
from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from missionseq.lang.diagnostics import RunError

ROOT = Path(__file__).resolve().parents[2]
from test_analyze import HOHMANN_BODY, HOHMANN_EXTRA, P_HOHMANN, _script  # noqa: E402 (this folder)

RETARGET = _script(HOHMANN_BODY + "total = TOI.Element1 + GOI.Element1\n", outputs="{TOI, GOI, total}",
                   cov=P_HOHMANN, extra=HOHMANN_EXTRA, samples=10).replace("Create Variable x1 x2 q",
                                                                           "Create Variable x1 x2 q total")
CHEAP = _script("Propagate Quick(Sat) {Sat.ElapsedDays = 0.25}\nx1 = Sat.Earth.RMAG\nx2 = Sat.Earth.VMAG\n",
                outputs="{x1, x2, Sat.Earth.SMA}", cov=P_HOHMANN, methods="UT MC", samples=500,
                extra="Create Propagator Quick\nQuick.Accuracy = 1e-12\nQuick.MaxStep = 30\n")


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "missionseq.cli", "run", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=600, **kw)


def _analyses(out: Path) -> list[dict]:
    """run.json analyses without wall times (the only values that differ between equal runs)."""
    entries = json.loads((out / "run.json").read_text())["analyses"]
    for e in entries:
        assert e.pop("wall_s") >= 0
    return entries


@pytest.fixture(scope="module")
def retarget(tmp_path_factory):
    d = tmp_path_factory.mktemp("retarget")
    script = d / "retarget.mission"
    script.write_text(RETARGET)
    serial = _cli(str(script), "--out", str(d / "serial"), "-q")
    assert serial.returncode == 0, serial.stderr
    return d, script


def test_process_pool_gives_the_same_bits_as_serial(retarget):
    d, script = retarget
    pool = _cli(str(script), "--out", str(d / "pool"), "--workers", "2", "-q")
    assert pool.returncode == 0, pool.stderr
    a, b = _analyses(d / "serial"), _analyses(d / "pool")
    assert [e["method"] for e in a] == ["UnscentedTransform", "LinearCovariance", "MonteCarlo"]
    assert all(e["failed"] == 0 for e in a)
    assert a == b  # every mean, covariance, sigma, interval and status, to the last bit


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_bits_as_serial(retarget):
    d, script = retarget
    dask = _cli(str(script), "--out", str(d / "dask"), "--dask", "local", "--workers", "2", "-q")
    assert dask.returncode == 0, dask.stderr
    assert _analyses(d / "serial") == _analyses(d / "dask")


def _rows(store: Path, run: str) -> dict[int, float]:
    if not store.exists():
        return {}
    try:
        con = sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=1.0)
        try:
            return {int(i): float(t) for i, t in
                    con.execute("SELECT idx, finished FROM samples WHERE run_id = ?", (run,))}
        finally:
            con.close()
    except sqlite3.OperationalError:  # the tables are not created yet
        return {}


def test_sigkill_then_resume_gives_the_uninterrupted_statistics(tmp_path):
    script = tmp_path / "cheap.mission"
    script.write_text(CHEAP)
    _api_run(script, tmp_path / "whole")  # uninterrupted (in this process, no plots)

    out = tmp_path / "killed"
    store = out / "analysis.sqlite"
    proc = subprocess.Popen([sys.executable, "-m", "missionseq.cli", "run", str(script), "--out", str(out), "-q"],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    try:
        while len(_rows(store, "blk/MC")) < 100:
            assert proc.poll() is None, "the run finished before it could be killed: make the body slower"
            assert time.monotonic() < deadline
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    before = _rows(store, "blk/MC")
    assert 100 <= len(before) < 500
    assert not (out / "run.json").exists()

    resumed = _cli(str(script), "--out", str(out), "--resume", "-q")
    assert resumed.returncode == 0, resumed.stderr
    after = _rows(store, "blk/MC")
    assert sorted(after) == list(range(500))
    # no stored sample was recomputed (its commit time is unchanged), none was lost
    assert all(after[i] == t for i, t in before.items())
    assert _analyses(out) == _analyses(tmp_path / "whole")


def test_resume_refuses_a_changed_script_and_extends_a_monte_carlo(tmp_path):
    script = tmp_path / "cheap.mission"
    small = CHEAP.replace("MC.Samples = 500", "MC.Samples = 20")
    script.write_text(small)
    _api_run(script, tmp_path / "o")
    stored = _rows(tmp_path / "o" / "analysis.sqlite", "blk/MC")
    # more samples, same seed: the 20 stored samples are reused, 10 more computed
    script.write_text(small.replace("MC.Samples = 20", "MC.Samples = 30"))
    results = _api_run(script, tmp_path / "o", resume=True)
    after = _rows(tmp_path / "o" / "analysis.sqlite", "blk/MC")
    assert sorted(after) == list(range(30)) and all(after[i] == t for i, t in stored.items())
    assert results["analyses"][1]["samples"] == 30
    # another orbit: the stored samples belong to a different run, resuming is refused
    script.write_text(small.replace("Sat.VZ = 0.1", "Sat.VZ = 0.2"))
    with pytest.raises(RunError) as err:
        _api_run(script, tmp_path / "o", resume=True)
    assert err.value.code == "R603" and "different configuration" in err.value.message


def _api_run(script: Path, out: Path, **opts) -> dict:
    from missionseq.api import load
    from missionseq.interp.analysis_glue import AnalysisOptions
    from missionseq.interp.run import run_checked

    return run_checked(load(script).checked, out, quiet=True, progress=False,
                       analysis=AnalysisOptions(plots=False, **opts))
