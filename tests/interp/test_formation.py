"""GMAT's Formation: ``Propagate Prop(form)`` moves every member together (checked against Kepler's
equation, tests/propagation/kepler.py); refused inside solver blocks, where derivatives follow
single spacecraft."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.diagnostics import ScriptError
from missionseq.lang.parser import parse_text

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "propagation"))
from kepler import kepler_propagate  # noqa: E402

MU = 398600.4415
HEAD = """Create Spacecraft A B C
A.X = 7000
A.Y = 0
A.Z = 0
A.VX = 0
A.VY = 7.5
A.VZ = 0.5
B.X = 0
B.Y = 8000
B.Z = 1000
B.VX = -6.9
B.VY = 0
B.VZ = 0.3
C.X = 9000
C.Y = 0
C.Z = 0
C.VX = 0
C.VY = 6.5
C.VZ = 0
Create Formation form
form.Add = {A, B}
Create Propagator P
P.Accuracy = 1e-12
"""


def test_a_formation_propagates_its_members_together(tmp_path):
    r = run_checked(check(parse_text(HEAD + "BeginMissionSequence\nPropagate P(form, C) {A.ElapsedSecs = 3000}\n",
                                     "f.mission")), tmp_path, quiet=True, progress=False)
    for name, r0, v0 in (("A", [7000, 0, 0], [0, 7.5, 0.5]), ("B", [0, 8000, 1000], [-6.9, 0, 0.3]),
                         ("C", [9000, 0, 0], [0, 6.5, 0])):
        rk, vk = kepler_propagate(np.array(r0, float), np.array(v0, float), MU, 3000.0)
        state = np.array(r["spacecraft"][name]["state"])
        assert np.allclose(state[:3], rk, atol=1e-6) and np.allclose(state[3:], vk, atol=1e-9), name
        assert r["spacecraft"][name]["epoch_tdb_seconds_past_j2000"] == pytest.approx(
            r["spacecraft"]["A"]["epoch_tdb_seconds_past_j2000"], abs=1e-9)


@pytest.mark.parametrize("mission,code", [
    ("Create DifferentialCorrector DC\nBeginMissionSequence\nTarget DC\nVary DC(A.VX = 0)\n"
     "Propagate P(form) {A.ElapsedSecs = 100}\nAchieve DC(A.X = 7000)\nEndTarget\n", "E114"),
    ("BeginMissionSequence\nPropagate P(form, A) {A.ElapsedSecs = 100}\n", "E108"),
])
def test_formations_the_engine_cannot_propagate_are_positioned_errors(mission, code):
    with pytest.raises(ScriptError) as e:
        check(parse_text(HEAD + mission, "f.mission"))
    assert e.value.diagnostics[0].code == code and e.value.diagnostics[0].span.line >= 25
