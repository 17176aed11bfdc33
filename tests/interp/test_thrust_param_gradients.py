"""Analytic (STM + thrust-parameter sensitivity) derivatives of Target bodies that vary finite-burn
parameters: ``Sat.Engine.ThrustScaleFactor`` and ``Sat.Engine.ThrustDirection1..3``, directly or
through assignments, and bodies whose mass tangent matters (a mass-decrementing Maneuver or an
event stop before a finite burn).

Truth: central finite differences of the same body (passes of the interpreter), and a Target
whose goals were produced by known parameter values, which the solve must recover. The tight
comparisons use fixed 20 s steps (FM.ErrorControl = None): the finite differences then see one
smooth map, whose derivative the variational equations integrate; with adaptive steps the
differences carry the step-selection noise (~1 mm here), so that case is checked with a 5-point
stencil at a larger step.
"""
from __future__ import annotations

import numpy as np
import pytest
from test_stm_gradients import DE421_FM, HARDWARE, HEADER, block_passes, central_fd, rel, run_text

EXTRA = """Create ImpulsiveBurn Kick;
Kick.Axes = VNB;
Kick.DecrementMass = true;
Kick.Tank = {Fuel};
Kick.Isp = 280;
Create Variable alpha;
"""
TARGET = """Target DC;
%(body)s
   Achieve DC(Sat.X = %(x)r, {Tolerance = 1e-6});
   Achieve DC(Sat.Y = %(y)r, {Tolerance = 1e-6});
   Achieve DC(Sat.Z = %(z)r, {Tolerance = 1e-6});
EndTarget;
"""

BURN = """   BeginFiniteBurn Raise(Sat);
   Propagate Prop(Sat) {Sat.ElapsedSecs = 400};
   EndFiniteBurn Raise(Sat);
   Propagate Prop(Sat) {Sat.ElapsedSecs = 1600};"""

DIRECT = """   Vary DC(Sat.Engine.ThrustScaleFactor = 1.0, {Perturbation = 1e-6});
   Vary DC(Sat.Engine.ThrustDirection2 = 0.3, {Perturbation = 1e-6});
   Vary DC(Sat.Engine.ThrustDirection3 = 0.0, {Perturbation = 1e-6});
""" + BURN


def script(body: str, goal=(0.0, 0.0, 0.0), method: str = "Analytic", axes: str = "VNB", cs: str = "Local",
           fixed: bool = False) -> str:
    x, y, z = (float(c) for c in goal)
    hardware = HARDWARE.replace("Engine.Axes = VNB;", f"Engine.Axes = {axes};").replace(
        "Engine.CoordinateSystem = Local;", f"Engine.CoordinateSystem = {cs};")
    text = (HEADER.format(fm=DE421_FM, method=method).replace("Create Propagator Prop;",
                                                              hardware + EXTRA + "Create Propagator Prop;")
            + TARGET % {"body": body, "x": x, "y": y, "z": z})
    if fixed:
        text = text.replace("Prop.FM = FM;", "Prop.FM = FM;\nProp.MinStep = 20;\nProp.MaxStep = 20;\n"
                                              "FM.ErrorControl = None;")
    return text


def fd5(f, x, h: float) -> np.ndarray:
    """Five-point central differences (error O(h^4))."""
    return np.column_stack([(-f(x + 2 * h * e)[0] + 8 * f(x + h * e)[0] - 8 * f(x - h * e)[0] + f(x - 2 * h * e)[0])
                            / (12 * h) for e in np.eye(len(x))])


@pytest.mark.parametrize("axes,cs", [("VNB", "Local"), ("LVLH", "Local"), ("MJ2000Eq", "Local"),
                                     ("VNB", "EarthMJ2000Ec")])
def test_thrust_parameter_jacobian_matches_finite_differences(tmp_path, axes, cs):
    f = block_passes(script(DIRECT, axes=axes, cs=cs, fixed=True), tmp_path)
    x = np.array([1.0, 0.3, 0.0])
    r, J = f(x, tangent=True)
    fd = central_fd(f, x, 1e-4)
    assert np.all(np.abs(fd).max(axis=0) > 1.0)  # every parameter moves the goal by > 1 km per unit
    assert rel(J, fd) < 2e-8, (J, fd)


def test_thrust_parameter_jacobian_with_adaptive_steps(tmp_path):
    f = block_passes(script(DIRECT), tmp_path)
    x = np.array([1.0, 0.3, 0.0])
    r, J = f(x, tangent=True)
    assert rel(J, fd5(f, x, 1e-2)) < 3e-6


def test_direction_through_assignments(tmp_path):
    """``Vary alpha``; the direction is a function of it (the usual GMAT pitch-angle pattern)."""
    body = """   Vary DC(alpha = 20, {Perturbation = 1e-6});
   Vary DC(Sat.VZ = 1.0, {Perturbation = 1e-6});
   Sat.Engine.ThrustDirection1 = cos(alpha * pi / 180);
   Sat.Engine.ThrustDirection3 = sin(alpha * pi / 180);
""" + BURN
    f = block_passes(script(body, fixed=True), tmp_path)
    x = np.array([20.0, 1.0])
    r, J = f(x, tangent=True)
    assert rel(J, central_fd(f, x, 1e-4)) < 2e-8


def test_mass_tangent_from_maneuver_and_event_stop(tmp_path):
    """A mass-decrementing Maneuver of varied size and an apoapsis stop before the finite burn:
    the mass the burn accelerates depends on the Vary values (initial-mass sensitivity)."""
    body = """   Vary DC(Kick.Element1 = 0.3, {Perturbation = 1e-6});
   Vary DC(Sat.Engine.ThrustScaleFactor = 1.0, {Perturbation = 1e-6});
   Vary DC(Sat.VY = 7.5, {Perturbation = 1e-6});
   Maneuver Kick(Sat);
   BeginFiniteBurn Raise(Sat);
   Propagate Prop(Sat) {Sat.Earth.RMAG = 7400};
   Propagate Prop(Sat) {Sat.ElapsedSecs = 300};
   EndFiniteBurn Raise(Sat);
   Propagate Prop(Sat) {Sat.ElapsedSecs = 1200};"""
    f = block_passes(script(body, fixed=True), tmp_path)
    x = np.array([0.3, 1.0, 7.5])
    r, J = f(x, tangent=True)
    # the event is located to 1e-8 s (7e-8 km): a 5-point stencil at a step where that is negligible
    assert rel(J, fd5(f, x, 1e-3)) < 3e-8


def test_target_on_thrust_parameters_converges_like_forward_difference(tmp_path):
    """Goals produced by known parameters (scale 0.8, direction (1, 0.5, -0.2)); both methods
    recover them from (1, 0.3, 0), Analytic in no more passes and without W403."""
    truth = np.array([0.8, 0.5, -0.2])
    f = block_passes(script(DIRECT), tmp_path / "truth")
    goal = f(truth)[0]  # achieved - 0
    out = {}
    for method in ("Analytic", "ForwardDifference"):
        results = run_text(script(DIRECT, goal=goal, method=method), tmp_path / method)
        (entry,) = results["solvers"]
        assert entry["converged"], entry
        assert not any("W403" in w for w in results["warnings"])
        out[method] = entry
    a, fwd = out["Analytic"], out["ForwardDifference"]
    assert a["derivatives"] == "stm" and fwd["derivatives"] == "finite-difference"
    names = ("Sat.Engine.ThrustScaleFactor", "Sat.Engine.ThrustDirection2", "Sat.Engine.ThrustDirection3")
    xa = np.array([a["variables"][k] for k in names])
    xf = np.array([fwd["variables"][k] for k in names])
    assert np.abs(xa - truth).max() < 1e-6 and np.abs(xf - truth).max() < 1e-6
    assert a["function_evaluations"] <= fwd["function_evaluations"]
    assert a["iterations"] <= fwd["iterations"]


def test_bare_thruster_field_still_falls_back(tmp_path):
    """``Engine.ThrustScaleFactor`` (the resource, not the spacecraft's copy) is not what the
    propagation uses: no analytic derivative, W403 names it."""
    body = "   Vary DC(Engine.ThrustScaleFactor = 1.0, {Perturbation = 1e-6});\n" + BURN
    results = run_text(script(body, goal=(1.0, 2.0, 3.0)).replace("Achieve DC(Sat.Y", "%Achieve DC(Sat.Y")
                       .replace("Achieve DC(Sat.Z", "%Achieve DC(Sat.Z"), tmp_path)
    assert any("W403" in w and "vary <Spacecraft>.Engine.ThrustScaleFactor" in w for w in results["warnings"])
    (entry,) = results["solvers"]
    assert entry["status"] == "singular_jacobian"  # with finite differences: the goal does not move


OPTIMIZE = """Optimize NLP {SolveMode = Solve, ExitMode = DiscardAndContinue};
   Vary NLP(Sat.Engine.ThrustDirection2 = 0.3, {Perturbation = 1e-6, Lower = -1, Upper = 1});
   Vary NLP(Sat.Engine.ThrustDirection3 = -0.2, {Perturbation = 1e-6, Lower = -1, Upper = 1});
   BeginFiniteBurn Raise(Sat);
   Propagate Prop(Sat) {Sat.ElapsedSecs = 400};
   EndFiniteBurn Raise(Sat);
   Minimize NLP(-Sat.Earth.SMA);
EndOptimize;
"""
PLAIN = """Sat.Engine.ThrustDirection2 = %r;
Sat.Engine.ThrustDirection3 = %r;
BeginFiniteBurn Raise(Sat);
Propagate Prop(Sat) {Sat.ElapsedSecs = 400};
EndFiniteBurn Raise(Sat);
sma = Sat.Earth.SMA;
"""


def optimize_script(body: str, method: str = "Analytic") -> str:
    text = HEADER.format(fm=DE421_FM, method="ForwardDifference").replace(
        "Create Propagator Prop;", HARDWARE + "Create Propagator Prop;")
    return text.replace("BeginMissionSequence;", "Create IpoptOptimizer NLP;\nNLP.DerivativeMethod = "
                        f"{method};\nNLP.Tolerance = 1e-7;\nNLP.MaximumIterations = 100;\nCreate Variable sma;\n"
                        "BeginMissionSequence;") + body


def test_optimize_thrust_pitch_for_maximum_sma(tmp_path):
    """IPOPT with analytic gradients of the thrust direction: maximum SMA after a 400 s VNB burn.
    Truth: the vertex of a parabola through plain passes (no derivatives) at +-2e-3 around the
    optimum, per component."""
    results = run_text(optimize_script(OPTIMIZE), tmp_path / "opt")
    (entry,) = results["solvers"]
    assert entry["converged"] and entry["derivatives"] == "stm", entry
    assert not any("W403" in w for w in results["warnings"])
    x = np.array([entry["variables"]["Sat.Engine.ThrustDirection2"], entry["variables"]["Sat.Engine.ThrustDirection3"]])

    def sma(d):
        return run_text(optimize_script(PLAIN % (float(d[0]), float(d[1]))), tmp_path / f"p{d[0]:+.6f}{d[1]:+.6f}")["variables"]["sma"]

    h, f0 = 2e-3, sma(x)
    for k in range(2):
        e = np.eye(2)[k] * h
        fp, fm = sma(x + e), sma(x - e)
        assert fp < f0 and fm < f0  # a maximum
        vertex = x[k] - h * (fp - fm) / (2 * (fp - 2 * f0 + fm))
        assert abs(vertex - x[k]) < 1e-6, (k, vertex, x[k])
    assert abs(x[1]) > 3e-4  # the optimum is not the tangential direction (Oberth: a little inward)
