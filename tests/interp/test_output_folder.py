"""The output folder: stored Analyze samples are never discarded unasked, and one run at a time.

Issue 12 items 1 and 2: on main a run without ``--resume`` silently deleted ``analysis.sqlite``,
and a second process on the same folder died with ``R603 ... UNIQUE constraint failed``.
"""
from __future__ import annotations

import hashlib
import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from missionseq.io.folder import FolderInUse, StoredSamples, claim_output_folder

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = """Create Spacecraft Sat
Sat.DateFormat = UTCGregorian
Sat.Epoch = '01 Jan 2025 12:00:00.000'
Sat.X = 7000
Sat.Y = 0
Sat.Z = 0
Sat.VX = 0
Sat.VY = 7.5
Sat.VZ = 0.1
Sat.OrbitErrorCovariance = [1 0 0 0 0 0; 0 1 0 0 0 0; 0 0 1 0 0 0; 0 0 0 1e-6 0 0; 0 0 0 0 1e-6 0; 0 0 0 0 0 1e-6]
Create MonteCarlo MC
MC.Samples = 6
MC.Seed = 3
Create Variable r
BeginMissionSequence
Analyze 'blk' MC (Sat) {Outputs = {r}}
r = Sat.Earth.RMAG
EndAnalyze
"""


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "missionseq.cli", "run", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _samples(store: Path) -> int:
    con = sqlite3.connect(f"file:{store}?mode=ro", uri=True)
    try:
        return con.execute("SELECT COUNT(*) FROM samples").fetchone()[0]
    finally:
        con.close()


def test_a_run_without_resume_never_discards_stored_samples(tmp_path):
    script = tmp_path / "mc.mission"
    script.write_text(SCRIPT)
    out = tmp_path / "out"
    first = _cli(str(script), "--out", str(out), "-q")
    assert first.returncode == 0, first.stderr
    store = out / "analysis.sqlite"
    assert _samples(store) == 6
    before, record = _digest(store), (out / "run.json").read_text()

    again = _cli(str(script), "--out", str(out), "-q")
    assert again.returncode == 6
    assert "--resume" in again.stderr and "--overwrite" in again.stderr and "Traceback" not in again.stderr
    assert _digest(store) == before and (out / "run.json").read_text() == record  # nothing touched

    both = _cli(str(script), "--out", str(out), "--resume", "--overwrite", "-q")
    assert both.returncode == 1 and "contradict" in both.stderr and _digest(store) == before

    resumed = _cli(str(script), "--out", str(out), "--resume", "-q")
    assert resumed.returncode == 0, resumed.stderr
    assert _samples(store) == 6
    assert json.loads((out / "run.json").read_text())["analyses"][0]["samples"] == 6

    fresh = _cli(str(script), "--out", str(out), "--overwrite", "-q")
    assert fresh.returncode == 0, fresh.stderr
    assert _samples(store) == 6 and json.loads((out / "run.json").read_text())["status"] == "completed"


def test_the_api_refuses_too_and_a_claim_removes_the_previous_run_record(tmp_path):
    import missionseq

    (tmp_path / "analysis.sqlite").write_bytes(b"not really a store")
    (tmp_path / "run.json").write_text("{}")
    script = tmp_path / "s.mission"
    script.write_text(SCRIPT)
    with pytest.raises(StoredSamples, match="--resume"):
        missionseq.load(script).run(out=tmp_path)
    assert (tmp_path / "analysis.sqlite").read_bytes() == b"not really a store"
    with claim_output_folder(tmp_path, overwrite=True):
        assert not (tmp_path / "analysis.sqlite").exists()
        assert not (tmp_path / "run.json").exists()  # a stale record of an older run never stays


def test_a_second_process_on_a_folder_in_use_is_refused_and_writes_nothing(tmp_path):
    script = tmp_path / "mc.mission"
    script.write_text(SCRIPT)
    out = tmp_path / "busy"
    with claim_output_folder(out):
        listing = sorted(p.name for p in out.iterdir())
        second = _cli(str(script), "--out", str(out), "-q")
        assert second.returncode == 5
        assert f"in use by process {os.getpid()}" in second.stderr and "Traceback" not in second.stderr
        assert sorted(p.name for p in out.iterdir()) == listing  # nothing written
        with pytest.raises(FolderInUse):  # the same holds within one process
            claim_output_folder(out)
    ok = _cli(str(script), "--out", str(out), "-q")  # released: the folder is usable again
    assert ok.returncode == 0, ok.stderr


def test_two_concurrent_runs_one_refused_one_completes(tmp_path):
    script = tmp_path / "mc.mission"
    script.write_text(SCRIPT.replace("MC.Samples = 6", "MC.Samples = 60"))
    out = tmp_path / "race"
    cmd = [sys.executable, "-m", "missionseq.cli", "run", str(script), "--out", str(out), "-q"]
    procs = [subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    codes = sorted(c for c, _ in results)
    assert codes in ([0, 5], [0, 0]), results  # [0, 0]: the second started after the first ended
    assert all("UNIQUE constraint" not in err and "Traceback" not in err for _, err in results)
    assert _samples(out / "analysis.sqlite") == 60
