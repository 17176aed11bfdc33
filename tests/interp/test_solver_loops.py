"""Vary, Achieve and NonlinearConstraint inside For loops: one variable or goal per execution.

Outside truth: a closed-form optimum (x_i = i), square roots, and a two-body multiple shooting
whose nodes must land on the universal-variable Kepler map of ``test_stm_gradients`` (no
integrator). Also: IPOPT trial points that cannot be evaluated, and a later list assignment of a
spacecraft's hardware replacing the earlier one.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from missionseq.solvers import EvaluationFailed, VarySpec, optimize
from tests.interp.test_stm_gradients import kepler, run_text

ARRAYS = """Create Array X[1,4];
Create Variable i J;
Create IpoptOptimizer NLP;
NLP.DerivativeMethod = Analytic;
NLP.MaximumIterations = 50;
Create DifferentialCorrector DC;
DC.DerivativeMethod = Analytic;
BeginMissionSequence;
Optimize NLP;
   J = 0;
   For i = 1:4
      Vary NLP(X(1, i) = 0.5);
      NonlinearConstraint 'floor' NLP(X(1, i) >= i);
      J = J + X(1, i)^2;
   EndFor;
   Minimize NLP(J);
EndOptimize;
Target DC;
   For i = 1:3
      Vary DC(X(1, i) = 1);
      Achieve DC(X(1, i)^2 = i, {Tolerance = 1e-10});
   EndFor;
EndTarget;
"""


def test_one_variable_and_goal_per_loop_execution(tmp_path):
    opt, dc = run_text(ARRAYS, tmp_path)["solvers"]
    assert opt["converged"] and opt["derivatives"] == "stm"
    assert list(opt["variables"]) == ["X(1, 1)", "X(1, 2)", "X(1, 3)", "X(1, 4)"]
    np.testing.assert_allclose(list(opt["variables"].values()), [1, 2, 3, 4], atol=1e-6)
    # a goal slot in a loop is named with its Array indices evaluated
    assert [g for g in opt["goals"] if g != "objective"] == [f"X(1, {i}) >= i" for i in range(1, 5)]
    assert dc["converged"] and dc["derivatives"] == "stm"
    np.testing.assert_allclose(list(dc["variables"].values()), np.sqrt([1, 2, 3]), rtol=1e-10)


SHOOTING = """Create Spacecraft Sat Seg;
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
Prop.MaxStep = 300;
Create DifferentialCorrector DC;
DC.DerivativeMethod = Analytic;
DC.MaximumIterations = 15;
Create Array N[NN,6];
Create Variable k c T0;
BeginMissionSequence;
T0 = Sat.TDBModJulian;
N(1, 1) = Sat.X;
N(1, 2) = Sat.Y;
N(1, 3) = Sat.Z;
N(1, 4) = Sat.VX;
N(1, 5) = Sat.VY;
N(1, 6) = Sat.VZ;
% poor guesses for the other nodes: the first node's state, rotated a little each arc
For k = 2:NN
   N(k, 1) = 7000 * cos(0.9 * (k - 1));
   N(k, 2) = 7000 * sin(0.9 * (k - 1));
   N(k, 3) = 800 * (k - 1);
   N(k, 4) = -7.5 * sin(0.9 * (k - 1));
   N(k, 5) = 7.5 * cos(0.9 * (k - 1));
   N(k, 6) = 1;
EndFor;
Target DC;
   For k = 2:NN
      For c = 1:3
         Vary DC(N(k, c), {Perturbation = 1e-3, MultiplicativeScaleFactor = 1e-3});
      EndFor;
      For c = 4:6
         Vary DC(N(k, c), {Perturbation = 1e-6});
      EndFor;
   EndFor;
   For k = 1:NN - 1
      Seg.TDBModJulian = T0 + (k - 1) * DT / 86400;
      Seg.X = N(k, 1);
      Seg.Y = N(k, 2);
      Seg.Z = N(k, 3);
      Seg.VX = N(k, 4);
      Seg.VY = N(k, 5);
      Seg.VZ = N(k, 6);
      Propagate Prop(Seg) {Seg.ElapsedSecs = DT};
      Achieve DC(Seg.X = N(k + 1, 1), {Tolerance = 1e-7});
      Achieve DC(Seg.Y = N(k + 1, 2), {Tolerance = 1e-7});
      Achieve DC(Seg.Z = N(k + 1, 3), {Tolerance = 1e-7});
      Achieve DC(Seg.VX = N(k + 1, 4), {Tolerance = 1e-10});
      Achieve DC(Seg.VY = N(k + 1, 5), {Tolerance = 1e-10});
      Achieve DC(Seg.VZ = N(k + 1, 6), {Tolerance = 1e-10});
   EndFor;
EndTarget;
"""


@pytest.mark.parametrize("nodes", [3, 5])
def test_multiple_shooting_in_a_loop_lands_on_kepler(tmp_path, nodes):
    """The node count is one number in the script; the converged nodes are the Kepler map of the
    first node's state at 1000 s, 2000 s, ..."""
    dt = 1000.0
    text = SHOOTING.replace("NN", str(nodes)).replace("DT", str(dt))
    (dc,) = run_text(text, tmp_path)["solvers"]
    assert dc["converged"] and dc["derivatives"] == "stm" and dc["fallback_passes"] == 0
    assert len(dc["variables"]) == 6 * (nodes - 1) and len(dc["goals"]) == 6 * (nodes - 1)
    r0, v0 = np.array([7000.0, 0, 0]), np.array([0, 7.5, 1.0])
    for k in range(2, nodes + 1):
        r, v = kepler(r0, v0, (k - 1) * dt)
        got = np.array([dc["variables"][f"N({k}, {c})"] for c in range(1, 7)])
        np.testing.assert_allclose(got[:3], r, atol=1e-5)
        np.testing.assert_allclose(got[3:], v, atol=1e-8)


def test_a_trial_point_that_cannot_be_evaluated_shortens_the_step():
    """IPOPT's evaluation error: min (x - 3)^2 from 0 whose trajectory "fails" beyond x = 3.5; the
    first trial step (a full Newton step of the limited-memory start overshoots) is rejected and
    IPOPT still reaches x = 3."""
    failed = []

    def evaluate(x):
        if x[0] > 3.5:
            failed.append(float(x[0]))
            raise EvaluationFailed("impact")
        return (x[0] - 3.0) ** 2, np.zeros(0)

    def gradient(x):
        if x[0] > 3.5:
            raise EvaluationFailed("impact")
        return np.array([2 * (x[0] - 3.0)]), np.zeros((0, 1))

    res = optimize(evaluate, [VarySpec("x", 0.0, lower=-10, upper=10)], [], [], gradient=gradient,
                   options={"hessian_approximation": "limited-memory", "limited_memory_initialization": "constant",
                            "limited_memory_init_val": 0.1})
    assert failed, "the test needs a trial point beyond 3.5"
    assert res.success and math.isclose(res.x[0], 3.0, abs_tol=1e-6)
    assert [w for w in res.warnings if "could not be evaluated" in w] == [
        f"{len(failed)} trial point(s) could not be evaluated (first: impact); IPOPT shortened the step"]


IMPACT = """Create Spacecraft Sat;
Sat.DateFormat = UTCGregorian;
Sat.Epoch = '01 Jan 2025 12:00:00.000';
Sat.CoordinateSystem = EarthMJ2000Eq;
Sat.X = 7000;
Sat.Y = 0;
Sat.Z = 0;
Sat.VX = 0;
Sat.VY = 7.5;
Sat.VZ = 0;
Create Propagator Prop;
Create Variable V;
Create IpoptOptimizer NLP;
NLP.DerivativeMethod = Analytic;
NLP.hessian_approximation = limited-memory;
NLP.limited_memory_initialization = constant;
NLP.limited_memory_init_val = 1e-4;
BeginMissionSequence;
Optimize NLP;
   Vary NLP(V = 7.5, {Lower = 3, Upper = 12});
   Sat.VY = V;
   Propagate Prop(Sat) {Sat.ElapsedSecs = 3000};
   Minimize NLP((V - 7.45)^2);
EndOptimize;
"""


def test_an_impact_during_the_iterations_is_a_rejected_trial_point(tmp_path):
    """The first trial step jumps far below orbital speed (a tiny initial Hessian): that trajectory
    hits the Earth (R201); the run goes on, and IPOPT reaches V = 7.45 km/s, the objective's
    analytic optimum. Two-body check that it is a feasible point: from 7000 km at 7.45 km/s the
    perigee is 2a - r = 6654 km, above the 6378 km surface; below about 7.369 km/s the perigee
    (reached within 3000 s) is under the surface."""
    mu, r = 398600.4418, 7000.0
    perigee = lambda v: 2.0 / (2.0 / r - v * v / mu) - r  # noqa: E731
    assert perigee(7.45) > 6378.1363 > perigee(7.36)
    results = run_text(IMPACT, tmp_path)
    (entry,) = results["solvers"]
    assert entry["converged"], entry["message"]
    assert math.isclose(entry["variables"]["V"], 7.45, abs_tol=1e-6)
    failed = [w for w in entry["warnings"] if "could not be evaluated" in w]
    assert len(failed) == 1 and "R201" in failed[0]


@pytest.mark.parametrize("constrained", [False, True])
def test_an_impact_at_the_initial_guess_stays_an_error(tmp_path, constrained):
    """With a constraint, the Jacobian structure's tangent pass at the guess meets the impact first."""
    from missionseq.lang.diagnostics import RunError

    text = IMPACT.replace("V = 7.5,", "V = 3.2,")
    if constrained:
        text = text.replace("   Minimize", "   NonlinearConstraint NLP(Sat.RMAG >= 7000);\n   Minimize")
    with pytest.raises(RunError) as err:
        run_text(text, tmp_path)
    assert err.value.code == "R201"


def test_a_later_hardware_list_replaces_the_earlier_one(tmp_path):
    """``Sat.Thrusters = {...}`` assigned twice: the second list is the spacecraft's (GMAT), so a
    copy into a spacecraft carrying that list is accepted."""
    text = """Create Spacecraft Sat Other;
Create ElectricTank T;
Create ElectricThruster E1 E2;
E1.Tank = {T};
E2.Tank = {T};
Sat.Tanks = {T};
Sat.Thrusters = {E1};
Sat.Thrusters = {E1, E2};
Other.Tanks = {T};
Other.Thrusters = {E1, E2};
BeginMissionSequence;
Other = Sat;
"""
    assert run_text(text, tmp_path)["status"] == "completed"


def test_an_empty_bound_window_in_a_loop_stops_at_the_vary(tmp_path):
    """A burn window shorter than its minimum (Lower = Dmin, Upper = H - Dmin with Dmin > H / 2):
    R405 at that Vary, with its indices, in the first pass, before the body's Propagate runs."""
    from missionseq.lang.diagnostics import RunError

    text = IMPACT.replace("Create Variable V;", "Create Variable V k Dmin H;\nCreate Array Dur[1, 3];")
    text = text.replace("BeginMissionSequence;", "BeginMissionSequence;\nDmin = 0.6;\nH = 1;")
    text = text.replace("   Vary NLP(V = 7.5, {Lower = 3, Upper = 12});",
                        "   For k = 1:3\n      Vary NLP(Dur(1, k) = 0.5, {Lower = Dmin, Upper = H - Dmin});\n   EndFor;\n"
                        "   Vary NLP(V = 7.5, {Lower = 3, Upper = 12});")
    with pytest.raises(RunError) as err:
        run_text(text, tmp_path)
    assert err.value.code == "R405" and "Vary Dur(1, 1): Lower (0.6) must be less than Upper (0.4)" in str(err.value)
    assert "Vary NLP(Dur(1, k)" in text.splitlines()[err.value.span.line - 1]


def test_ipopt_output_file_is_written_under_the_output_folder(tmp_path):
    """``NLP.output_file`` (an IPOPT option passed through) lands in the run's output folder,
    listed among its outputs, with IPOPT's iteration table in it."""
    text = IMPACT.replace("NLP.DerivativeMethod = Analytic;",
                          "NLP.DerivativeMethod = Analytic;\nNLP.output_file = 'ipopt_log.txt';")
    results = run_text(text, tmp_path)
    log = tmp_path / "ipopt_log.txt"
    assert log.exists() and "iter    objective" in log.read_text()
    assert any(o.endswith("ipopt_log.txt") for o in results["outputs"])


BEHIND = IMPACT.replace("Create Variable V;", "Create Variable D T0;").replace(
    """Optimize NLP;
   Vary NLP(V = 7.5, {Lower = 3, Upper = 12});
   Sat.VY = V;
   Propagate Prop(Sat) {Sat.ElapsedSecs = 3000};
   Minimize NLP((V - 7.45)^2);""",
    """T0 = Sat.A1ModJulian;
Optimize NLP;
   Vary NLP(D = 0.2, {Lower = -1, Upper = 1});
   Propagate Prop(Sat) {Sat.A1ModJulian = T0 + D};
   Minimize NLP((Sat.A1ModJulian - T0 - 0.05)^2 * 100);""")


def test_a_stop_epoch_moved_behind_the_start_is_a_rejected_trial_point(tmp_path):
    """GMAT's multiple-shooting tutorial: IPOPT moves an epoch so far that a Propagate's stop lies
    behind its start (R308; GMAT only warns that it cannot be met). Here the first trial step goes
    to D < 0; IPOPT rejects it, shortens the step and reaches the objective's optimum D = 0.05 d."""
    results = run_text(BEHIND, tmp_path)
    (entry,) = results["solvers"]
    assert entry["converged"], entry["message"]
    assert math.isclose(entry["variables"]["D"], 0.05, abs_tol=1e-6)
    failed = [w for w in entry["warnings"] if "could not be evaluated" in w]
    assert len(failed) == 1 and "R308" in failed[0]


ESCAPE = IMPACT.replace(
    """   Vary NLP(V = 7.5, {Lower = 3, Upper = 12});
   Sat.VY = V;
   Propagate Prop(Sat) {Sat.ElapsedSecs = 3000};
   Minimize NLP((V - 7.45)^2);""",
    """   Vary NLP(V = 9.5, {Lower = 7.5, Upper = 30});
   Sat.VY = V;
   Propagate Prop(Sat) {Sat.Earth.Apoapsis};
   Minimize NLP((V - 10.5)^2);""")


def test_a_stop_never_met_is_a_rejected_trial_point(tmp_path):
    """The first trial step (a tiny initial Hessian) jumps towards V = 30 km/s, far above the escape
    speed at 7000 km (sqrt(2 mu / r) = 10.67 km/s): that trajectory has no apoapsis (R307 after 10
    years); IPOPT rejects it and converges to V = 10.5 km/s, an ellipse (apoapsis near 212,000 km)."""
    assert 10.5 < math.sqrt(2 * 398600.4418 / 7000.0) < 30.0
    results = run_text(ESCAPE, tmp_path)
    (entry,) = results["solvers"]
    assert entry["converged"], entry["message"]
    assert math.isclose(entry["variables"]["V"], 10.5, abs_tol=1e-6)
    failed = [w for w in entry["warnings"] if "could not be evaluated" in w]
    assert len(failed) == 1 and "R307" in failed[0]
