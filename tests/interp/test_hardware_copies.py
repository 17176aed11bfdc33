"""GMAT attaches copies of hardware: each spacecraft's thruster and tank are its own."""
from __future__ import annotations

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.parser import parse_text

SCRIPT = """Create Spacecraft Sat S2;
Create ElectricTank T;
T.FuelMass = 5;
Create ElectricThruster E;
E.Tank = {T};
Sat.Tanks = {T};
Sat.Thrusters = {E};
S2.Tanks = {T};
S2.Thrusters = {E};
Sat.E.ThrustDirection1 = 0.5;
Create Variable a b c
BeginMissionSequence;
a = Sat.E.ThrustDirection1
b = E.ThrustDirection1
c = S2.E.ThrustDirection1
S2.E.ThrustDirection2 = 3
S2.T.FuelMass = 1
"""


def test_each_spacecraft_has_its_own_copy(tmp_path):
    r = run_checked(check(parse_text(SCRIPT, "hw.mission")), tmp_path, quiet=True, progress=False)
    v = r["variables"]
    assert (v["a"], v["b"], v["c"]) == (0.5, 1.0, 1.0)
    assert r["spacecraft"]["Sat"]["tanks"] == {"T": 5.0}
    assert r["spacecraft"]["S2"]["tanks"] == {"T": 1.0}
    assert r["spacecraft"]["S2"]["total_mass"] == 850.0 + 1.0


def test_array_elements_set_in_the_resource_section_apply_in_order(tmp_path):
    text = ("Create Array A[2,3] B[3,1]\nA = [1 2 3; 4 5 6]\nA(2,3) = 60\nB(2) = 7\nGMAT B(3,1) = -1\n"
            "BeginMissionSequence\n")
    r = run_checked(check(parse_text(text, "arr.mission")), tmp_path, quiet=True, progress=False)
    assert r["variables"]["A"] == [[1, 2, 3], [4, 5, 60]]
    assert r["variables"]["B"] == [[0], [7], [-1]]
