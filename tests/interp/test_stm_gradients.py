"""STM (analytic) derivatives of Target/Optimize bodies (``DerivativeMethod = Analytic``).

Outside truth: a universal-variable Kepler propagator and a Lambert solution root-found with scipy
(written here), central finite differences of the same body, vis-viva (Hohmann).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq, root

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.parser import parse_text
from tests.solver_passes import BodyPasses

MU = 398600.4415  # GMAT's Earth mu
ROOT = Path(__file__).resolve().parents[2]
R0, T_FLIGHT = np.array([7000.0, 0.0, 0.0]), 2000.0
V_GUESS = np.array([0.0, 7.5, 1.0])
R_TARGET = np.array([-3300.0, 6600.0, 900.0])


# ------------------------------------------------------------------ independent Kepler / Lambert
def _stumpff(z: float) -> tuple[float, float]:
    if z > 1e-8:
        s = math.sqrt(z)
        return (1 - math.cos(s)) / z, (s - math.sin(s)) / s**3
    if z < -1e-8:
        s = math.sqrt(-z)
        return (math.cosh(s) - 1) / (-z), (math.sinh(s) - s) / s**3
    return 0.5 - z / 24, 1 / 6 - z / 120


def kepler(r0, v0, dt: float, mu: float = MU) -> tuple[np.ndarray, np.ndarray]:
    """Two-body state after ``dt`` s (universal variable, Curtis' formulation, brentq on chi)."""
    r0, v0 = np.asarray(r0, float), np.asarray(v0, float)
    rn = np.linalg.norm(r0)
    vr = r0 @ v0 / rn
    alpha = 2 / rn - v0 @ v0 / mu
    sq = math.sqrt(mu)

    def F(chi):
        C, S = _stumpff(alpha * chi**2)
        return rn * vr / sq * chi**2 * C + (1 - alpha * rn) * chi**3 * S + rn * chi - sq * dt
    hi = sq * abs(alpha) * dt + 1.0
    while F(hi) < 0:
        hi *= 2
    chi = brentq(F, 0.0, hi, xtol=1e-15, rtol=1e-15, maxiter=500)
    C, S = _stumpff(alpha * chi**2)
    f, g = 1 - chi**2 / rn * C, dt - chi**3 / sq * S
    r = f * r0 + g * v0
    r_n = np.linalg.norm(r)
    fd, gd = sq / (r_n * rn) * (alpha * chi**3 * S - chi), 1 - chi**2 / r_n * C
    return r, fd * r0 + gd * v0


def hohmann(r1: float, r2: float) -> tuple[float, float]:
    """Vis-viva ΔVs (km/s) of the Hohmann transfer between circular orbits r1 < r2 (km)."""
    a = (r1 + r2) / 2
    return (math.sqrt(MU * (2 / r1 - 1 / a)) - math.sqrt(MU / r1),
            math.sqrt(MU / r2) - math.sqrt(MU * (2 / r2 - 1 / a)))


def lambert_velocity(r0, r1, dt: float, guess) -> np.ndarray:
    """Initial velocity reaching ``r1`` from ``r0`` in ``dt`` (root of the Kepler map)."""
    sol = root(lambda v: kepler(r0, v, dt)[0] - r1, guess, method="hybr", tol=1e-14)
    assert sol.success
    return sol.x


# ------------------------------------------------------------------ scripts
HEADER = """Create Spacecraft Sat;
Sat.DateFormat = UTCGregorian;
Sat.Epoch = '01 Jan 2025 12:00:00.000';
Sat.CoordinateSystem = EarthMJ2000Eq;
Sat.X = 7000;
Sat.Y = 0;
Sat.Z = 0;
Sat.VX = 0;
Sat.VY = 7.5;
Sat.VZ = 1;
Create Propagator Prop;
Prop.Accuracy = 1e-13;
Prop.MaxStep = 600;
{fm}
Create DifferentialCorrector DC;
DC.DerivativeMethod = {method};
Create Variable Count;
BeginMissionSequence;
"""
DE421_FM = """Create ForceModel FM;
FM.CentralBody = Earth;
FM.PointMasses = {Earth, Luna, Sun};
Prop.FM = FM;"""

LAMBERT = """Target DC;
   Vary DC(Sat.VX = 0, {Perturbation = 1e-6});
   Vary DC(Sat.VY = 7.5, {Perturbation = 1e-6});
   Vary DC(Sat.VZ = 1.0, {Perturbation = 1e-6});
   %(extra)s
   Propagate Prop(Sat) {Sat.ElapsedSecs = %(T)r};
   Achieve DC(Sat.X = %(x)r, {Tolerance = 1e-5});
   Achieve DC(Sat.Y = %(y)r, {Tolerance = 1e-5});
   Achieve DC(Sat.Z = %(z)r, {Tolerance = 1e-5});
EndTarget;
"""


def lambert_script(method: str = "Analytic", fm: str = "", extra: str = "") -> str:
    x, y, z = (float(c) for c in R_TARGET)
    return HEADER.format(fm=fm, method=method) + LAMBERT % {"T": T_FLIGHT, "x": x, "y": y, "z": z,
                                                         "extra": extra}


def run_text(text: str, out: Path) -> dict:
    return run_checked(check(parse_text(text, "t.mission")), out, quiet=True, progress=False)


def block_passes(text: str, out: Path):
    """``f(x, tangent) -> (residual, J or None)``: passes of the script's first Target body, built
    from the interpreter's parts as the solver glue does (snapshot, Vary values, silent)."""
    return BodyPasses(text, out)


def central_fd(f, x, h: float) -> np.ndarray:
    return np.column_stack([(f(x + h * e)[0] - f(x - h * e)[0]) / (2 * h) for e in np.eye(len(x))])


def rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# ------------------------------------------------------------------ (a) two-body Lambert
def test_two_body_jacobian_matches_kepler_and_finite_differences(tmp_path):
    f = block_passes(lambert_script(), tmp_path)
    x = V_GUESS.copy()
    r, J = f(x, tangent=True)
    assert np.allclose(r, kepler(R0, x, T_FLIGHT)[0] - R_TARGET, atol=1e-6)
    # the Kepler map's own Jacobian (analytic propagation, no integrator noise)
    h = 1e-6
    J_kep = np.column_stack([(kepler(R0, x + h * e, T_FLIGHT)[0] - kepler(R0, x - h * e, T_FLIGHT)[0]) / (2 * h)
                             for e in np.eye(3)])
    assert rel(J, J_kep) < 1e-8
    assert rel(J, central_fd(f, x, 1e-3)) < 1e-6


def test_two_body_solve_reaches_the_lambert_solution(tmp_path):
    v_lambert = lambert_velocity(R0, R_TARGET, T_FLIGHT, V_GUESS)
    results = run_text(lambert_script(), tmp_path)
    (entry,) = results["solvers"]
    assert entry["converged"] and entry["derivatives"] == "stm" and entry["derivative_method"] == "Analytic"
    v = np.array([entry["variables"][k] for k in ("Sat.VX", "Sat.VY", "Sat.VZ")])
    assert np.max(np.abs(v - v_lambert)) < 1e-8


# ------------------------------------------------------------------ (b) DE421 point masses
@pytest.mark.parametrize("extra", ["", "Maneuver Kick(Sat);"])
def test_de421_point_masses_jacobian_matches_finite_differences(tmp_path, extra):
    text = lambert_script(fm=DE421_FM, extra=extra).replace(
        "Create DifferentialCorrector DC;",
        "Create ImpulsiveBurn Kick;\nKick.CoordinateSystem = Local;\nKick.Origin = Earth;\nKick.Axes = VNB;\n"
        "Kick.Element1 = 0.01;\nKick.Element2 = 0.002;\nCreate DifferentialCorrector DC;")
    f = block_passes(text, tmp_path)
    x = V_GUESS.copy()
    _, J = f(x, tangent=True)
    assert rel(J, central_fd(f, x, 1e-3)) < 1e-6


EVENT_BODY = """Create ImpulsiveBurn TOI;
TOI.CoordinateSystem = Local;
TOI.Origin = Earth;
TOI.Axes = VNB;
Create DifferentialCorrector DC;
DC.DerivativeMethod = {method};
BeginMissionSequence;
Target DC;
   Vary DC(TOI.Element1 = 0.5, {{Perturbation = 1e-6}});
   Vary DC(TOI.Element2 = 0.1, {{Perturbation = 1e-6}});
   Vary DC(TOI.Element3 = 0.05, {{Perturbation = 1e-6}});
   Maneuver TOI(Sat);
   Propagate Prop(Sat) {{Sat.Apoapsis}};
   Propagate Prop(Sat) {{Sat.ElapsedSecs = 20000}};
   Achieve DC(Sat.Luna.RMAG = 100000, {{Tolerance = 1e-3}});
   Achieve DC(Sat.Earth.SMA = 10000, {{Tolerance = 1e-4}});
   Achieve DC(Sat.EarthMJ2000Eq.INC = 12, {{Tolerance = 1e-6}});
EndTarget;
"""


def test_event_stop_and_moving_epoch_jacobian_matches_finite_differences(tmp_path):
    """Apoapsis stop (its epoch depends on the burn), then a fixed duration with Earth, Luna and
    Sun: exercises the stop-time and start-time partials and the Moon-relative goal's epoch term."""
    head = HEADER.split("Create DifferentialCorrector DC;")[0].format(fm=DE421_FM, method="Analytic")
    text = head + EVENT_BODY.format(method="Analytic")
    f = block_passes(text, tmp_path)
    x = np.array([0.5, 0.1, 0.05])
    _, J = f(x, tangent=True)
    assert rel(J, central_fd(f, x, 1e-4)) < 2e-6


# ------------------------------------------------------------------ (c) fewer passes than FD
def test_stm_needs_fewer_function_evaluations_than_finite_differences(tmp_path):
    runs = {m: run_text(lambert_script(m, fm=DE421_FM), tmp_path / m)["solvers"][0]
            for m in ("Analytic", "ForwardDifference")}
    a, fd = runs["Analytic"], runs["ForwardDifference"]
    assert a["converged"] and fd["converged"] and fd["derivatives"] == "finite-difference"
    assert a["function_evaluations"] < fd["function_evaluations"]
    va = np.array(list(a["variables"].values()))
    vf = np.array(list(fd["variables"].values()))
    assert np.max(np.abs(va - vf)) < 1e-7


def test_optimize_with_stm_gradients_finds_the_hohmann_transfer(tmp_path):
    text = (ROOT / "missions/examples/optimize_min_dv.mission").read_text()
    text = text.replace("NLP.DerivativeMethod = CentralDifference;", "NLP.DerivativeMethod = Analytic;")
    assert "Analytic" in text
    (entry,) = run_text(text, tmp_path)["solvers"]
    dv1, dv2 = hohmann(7000.0, 42164.0)
    assert entry["converged"] and entry["derivatives"] == "stm"
    v = entry["variables"]
    assert abs(v["TOI.Element1"] - dv1) < 1e-7 and abs(v["GOI.Element1"] - dv2) < 1e-7
    assert abs(v["TOI.Element3"]) < 1e-7


def test_target_hohmann_with_stm_derivatives(tmp_path):
    text = (ROOT / "missions/examples/target_hohmann.mission").read_text()
    text = text.replace("DC.DerivativeMethod = ForwardDifference;", "DC.DerivativeMethod = Analytic;")
    (entry,) = run_text(text, tmp_path)["solvers"]
    dv1, dv2 = hohmann(7000.0, 42164.0)
    assert entry["converged"] and entry["derivatives"] == "stm"
    assert entry["function_evaluations"] == entry["iterations"]  # one (STM) pass per nominal pass
    assert abs(entry["variables"]["TOI.Element1"] - dv1) < 1e-6
    assert abs(entry["variables"]["GOI.Element1"] - dv2) < 1e-6


# ------------------------------------------------------------------ (d) branches and fallback
def test_an_if_whose_branch_holds_is_differentiated(tmp_path):
    """An If (and a For with constant bounds) in the body: the taken branch is differentiated, so
    the block stays on the STM path and reaches the Lambert solution."""
    extra = ("If Sat.VX > 1e6\n      Count = Count + 1;\n   EndIf;\n"
             "   For Count = 1:3\n      Report DCReport Count;\n   EndFor;")
    text = lambert_script(extra=extra).replace("Create Variable Count;",
                                               "Create Variable Count;\nCreate ReportFile DCReport;")
    results = run_text(text, tmp_path)
    (entry,) = results["solvers"]
    assert entry["converged"] and entry["derivatives"] == "stm"
    assert not any("W403" in w or "W404" in w for w in results["warnings"])
    v = np.array([entry["variables"][k] for k in ("Sat.VX", "Sat.VY", "Sat.VZ")])
    assert np.max(np.abs(v - lambert_velocity(R0, R_TARGET, T_FLIGHT, V_GUESS))) < 1e-8


def test_a_branch_on_the_verge_of_switching_falls_back_for_that_step(tmp_path):
    """``If Sat.VX > 0`` with Sat.VX starting at 0: the derivative does not exist there (W404),
    that step uses finite differences, and the solve still reaches the Lambert solution."""
    extra = "If Sat.VX > 0\n      Count = Count + 1;\n   EndIf;"
    results = run_text(lambert_script(extra=extra), tmp_path)
    (entry,) = results["solvers"]
    assert entry["converged"] and entry["derivatives"] == "stm"
    assert entry["fallback_points"] >= 1 and entry["fallback_passes"] >= 3
    assert any("warning[W404]" in w and "switching" in w for w in results["warnings"])
    v = np.array([entry["variables"][k] for k in ("Sat.VX", "Sat.VY", "Sat.VZ")])
    assert np.max(np.abs(v - lambert_velocity(R0, R_TARGET, T_FLIGHT, V_GUESS))) < 1e-8


def test_non_differentiable_body_falls_back_with_a_warning(tmp_path):
    """A Target nested in the body is outside the tangent rules: W403 names it and its line."""
    extra = "Target Inner;\n      Vary Inner(Count = 0);\n      Achieve Inner(Count = 2);\n   EndTarget;"
    text = lambert_script(extra=extra).replace("Create Variable Count;",
                                               "Create Variable Count;\nCreate DifferentialCorrector Inner;")
    results = run_text(text, tmp_path)
    entry = results["solvers"][-1]
    assert entry["converged"] and entry["derivatives"] == "finite-difference"
    assert entry["derivative_method"] == "ForwardDifference"
    assert any("warning[W403]" in w and "SolverBlock" in w and "t.mission:24:4" in w for w in results["warnings"])
    v = np.array([entry["variables"][k] for k in ("Sat.VX", "Sat.VY", "Sat.VZ")])
    assert np.max(np.abs(v - lambert_velocity(R0, R_TARGET, T_FLIGHT, V_GUESS))) < 1e-7


def test_default_stays_forward_difference(tmp_path):
    text = lambert_script().replace("DC.DerivativeMethod = Analytic;\n", "")
    (entry,) = run_text(text, tmp_path)["solvers"]
    assert entry["derivatives"] == "finite-difference" and entry["derivative_method"] == "ForwardDifference"


HARDWARE = """Sat.DryMass = 500;
Sat.Tanks = {Fuel};
Sat.Thrusters = {Engine};
Create ChemicalTank Fuel;
Fuel.FuelMass = 400;
Create ChemicalThruster Engine;
Engine.CoordinateSystem = Local;
Engine.Origin = Earth;
Engine.Axes = VNB;
Engine.ThrustDirection1 = 1;
Engine.ThrustDirection2 = 0.3;
Engine.DecrementMass = true;
Engine.Tank = {Fuel};
Engine.C1 = 200;
Engine.K1 = 300;
Create FiniteBurn Raise;
Raise.Thrusters = {Engine};
"""


def test_finite_burn_with_time_stops_jacobian_matches_finite_differences(tmp_path):
    """A VNB finite burn (thrust partials in the STM, mass flow) before the coast."""
    extra = ("BeginFiniteBurn Raise(Sat);\n   Propagate Prop(Sat) {Sat.ElapsedSecs = 400};\n"
             "   EndFiniteBurn Raise(Sat);")
    text = lambert_script(fm=DE421_FM, extra=extra).replace("Create Propagator Prop;", HARDWARE + "Create Propagator Prop;")
    f = block_passes(text, tmp_path)
    x = V_GUESS.copy()
    r_ballistic = kepler(R0, x, T_FLIGHT)[0] - R_TARGET
    r, J = f(x, tangent=True)
    assert np.max(np.abs(r - r_ballistic)) > 10.0  # the burn matters
    assert rel(J, central_fd(f, x, 1e-3)) < 2e-6


def test_varied_burn_duration_is_differentiated(tmp_path):
    """``{Sat.ElapsedSecs = BurnDuration}`` with BurnDuration varied: the stop time's derivative
    enters through the state rate (thrust on) at the stop. The derivative of the apoapsis radius
    by BurnDuration equals central differences of the whole body; both methods reach the same
    duration."""
    base = (ROOT / "missions/examples/finite_burn_apogee.mission").read_text()
    text = base.replace("DC.MaximumIterations = 20;", "DC.MaximumIterations = 20;\nDC.DerivativeMethod = Analytic;")
    f = block_passes(text, tmp_path / "j")
    x = np.array([200.0])
    _, J = f(x, tangent=True)
    assert rel(J, central_fd(f, x, 1e-2)) < 1e-6
    results = run_text(text, tmp_path / "a")
    (entry,) = results["solvers"]
    assert entry["converged"] and entry["derivatives"] == "stm"
    assert not any("W403" in w for w in results["warnings"])
    (fd,) = run_text(base, tmp_path / "f")["solvers"]
    assert fd["converged"] and entry["function_evaluations"] < fd["function_evaluations"]
    assert abs(entry["variables"]["BurnDuration"] - fd["variables"]["BurnDuration"]) < 1e-3