"""Issue 12 "Nothing lost, nothing silent": run-time defects found by trying the engine as a new user.

Each test failed on main before its fix (noted per test).
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.diagnostics import RunError, ScriptError
from missionseq.lang.parser import parse_text

ROOT = Path(__file__).resolve().parents[2]


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "missionseq.cli", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)


def _run(text: str, out: Path, name: str = "t.mission") -> dict:
    return run_checked(check(parse_text(text, name)), out, quiet=True, progress=False)


LEO = """Create Spacecraft Sat
Sat.DateFormat = UTCGregorian
Sat.Epoch = '01 Jan 2025 12:00:00.000'
Sat.SMA = 7000
Sat.ECC = 0.001
Sat.INC = 28.5
Create Propagator P
Create Variable a
BeginMissionSequence
"""


# ---------------------------------------------------------------- item 5: non-finite values
@pytest.mark.parametrize("stmt, what", [
    ("Sat.X = 1e308*10", "X = inf"),
    ("a = 1e308*10\nSat.VY = a - a", "VY = nan"),
    ("Sat.SMA = 1e308*10", "X = inf"),
])
def test_a_non_finite_state_is_a_run_time_error_at_its_command(tmp_path, stmt, what):
    # main: status "completed", NaN written as null in run.json, exit 0
    text = LEO + "Propagate P(Sat) {Sat.ElapsedSecs = 60}\n" + stmt + "\nPropagate P(Sat) {Sat.ElapsedSecs = 60}\n"
    with pytest.raises(RunError) as err:
        _run(text, tmp_path)
    line = len(text.splitlines()) - 1  # the statement just before the last Propagate
    assert err.value.code == "R111" and what in err.value.message
    assert err.value.span.line == line
    assert json.loads((tmp_path / "run.json").read_text())["status"] == "failed"


def test_a_number_literal_beyond_the_float_range_is_a_positioned_script_error():
    with pytest.raises(ScriptError) as err:
        check(parse_text("Create Spacecraft Sat\nSat.X = 1e309\nBeginMissionSequence\n", "big.mission"))
    (d,) = err.value.diagnostics
    assert (d.code, d.span.line, d.span.col) == ("E009", 2, 9)
