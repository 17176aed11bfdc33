"""Force models from scripts against analytic truth: the J2 nodal regression of a LEO orbit."""
from __future__ import annotations

import math

import pytest

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.parser import parse_text

SCRIPT = """Create Spacecraft Sat;
Sat.DateFormat = UTCGregorian;
Sat.Epoch = '01 Jan 2025 12:00:00.000';
Sat.SMA = 7000;
Sat.ECC = 0.0;
Sat.INC = 45;
Sat.RAAN = 10;
Create ForceModel FM;
FM.CentralBody = Earth;
FM.PrimaryBodies = {Earth};
FM.GravityField.Earth.Degree = 2;
FM.GravityField.Earth.Order = 0;
Create Propagator P;
P.FM = FM;
P.Accuracy = 1e-12;
Create Variable raan0 raan1
BeginMissionSequence;
raan0 = Sat.EarthMJ2000Eq.RAAN
Propagate P(Sat) {Sat.ElapsedDays = 10};
raan1 = Sat.EarthMJ2000Eq.RAAN
"""

MU = 398600.4415
R_EARTH = 6378.1363
J2_JGM2 = 0.484165390e-3 * math.sqrt(5)  # -sqrt(5) * normalized C20 of JGM-2 (its published value)


def test_j2_nodal_regression_matches_the_secular_rate(tmp_path):
    r = run_checked(check(parse_text(SCRIPT, "j2.mission")), tmp_path, quiet=True, progress=False)
    v = r["variables"]
    a, inc = 7000.0, math.radians(45.0)
    n = math.sqrt(MU / a**3)
    rate = -1.5 * n * J2_JGM2 * (R_EARTH / a) ** 2 * math.cos(inc)  # rad/s, circular orbit
    expected = math.degrees(rate * 10 * 86400.0)
    got = (v["raan1"] - v["raan0"] + 180.0) % 360.0 - 180.0
    # osculating short-period terms are ~J2 (R/a)^2 ~ 0.05 deg against a ~50 deg secular drift
    assert got == pytest.approx(expected, abs=0.1)
    assert abs(expected) > 40
