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
