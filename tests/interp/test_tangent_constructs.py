"""The tangent (STM) pass on every construct a multiple-shooting or forward-backward planner uses.

Outside truth: central finite differences of the same body (whole passes, the same integrator at
tight accuracy), checked at two steps so that the comparison is only made where the finite
difference itself has converged; and for the two-body cases, the universal-variable Kepler map of
``test_stm_gradients`` (no integrator at all).
"""
from __future__ import annotations

import numpy as np
import pytest

from tests.interp.test_stm_gradients import kepler, run_text
from tests.solver_passes import BodyPasses as block_passes

HEAD = """Create Spacecraft A B;
A.DateFormat = UTCGregorian;
A.Epoch = '01 Jan 2025 12:00:00.000';
A.CoordinateSystem = EarthMJ2000Eq;
A.X = 7000;
A.Y = 0;
A.Z = 0;
A.VX = 0;
A.VY = 7.5;
A.VZ = 1;
B.DateFormat = UTCGregorian;
B.Epoch = '01 Jan 2025 13:00:00.000';
B.X = -2000;
B.Y = 8000;
B.Z = 500;
B.VX = -6.5;
B.VY = -1.2;
B.VZ = 0.4;
Create Propagator Prop;
Prop.Accuracy = 1e-13;
Prop.MaxStep = 300;
Create DifferentialCorrector DC;
DC.DerivativeMethod = Analytic;
Create Variable T0 Dur TS K;
Create Array Arr[3,1];
Create String Note;
Create ReportFile Log;
"""


def check_jacobian(text: str, x: np.ndarray, h: float, tmp_path, tol: float = 1e-6):
    """The tangent pass's Jacobian against central differences at steps h and h/2 (columns where
    the two differences disagree by more than ``tol`` are not a fair test and are reported)."""
    f = block_passes(text, tmp_path)
    r, J = f(x, tangent=True)
    n = len(x)

    def cfd(step):  # an array: absolute steps; a number: relative to each value (at least ``step``)
        hs = step if np.ndim(step) else step * np.maximum(np.abs(x), 1.0)
        return np.column_stack([(f(x + hj * e)[0] - f(x - hj * e)[0]) / (2 * hj) for hj, e in zip(hs, np.eye(n))])
    F1, F2 = cfd(h), cfd(h / 2)
    scale = np.max(np.abs(F2), axis=0)
    assert np.all(scale > 0), "every Vary must move a goal"
    fd_err = np.max(np.abs(F1 - F2), axis=0) / scale
    assert np.all(fd_err < tol), f"finite differences not converged: {fd_err}"
    err = np.max(np.abs(J - F2), axis=0) / scale
    assert np.all(err < tol), f"tangent vs finite differences, per column: {err}"
    return r, J


def test_two_spacecraft_copies_and_element_assignments(tmp_path):
    """Vary of two spacecraft's states, ``B = A`` (state, epoch and tangent copied), ``A.X = B.X``
    and goals reading both."""
    body = """BeginMissionSequence;
Target DC;
   Vary DC(A.VX = 0);
   Vary DC(A.VY = 7.5);
   Vary DC(B.X = -2000);
   Vary DC(B.VZ = 0.4);
   Propagate Prop(B) {B.ElapsedSecs = 1500};
   A.Z = B.Z * 0.5 + B.VX;
   B = A;
   Propagate Prop(B) {B.ElapsedSecs = 900};
   Propagate Prop(A) {A.ElapsedSecs = 1200};
   Achieve DC(A.X = 0);
   Achieve DC(A.Z = 0);
   Achieve DC(B.Y = 0);
   Achieve DC(B.VX = 0);
EndTarget;
"""
    check_jacobian(HEAD + body, np.array([0.0, 7.5, -2000.0, 0.4]), 1e-4, tmp_path)


def test_copy_matches_kepler(tmp_path):
    """Two-body only: d(B after B = A)/d(A's velocity) equals the Kepler map's own Jacobian."""
    body = """BeginMissionSequence;
Target DC;
   Vary DC(A.VX = 0);
   Vary DC(A.VY = 7.5);
   Vary DC(A.VZ = 1);
   B = A;
   Propagate Prop(B) {B.ElapsedSecs = 2000};
   Achieve DC(B.X = 0);
   Achieve DC(B.Y = 0);
   Achieve DC(B.Z = 0);
EndTarget;
"""
    f = block_passes(HEAD + body, tmp_path)
    x = np.array([0.0, 7.5, 1.0])
    _, J = f(x, tangent=True)
    r0 = np.array([7000.0, 0.0, 0.0])
    hk = 1e-6
    J_kep = np.column_stack([(kepler(r0, x + hk * e, 2000.0)[0] - kepler(r0, x - hk * e, 2000.0)[0]) / (2 * hk)
                             for e in np.eye(3)])
    assert np.max(np.abs(J - J_kep)) / np.max(np.abs(J_kep)) < 1e-8


def test_varied_stop_epochs_durations_and_backward_propagation(tmp_path):
    """``{A.ElapsedDays = Dur}``, ``{A.TDBModJulian = T0 + TS}`` and a BackProp with a varied
    duration: the stop time's derivative through the state rate at the stop."""
    body = """BeginMissionSequence;
T0 = A.TDBModJulian;
Target DC;
   Vary DC(Dur = 0.02);
   Vary DC(TS = 0.05);
   Vary DC(K = 600);
   Vary DC(B.VY = -1.2);
   Propagate Prop(A) {A.ElapsedDays = Dur};
   Achieve DC(A.X = 0);
   Propagate Prop(A) {A.TDBModJulian = T0 + TS};
   Propagate BackProp Prop(B) {B.ElapsedSecs = K};
   Achieve DC(A.VY = 0);
   Achieve DC(B.Z = 0);
   Achieve DC(B.VX = 0);
EndTarget;
"""
    # time steps of a second or more: epochs are TDB seconds past J2000 (a 1e-7 s resolution)
    check_jacobian(HEAD + body, np.array([0.02, 0.05, 600.0, -1.2]), np.array([2e-5, 2e-5, 2.0, 1e-5]), tmp_path)


FINITE = """A.DryMass = 10;
A.Tanks = {Xe};
A.Thrusters = {EP};
Create ElectricTank Xe;
Xe.FuelMass = 5;
Create ElectricThruster EP;
EP.CoordinateSystem = EarthMJ2000Eq;
EP.ThrustModel = ConstantThrustAndIsp;
EP.ConstantThrust = 0.5;
EP.Isp = 1500;
EP.DecrementMass = true;
EP.Tank = {Xe};
Create FiniteBurn Burn;
Burn.Thrusters = {EP};
Create Variable Az El Az2;
"""


def test_finite_burn_direction_assignments_while_the_burn_stays_on(tmp_path):
    """Thrust direction assigned from varied angles between Propagates of one burn, a varied burn
    end epoch and an Array element in the expressions; mass decrements."""
    body = """BeginMissionSequence;
T0 = A.TDBModJulian;
Arr(2) = 0.5;
Target DC;
   Vary DC(Az = 0.3);
   Vary DC(El = 0.1);
   Vary DC(Az2 = 1.2);
   Vary DC(TS = 0.03);
   Vary DC(Arr(3) = 0.2);
   A.EP.ThrustDirection1 = cos(El) * cos(Az);
   A.EP.ThrustDirection2 = cos(El) * sin(Az);
   A.EP.ThrustDirection3 = sin(El) + Arr(3);
   BeginFiniteBurn Burn(A);
   Propagate Prop(A) {A.ElapsedSecs = 1000};
   A.EP.ThrustDirection1 = cos(Az2);
   A.EP.ThrustDirection2 = sin(Az2) * Arr(2);
   Propagate Prop(A) {A.TDBModJulian = T0 + TS};
   EndFiniteBurn Burn(A);
   Propagate Prop(A) {A.ElapsedSecs = 2000};
   Achieve DC(A.X = 0);
   Achieve DC(A.Y = 0);
   Achieve DC(A.VZ = 0);
   Achieve DC(A.TotalMass = 0);
   Achieve DC(A.Earth.SMA = 0);
EndTarget;
"""
    text = (HEAD + FINITE).replace("Create DifferentialCorrector DC;", "Create DifferentialCorrector DC;") + body
    check_jacobian(text, np.array([0.3, 0.1, 1.2, 0.03, 0.2]), 1e-5, tmp_path)


def test_loops_branches_strings_and_reports_in_the_body(tmp_path):
    """A For loop with constant bounds over Array elements, an If whose branch holds, a String
    assignment, Report and Toggle: only the arithmetic changes the derivatives."""
    body = """BeginMissionSequence;
Arr(1) = 0.001;
Arr(2) = 0.002;
Arr(3) = -0.001;
Target DC;
   Vary DC(A.VX = 0);
   Vary DC(A.VY = 7.5);
   Vary DC(Arr(1) = 0.001);
   For K = 1:3
      A.VZ = A.VZ + Arr(K) * K;
      Propagate Prop(A) {A.ElapsedSecs = 300};
   EndFor;
   If A.RMAG > 100
      A.VX = A.VX * 1.001;
   Else
      A.VX = 0;
   EndIf;
   Note = A.UTCGregorian;
   Report Log Note A.X;
   Toggle Log Off;
   Propagate Prop(A) {A.ElapsedSecs = 600};
   Achieve DC(A.X = 0);
   Achieve DC(A.Earth.ECC = 0);
   Achieve DC(A.Z + 2 * A.VX = 0);
EndTarget;
"""
    check_jacobian(HEAD + body, np.array([0.0, 7.5, 0.001]), 1e-5, tmp_path)


def test_vary_of_an_epoch_and_of_an_element_in_another_frame(tmp_path):
    """``Vary DC(B.TDBModJulian)`` (the state stays, the epoch moves) and a Cartesian element in
    a Moon-centred frame (through the frame transform's partials) with Sun and Moon point masses."""
    head = HEAD.replace("Create Propagator Prop;", """Create ForceModel FM;
FM.CentralBody = Earth;
FM.PointMasses = {Earth, Luna, Sun};
Create CoordinateSystem MoonEq;
MoonEq.Origin = Luna;
MoonEq.Axes = MJ2000Eq;
Create Propagator Prop;
Prop.FM = FM;""")
    body = """BeginMissionSequence;
T0 = B.TDBModJulian;
Target DC;
   Vary DC(B.TDBModJulian = T0);
   Vary DC(B.MoonEq.VX = B.MoonEq.VX);
   Vary DC(A.MoonEq.X = A.MoonEq.X);
   Propagate Prop(B) {B.TDBModJulian = T0 + 0.04};
   Propagate Prop(A) {A.ElapsedSecs = 3000};
   Achieve DC(B.X = 0);
   Achieve DC(B.VY = 0);
   Achieve DC(A.Luna.RMAG = 0);
EndTarget;
"""
    text = head + body
    # the initial guesses are the current values: read them from a run of the initial guess
    res = run_text(text.replace("Target DC;", "Target DC {SolveMode = RunInitialGuess};"), tmp_path / "g")
    x0 = np.array(list(res["solvers"][0]["variables"].values()))
    check_jacobian(text, x0, np.array([2e-5, 1e-5, 1e-2]), tmp_path / "j", tol=1e-6)


def test_lunar_like_chain_solves_with_exact_derivatives_like_finite_differences(tmp_path):
    """A two-leg multiple-shooting chain (a forward leg, one node spacecraft initialised by
    propagating the guess, continuity goals): the analytic solve converges in fewer passes to the
    finite-difference solve's point, which is the Lambert solution of the whole arc."""
    from tests.interp.test_stm_gradients import lambert_velocity

    body = """BeginMissionSequence;
% the node's guess: the forward leg's initial guess, propagated
B = A;
Propagate Prop(B) {B.ElapsedSecs = 1000};
Target DC;
   Vary DC(A.VX = 0);
   Vary DC(A.VY = 7.5);
   Vary DC(A.VZ = 1.0);
   Vary DC(B.X, {Perturbation = 1e-4});
   Vary DC(B.Y, {Perturbation = 1e-4});
   Vary DC(B.Z, {Perturbation = 1e-4});
   Vary DC(B.VX, {Perturbation = 1e-7});
   Vary DC(B.VY, {Perturbation = 1e-7});
   Vary DC(B.VZ, {Perturbation = 1e-7});
   Propagate Prop(A) {A.ElapsedSecs = 1000};
   Achieve DC(A.X = B.X, {Tolerance = 1e-6});
   Achieve DC(A.Y = B.Y, {Tolerance = 1e-6});
   Achieve DC(A.Z = B.Z, {Tolerance = 1e-6});
   Achieve DC(A.VX = B.VX, {Tolerance = 1e-9});
   Achieve DC(A.VY = B.VY, {Tolerance = 1e-9});
   Achieve DC(A.VZ = B.VZ, {Tolerance = 1e-9});
   Propagate Prop(B) {B.ElapsedSecs = 1000};
   Achieve DC(B.X = -3300, {Tolerance = 1e-6});
   Achieve DC(B.Y = 6600, {Tolerance = 1e-6});
   Achieve DC(B.Z = 900, {Tolerance = 1e-6});
EndTarget;
"""
    exact = run_text(HEAD + body, tmp_path / "a")
    fd = run_text((HEAD + body).replace("DC.DerivativeMethod = Analytic;", "DC.DerivativeMethod = ForwardDifference;"),
                  tmp_path / "f")
    (a,), (b,) = exact["solvers"], fd["solvers"]
    assert a["converged"] and b["converged"] and a["derivatives"] == "stm"
    assert not any("W403" in w for w in exact["warnings"])
    assert a["function_evaluations"] < b["function_evaluations"]
    va, vb = np.array(list(a["variables"].values())), np.array(list(b["variables"].values()))
    assert np.max(np.abs(va[:3] - vb[:3])) < 1e-8  # km/s
    assert np.max(np.abs(va[3:6] - vb[3:6])) < 1e-5  # km
    v_lambert = lambert_velocity(np.array([7000.0, 0.0, 0.0]), np.array([-3300.0, 6600.0, 900.0]), 2000.0,
                                 np.array([0.0, 7.5, 1.0]))
    assert np.max(np.abs(va[:3] - v_lambert)) < 1e-8
    # the structure: each continuity goal depends on A's velocity and one element of B, the last three on B's state
    assert abs(a["jacobian_density"] - (6 * 4 + 3 * 6) / (9 * 9)) < 1e-12


@pytest.mark.parametrize("stop", ["{A.Periapsis}", "{A.Earth.RMAG = K}"])
def test_event_stops_with_varied_values(tmp_path, stop):
    """An event stop (periapsis; a radius equal to a varied Variable): the event's partials."""
    body = f"""BeginMissionSequence;
Target DC;
   Vary DC(A.VX = 0.3);
   Vary DC(A.VY = 8.5);
   Vary DC(K = 9000);
   Propagate Prop(A) {{A.Apoapsis}};
   Propagate Prop(A) {stop};
   Achieve DC(A.X = 0);
   Achieve DC(A.Y = 0);
   Achieve DC(A.VZ + K * 1e-4 = 0);
EndTarget;
"""
    check_jacobian(HEAD + body, np.array([0.3, 8.5, 9000.0]), np.array([1e-3, 1e-3, 1.0]), tmp_path, tol=2e-6)


def test_a_singular_derivative_only_matters_where_a_goal_reads_it(tmp_path):
    """``sqrt`` at zero: a Variable no goal reads keeps the point on the exact path; a goal that
    reads it makes the derivative undefined there (W404: forward differences for that step)."""
    unused = """BeginMissionSequence;
Target DC;
   Vary DC(A.VX = 0);
   Vary DC(A.VY = 7.5);
   Vary DC(A.VZ = 1);
   K = sqrt(A.X - 7000);
   Propagate Prop(A) {A.ElapsedSecs = 2000};
   Achieve DC(A.X = -3300, {Tolerance = 1e-5});
   Achieve DC(A.Y = 6600, {Tolerance = 1e-5});
   Achieve DC(A.Z = 900, {Tolerance = 1e-5});
EndTarget;
"""
    results = run_text(HEAD + unused, tmp_path / "u")
    (entry,) = results["solvers"]
    assert entry["converged"] and entry["derivatives"] == "stm" and entry["fallback_points"] == 0
    # |A.VX| as sqrt(A.VX^2), read by a goal, at the initial A.VX = 0: no derivative there
    read = unused.replace("   K = sqrt(A.X - 7000);\n", "   K = sqrt(A.VX * A.VX);\n").replace(
        "Achieve DC(A.Z = 900, {Tolerance = 1e-5});", "Achieve DC(A.Z + K = 900, {Tolerance = 1e-5});")
    results = run_text(HEAD + read, tmp_path / "r")
    (entry,) = results["solvers"]
    assert entry["converged"] and entry["derivatives"] == "stm"
    assert entry["fallback_points"] >= 1
    assert any("W404" in w and "not finite" in w for w in results["warnings"])
