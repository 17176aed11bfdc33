"""B-plane parameters (BdotT, BdotR, BVectorMag, BVectorAngle) against GMAT's own unit-test values
and against a hyperbola constructed from its asymptote and B vector."""
from __future__ import annotations

import numpy as np
import pytest

from missionseq.frames.elements import orbit_parameter
from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.parser import parse_text

MU_EARTH = 398600.4415
# GMAT R2026a src/UnitTests/TestParam/TestBplaneParam.cpp: a hyperbolic EarthMJ2000Eq state and
# GMAT's B·T, B·R in EarthMJ2000Eq and in EarthMJ2000Ec
GMAT_STATE = np.array([233410.6846140172000, 83651.0868276347170, -168884.42195943173,
                       -0.4038280708568842, 2.0665425988121107, 0.4654706868112324])
GMAT_EQ = (365738.686341826, 276107.260600374)
GMAT_EC = (381942.623061352, 253218.95413318)


def test_gmat_unit_test_values_mj2000eq():
    assert orbit_parameter("BdotT", GMAT_STATE, MU_EARTH) == pytest.approx(GMAT_EQ[0], abs=1e-6)
    assert orbit_parameter("BdotR", GMAT_STATE, MU_EARTH) == pytest.approx(GMAT_EQ[1], abs=1e-6)
    assert orbit_parameter("BVectorMag", GMAT_STATE, MU_EARTH) == pytest.approx(np.hypot(*GMAT_EQ), abs=1e-6)
    assert orbit_parameter("BVectorAngle", GMAT_STATE, MU_EARTH) == pytest.approx(
        np.degrees(np.arctan2(GMAT_EQ[1], GMAT_EQ[0])), abs=1e-12)


def _hyperbola(s_hat, b_vec, v_inf, mu):
    """Periapsis state of the hyperbola with incoming asymptote direction s_hat, B vector b_vec
    (perpendicular to s_hat) and hyperbolic excess speed v_inf."""
    b = np.linalg.norm(b_vec)
    b_hat = b_vec / b
    e = np.sqrt(1.0 + (b * v_inf**2 / mu) ** 2)
    rp = mu / v_inf**2 * (e - 1.0)
    root = np.sqrt(1.0 - 1.0 / e**2)
    e_hat = s_hat / e + root * b_hat          # periapsis direction
    n_hat = root * s_hat - b_hat / e          # direction of motion at periapsis
    return np.r_[rp * e_hat, np.sqrt(mu * (1.0 + e) / rp) * n_hat]


@pytest.mark.parametrize("seed", range(5))
def test_constructed_hyperbola(seed):
    rng = np.random.default_rng(seed)
    s_hat = rng.normal(size=3)
    s_hat /= np.linalg.norm(s_hat)
    t_hat = np.array([s_hat[1], -s_hat[0], 0.0]) / np.hypot(s_hat[0], s_hat[1])
    r_hat = np.cross(s_hat, t_hat)
    bt, br = rng.uniform(-3e4, 3e4, 2)
    v_inf = rng.uniform(0.5, 4.0)
    state = _hyperbola(s_hat, bt * t_hat + br * r_hat, v_inf, MU_EARTH)
    assert orbit_parameter("BdotT", state, MU_EARTH) == pytest.approx(bt, rel=1e-11, abs=1e-8)
    assert orbit_parameter("BdotR", state, MU_EARTH) == pytest.approx(br, rel=1e-11, abs=1e-8)
    # physics check of the construction: the energy is v_inf^2 / 2 and |h| = |B| v_inf
    r, v = state[:3], state[3:]
    assert 0.5 * v @ v - MU_EARTH / np.linalg.norm(r) == pytest.approx(0.5 * v_inf**2, rel=1e-12)
    assert np.linalg.norm(np.cross(r, v)) == pytest.approx(np.hypot(bt, br) * v_inf, rel=1e-12)


def test_elliptic_orbit_has_no_bplane():
    state = np.array([7000.0, 0.0, 0.0, 0.0, 7.5, 1.0])
    assert np.isnan(orbit_parameter("BdotT", state, MU_EARTH))


SCRIPT = f"""Create Spacecraft Sat;
Sat.DateFormat = TAIModJulian;
Sat.Epoch = 21545;
Sat.CoordinateSystem = EarthMJ2000Eq;
Sat.X = {float(GMAT_STATE[0])!r};
Sat.Y = {float(GMAT_STATE[1])!r};
Sat.Z = {float(GMAT_STATE[2])!r};
Sat.VX = {float(GMAT_STATE[3])!r};
Sat.VY = {float(GMAT_STATE[4])!r};
Sat.VZ = {float(GMAT_STATE[5])!r};
Create Variable bteq breq btec brec
BeginMissionSequence;
bteq = Sat.EarthMJ2000Eq.BdotT
breq = Sat.EarthMJ2000Eq.BdotR
btec = Sat.EarthMJ2000Ec.BdotT
brec = Sat.EarthMJ2000Ec.BdotR
"""


def test_script_parameters_match_gmat_in_both_frames(tmp_path):
    r = run_checked(check(parse_text(SCRIPT, "bplane.mission")), tmp_path, quiet=True, progress=False)
    v = r["variables"]
    assert (v["bteq"], v["breq"]) == pytest.approx(GMAT_EQ, abs=1e-6)
    # GMAT's MJ2000Ec axes: obliquity 23.439291111 deg (the same definition here)
    assert (v["btec"], v["brec"]) == pytest.approx(GMAT_EC, abs=1e-5)


def test_target_on_the_bplane(tmp_path):
    text = SCRIPT.replace("BeginMissionSequence;", """Create ImpulsiveBurn TCM;
TCM.CoordinateSystem = EarthMJ2000Eq;
Create DifferentialCorrector DC;
BeginMissionSequence;
Target DC;
   Vary DC(TCM.Element2 = 0, {Perturbation = 1e-5});
   Vary DC(TCM.Element3 = 0, {Perturbation = 1e-5});
   Maneuver TCM(Sat);
   Achieve DC(Sat.EarthMJ2000Eq.BdotT = 350000, {Tolerance = 1e-3});
   Achieve DC(Sat.EarthMJ2000Eq.BdotR = 300000, {Tolerance = 1e-3});
EndTarget;""")
    r = run_checked(check(parse_text(text, "bpt.mission")), tmp_path, quiet=True, progress=False)
    entry = r["solvers"][0]
    assert entry["converged"] is True
    state = np.array(r["spacecraft"]["Sat"]["state"], dtype=float)
    assert orbit_parameter("BdotT", state, MU_EARTH) == pytest.approx(350000, abs=1e-3)
    assert orbit_parameter("BdotR", state, MU_EARTH) == pytest.approx(300000, abs=1e-3)
    # only the velocity changed, by the varied components
    assert np.allclose(state[:3], GMAT_STATE[:3], atol=1e-9)
    dv = state[3:] - GMAT_STATE[3:]
    assert dv[0] == pytest.approx(0.0, abs=1e-12)
    assert (dv[1], dv[2]) == pytest.approx((entry["variables"]["TCM.Element2"], entry["variables"]["TCM.Element3"]),
                                           abs=1e-12)
