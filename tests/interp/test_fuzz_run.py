"""Property test: randomly mutated scripts only ever end in the project's own errors.

``check`` and ``run`` may succeed or raise :class:`MissionseqError` (positioned script or run-time
errors); any other exception would be a traceback reaching the user.
"""
from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from missionseq.lang.checker import check
from missionseq.lang.diagnostics import MissionseqError
from missionseq.lang.parser import parse_text
from missionseq.interp.run import run_checked

BASE = """Create Spacecraft Sat;
Sat.DateFormat = UTCGregorian;
Sat.Epoch = '01 Jan 2025 12:00:00.000';
Sat.SMA = 7000;
Sat.ECC = 0.01;
Sat.INC = 28.5;
Sat.TA = 10;
Create Propagator P;
P.MaxStep = 600;
Create ImpulsiveBurn B;
B.Axes = VNB;
Create Variable x I;
Create Array A[2,2];
Create ReportFile R;
BeginMissionSequence;
x = Sat.Earth.SMA * 2 + A(1,2);
B.Element1 = 0.01;
Maneuver B(Sat);
For I = 1:2;
  Propagate P(Sat) {Sat.ElapsedSecs = 300};
EndFor;
If x > 1 & Sat.RMAG < 9000;
  Report R Sat.X Sat.Earth.TA x;
EndIf;
Propagate P(Sat) {Sat.Periapsis};
"""

TOKENS = ["=", "(", ")", "{", "}", "[", "]", ";", "'", "%", "...", "-", "*", "^", ".", ",", "0", "1e9", "-1",
          "Sat", "Sat.", "EndFor", "EndIf", "Target", "Vary", "Create", "BeginMissionSequence", "\n", " ",
          "Sat.Earth.ECC", "A(3,3)", "1/0", "sqrt(-1)", "Sat.ElapsedDays = 1e-9", "Stop"]


@st.composite
def mutated(draw):
    text = BASE
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(["delete", "insert", "token", "dupline", "swap"]))
        lines = text.split("\n")
        if op == "delete":
            j = draw(st.integers(i, min(len(text), i + 8)))
            text = text[:i] + text[j:]
        elif op == "insert":
            text = text[:i] + draw(st.text(min_size=1, max_size=3)) + text[i:]
        elif op == "token":
            text = text[:i] + draw(st.sampled_from(TOKENS)) + text[i:]
        elif op == "dupline" and lines:
            k = draw(st.integers(0, len(lines) - 1))
            lines.insert(k, lines[k])
            text = "\n".join(lines)
        elif op == "swap" and len(lines) > 1:
            a, b = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
            lines[a], lines[b] = lines[b], lines[a]
            text = "\n".join(lines)
    return text


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_scripts_raise_only_project_errors(tmp_path_factory, text):
    out = tmp_path_factory.mktemp("fuzz")
    try:
        checked = check(parse_text(text, "fuzz.mission"))
        run_checked(checked, out, quiet=True, progress=False)
    except MissionseqError:
        pass


def test_the_unmutated_base_runs(tmp_path):
    results = run_checked(check(parse_text(BASE, "base.mission")), tmp_path, quiet=True, progress=False)
    assert results["status"] == "completed"
    assert Path(tmp_path / "R.txt").exists()
