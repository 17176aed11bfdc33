"""Target and Optimize blocks in scripts, checked against analytic and independent solutions.

* Hohmann transfer by ``Target`` and by ``Optimize`` against vis-viva;
* a finite-burn duration found by ``Target`` against scipy's ``solve_ivp`` of the same dynamics,
  root-found here;
* a closed-form ``Optimize`` (nearest point of a disc);
* non-convergence under each ExitMode, SaveAndContinue in a loop, singular Jacobians, bad bounds.

GMAT's Earth mu (398600.4415 km^3/s^2, ``GmatDefaults.hpp``) is the engine's default and is used
for the analytic values.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import missionseq
from missionseq.lang.diagnostics import RunError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "missions" / "examples"
FIXTURES = Path(__file__).parent / "fixtures"

MU_EARTH = 398600.4415  # km^3/s^2, GMAT's default Earth mu
R1, R2 = 7000.0, 42164.0


def hohmann(r1: float, r2: float, mu: float = MU_EARTH) -> tuple[float, float]:
    """Vis-viva ΔVs (km/s) of a Hohmann transfer between circular orbits of radii r1 < r2."""
    a = (r1 + r2) / 2
    dv1 = math.sqrt(mu * (2 / r1 - 1 / a)) - math.sqrt(mu / r1)
    dv2 = math.sqrt(mu / r2) - math.sqrt(mu * (2 / r2 - 1 / a))
    return dv1, dv2


def run_script(path: Path, out: Path, replace: dict[str, str] | None = None) -> dict:
    """Run ``path`` (with text replacements, if any) and return the run.json dictionary."""
    if replace:
        text = path.read_text()
        for old, new in replace.items():
            assert old in text
            text = text.replace(old, new)
        path = out / path.name
        out.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return missionseq.load(path).run(out=out / "out")


def only_solver(results: dict) -> dict:
    (entry,) = results["solvers"]
    return entry


def report_rows(path: Path) -> list[list[str]]:
    lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    return [ln.split() for ln in lines[1:]]


# --------------------------------------------------------------------------- Hohmann by Target
def test_target_finds_the_hohmann_burns(tmp_path):
    results = run_script(EXAMPLES / "target_hohmann.mission", tmp_path)
    entry = only_solver(results)
    dv1, dv2 = hohmann(R1, R2)
    assert results["status"] == "completed"
    assert entry["kind"] == "Target" and entry["converged"] is True and entry["status"] == "converged"
    # Achieve tolerances: RMAG 1e-4 km with dRa/dDV1 ~ 6e4 s -> ~2e-9 km/s; ECC 1e-9 with
    # dECC/dDV2 ~ 2/v ~ 0.65 s/km -> ~2e-9 km/s. 1e-8 km/s leaves room for the integration error.
    assert abs(entry["variables"]["TOI.Element1"] - dv1) < 1e-8
    assert abs(entry["variables"]["GOI.Element1"] - dv2) < 1e-8
    assert results["variables"]["DV1"] == entry["variables"]["TOI.Element1"]
    goals = entry["goals"]
    assert abs(goals["Sat.Earth.RMAG"]["achieved"] - R2) <= goals["Sat.Earth.RMAG"]["tolerance"] == 1e-4
    assert goals["Sat.Earth.ECC"]["achieved"] <= 1e-9
    # history: one record per nominal pass, starting at the initial guesses, ending at the answer
    hist = entry["history"]
    assert len(hist) == entry["iterations"] >= 3
    assert hist[0]["x"] == [1.0, 1.0]
    assert hist[-1]["x"] == [entry["variables"]["TOI.Element1"], entry["variables"]["GOI.Element1"]]
    assert all(abs(r) <= t for r, t in zip(hist[-1]["residual"], (1e-4, 1e-9)))
    # only the converged pass reaches the subscribers; a day later the orbit is still GEO-circular
    rows = report_rows(tmp_path / "out" / "target_hohmann.txt")
    assert len(rows) == 2
    for row in rows:
        # columns: the Gregorian date (4 fields), DV1, DV2, SMA, ECC, RMAG
        assert float(row[4]) == pytest.approx(entry["variables"]["TOI.Element1"], rel=1e-15)
        assert abs(float(row[6]) - R2) < 1e-3 and abs(float(row[8]) - R2) < 1e-3 and float(row[7]) < 1e-8
    # the solver's report file: a header and one line per nominal pass
    dc_lines = (tmp_path / "out" / "target_hohmann_dc.txt").read_text().splitlines()
    assert len(dc_lines) == 1 + entry["iterations"] and "converged" in dc_lines[0]


# --------------------------------------------------------------------------- finite burn by Target
F_N, ISP_S, G_THRUSTER = 2000.0, 300.0, 9.81  # the example's engine; GMAT's thruster g is 9.81 m/s^2
M0, FUEL0 = 900.0, 400.0


def _apoapsis_after_burn(duration: float) -> float:
    """Apoapsis radius (km) after a tangential constant-thrust burn from the 7,000 km circle.

    Independent of the engine: scipy's DOP853 on two-body + thrust along velocity + mass flow.
    """
    from scipy.integrate import solve_ivp

    mdot = F_N / (G_THRUSTER * ISP_S)

    def rhs(_t, y):
        r, v, m = y[:2], y[2:4], y[4]
        acc = -MU_EARTH * r / np.linalg.norm(r) ** 3 + (F_N / m / 1000.0) * v / np.linalg.norm(v)
        return [v[0], v[1], acc[0], acc[1], -mdot]

    y0 = [R1, 0.0, 0.0, math.sqrt(MU_EARTH / R1), M0]
    sol = solve_ivp(rhs, (0.0, duration), y0, method="DOP853", rtol=1e-13, atol=1e-12)
    r, v = sol.y[:2, -1], sol.y[2:4, -1]
    rn, vn = np.linalg.norm(r), np.linalg.norm(v)
    a = 1.0 / (2.0 / rn - vn**2 / MU_EARTH)
    h = r[0] * v[1] - r[1] * v[0]
    e = math.sqrt(max(0.0, 1.0 - h * h / (MU_EARTH * a)))
    return a * (1.0 + e)


def test_target_finds_the_finite_burn_duration(tmp_path):
    from scipy.optimize import brentq

    results = run_script(EXAMPLES / "finite_burn_apogee.mission", tmp_path)
    entry = only_solver(results)
    assert entry["converged"] is True
    found = entry["variables"]["BurnDuration"]
    reference = brentq(lambda t: _apoapsis_after_burn(t) - 10000.0, 100.0, 500.0, xtol=1e-10, rtol=1e-14)
    # goal tolerance 1e-6 km over dRa/dT ~ 20 km/s -> 5e-8 s; the rest is integration error
    assert abs(found - reference) < 1e-5
    used = F_N / (G_THRUSTER * ISP_S) * found
    sc = results["spacecraft"]["Sat"]
    # the burn ends where the ElapsedSecs stopping condition is located (GMAT's StopTolerance is
    # 1e-7 s): 0.68 kg/s x 1e-7 s ~ 7e-8 kg
    assert sc["total_mass"] == pytest.approx(M0 - used, abs=1e-7)
    assert sc["tanks"]["Fuel"] == pytest.approx(FUEL0 - used, abs=1e-7)
    assert abs(entry["goals"]["Sat.Earth.RMAG"]["achieved"] - 10000.0) <= 1e-6
    # the Report inside the Target body wrote the final pass only
    rows = report_rows(tmp_path / "out" / "finite_burn_apogee.txt")
    assert len(rows) == 2 and float(rows[0][4]) == pytest.approx(found, rel=1e-15)  # columns: date (4 fields), BurnDuration, ...
    assert float(rows[0][5]) == pytest.approx(sc["total_mass"], rel=1e-15)


# --------------------------------------------------------------------------- Optimize
def test_optimize_recovers_the_hohmann_minimum(tmp_path):
    results = run_script(EXAMPLES / "optimize_min_dv.mission", tmp_path)
    entry = only_solver(results)
    dv1, dv2 = hohmann(R1, R2)
    assert entry["kind"] == "Optimize" and entry["algorithm"] == "IPOPT" and entry["converged"] is True
    x = entry["variables"]
    # IPOPT tol 1e-10 with central differences (error ~ perturbation^2 = 1e-10): the cost is
    # quadratic in the errors of the variables, the variables themselves are good to ~1e-8.
    assert abs(x["TOI.Element1"] + x["GOI.Element1"] - (dv1 + dv2)) < 1e-8
    assert abs(entry["goals"]["objective"] - (dv1 + dv2)) < 1e-8
    assert abs(x["TOI.Element1"] - dv1) < 1e-6 and abs(x["GOI.Element1"] - dv2) < 1e-6
    assert abs(x["TOI.Element3"]) < 1e-6  # no cross-track ΔV at the optimum
    assert entry["history"][0]["x"] == [2.0, 0.2, 1.2]
    assert len(entry["history"]) == entry["iterations"] + 1
    final = results["spacecraft"]["Sat"]["state"]
    assert abs(np.linalg.norm(final[:3]) - R2) < 1e-4


def test_optimize_closed_form(tmp_path):
    results = run_script(EXAMPLES / "optimize_closed_form.mission", tmp_path)
    entry = only_solver(results)
    v = results["variables"]
    assert entry["converged"] is True and entry["derivative_method"] == "CentralDifference"
    assert abs(v["x1"] - math.sqrt(2)) < 1e-6 and abs(v["x2"] - math.sqrt(2)) < 1e-6
    assert abs(entry["goals"]["objective"] - (12 - 8 * math.sqrt(2))) < 1e-8
    assert abs(v["Radius2"] - 4.0) < 1e-8  # the constraint is active
    rows = report_rows(tmp_path / "out" / "optimize_closed_form.txt")
    assert len(rows) == 1


def test_gmat_optimizer_names_run_on_ipopt(tmp_path):
    results = run_script(EXAMPLES / "optimize_closed_form.mission", tmp_path, {
        "Create IpoptOptimizer NLP;": "Create VF13ad NLP;",
        "NLP.DerivativeMethod = CentralDifference;": "NLP.UseCentralDifferences = true;",
    })
    entry = only_solver(results)
    assert entry["algorithm"] == "IPOPT" and entry["derivative_method"] == "CentralDifference"
    assert any("W204" in w and "VF13ad" in w for w in results["warnings"])
    assert abs(results["variables"]["x1"] - math.sqrt(2)) < 1e-6


# --------------------------------------------------------------------------- ExitMode, SolveMode
def _apoapsis_radius_after_tangential(dv: float, r: float = R1) -> float:
    v = math.sqrt(MU_EARTH / r) + dv
    a = 1.0 / (2.0 / r - v * v / MU_EARTH)
    return 2.0 * a - r


@pytest.mark.parametrize("mode", ["DiscardAndContinue", "SaveAndContinue", "Stop"])
def test_unconverged_target_under_each_exit_mode(tmp_path, mode):
    results = run_script(FIXTURES / "target_exitmodes_unreachable.mission", tmp_path, {"EXIT_MODE": mode})
    entry = only_solver(results)
    assert entry["exit_mode"] == mode
    assert entry["converged"] is False and entry["status"] == "max_iterations"
    assert entry["iterations"] == 4 == len(entry["history"])  # DC.MaximumIterations = 4 nominal passes
    assert entry["history"][0]["x"] == [0.5]
    assert entry["variables"]["TOI.Element1"] == 1.0  # clamped at Upper
    achieved = entry["goals"]["Sat.Earth.RMAG"]["achieved"]
    assert abs(achieved - _apoapsis_radius_after_tangential(1.0)) < 1e-3
    assert [h["residual"][0] for h in entry["history"]][-1] == pytest.approx(achieved - R2, abs=1e-9)
    assert any("W401" in w for w in results["warnings"])
    sc = results["spacecraft"]["Sat"]
    r_end = np.linalg.norm(sc["state"][:3])
    if mode == "Stop":
        assert results["status"] == "stopped"
        assert results["variables"]["After"] == 0.0  # the rest of the mission did not run
        assert abs(r_end - achieved) < 1e-6  # still where the last pass left it, at apoapsis
    else:
        assert results["status"] == "completed"
        assert results["variables"]["After"] == 1.0
        assert r_end < achieved - 1.0  # coasted ten minutes past apoapsis


def test_stop_leaves_the_spacecraft_600_s_before_the_continued_run(tmp_path):
    stop = run_script(FIXTURES / "target_exitmodes_unreachable.mission", tmp_path / "a", {"EXIT_MODE": "Stop"})
    cont = run_script(FIXTURES / "target_exitmodes_unreachable.mission", tmp_path / "b",
                      {"EXIT_MODE": "DiscardAndContinue"})
    t_stop = stop["spacecraft"]["Sat"]["epoch_tdb_seconds_past_j2000"]
    t_cont = cont["spacecraft"]["Sat"]["epoch_tdb_seconds_past_j2000"]
    assert t_cont - t_stop == pytest.approx(600.0, abs=1e-6)


def test_save_and_continue_reuses_the_solution_in_a_loop(tmp_path):
    results = run_script(FIXTURES / "target_in_loop.mission", tmp_path,
                         {"EXIT_MODE": "SaveAndContinue", "SOLVE_MODE": "Solve"})
    first, second = results["solvers"]
    root = 2 ** (1 / 3)
    assert first["initial_guess"] == {"x": 1.0} and first["iterations"] > 2
    assert abs(first["variables"]["x"] - root) < 1e-12
    assert second["initial_guess"] == first["variables"]
    assert second["iterations"] == 1 and second["function_evaluations"] == 1
    assert results["variables"]["Runs"] == 2.0


def test_discard_and_continue_restarts_from_the_vary_guess(tmp_path):
    results = run_script(FIXTURES / "target_in_loop.mission", tmp_path,
                         {"EXIT_MODE": "DiscardAndContinue", "SOLVE_MODE": "Solve"})
    first, second = results["solvers"]
    assert second["initial_guess"] == {"x": 1.0}
    assert second["iterations"] == first["iterations"] > 2
    assert second["history"] == first["history"]


@pytest.mark.parametrize("mode", ["RunInitialGuess", "RunCorrected"])
def test_run_initial_guess_runs_the_body_once(tmp_path, mode):
    results = run_script(FIXTURES / "target_in_loop.mission", tmp_path,
                         {"EXIT_MODE": "SaveAndContinue", "SOLVE_MODE": mode})
    assert [e["status"] for e in results["solvers"]] == ["not_solved", "not_solved"]
    assert [e["function_evaluations"] for e in results["solvers"]] == [1, 1]
    assert results["variables"]["x"] == 1.0 and results["variables"]["y"] == 1.0
    assert results["solvers"][0]["goals"]["y"] == {"desired": 2.0, "achieved": 1.0, "tolerance": 1e-12}


# --------------------------------------------------------------------------- bad input
def test_singular_jacobian_is_a_failed_result_naming_the_variable(tmp_path):
    results = run_script(FIXTURES / "target_singular.mission", tmp_path)
    entry = only_solver(results)
    assert results["status"] == "completed" and results["variables"]["After"] == 1.0
    assert entry["converged"] is False and entry["status"] == "singular_jacobian"
    assert "TOI.Element1" in entry["message"]
    assert any("W401" in w and "singular" in w for w in results["warnings"])


def test_initial_value_outside_bounds_is_a_positioned_run_error(tmp_path):
    with pytest.raises(RunError) as info:
        run_script(FIXTURES / "target_bad_bounds.mission", tmp_path)
    err = info.value
    assert err.code == "R405" and (err.span.line, err.span.col) == (11, 4)
    assert "TOI.Element1" in err.message and "outside its bounds" in err.message
    assert err.results["status"] == "failed" and err.results["error"]["where"].endswith(":11:4")


def test_ipopt_fields_without_an_option_warn_and_bad_options_point_at_the_field(tmp_path):
    results = run_script(EXAMPLES / "optimize_closed_form.mission", tmp_path / "a", {
        "NLP.MaximumIterations = 100;": "NLP.MaximumIterations = 100;\nNLP.MaximumFunctionEvals = 500;\n"
                                        "NLP.mu_strategy = adaptive;",
    })
    assert only_solver(results)["converged"] is True
    assert any("W204" in w and "MaximumFunctionEvals" in w for w in results["warnings"])
    with pytest.raises(RunError) as info:
        run_script(EXAMPLES / "optimize_closed_form.mission", tmp_path / "b", {
            "NLP.MaximumIterations = 100;": "NLP.MaximumIterations = 100;\nNLP.mu_strategy = adaptve;"})
    assert info.value.code == "R401" and "mu_strategy" in info.value.message
    assert (info.value.span.line, info.value.span.col) == (14, 1)


def test_nonlinear_constraint_tolerance_sets_ipopts_feasibility_tolerance(tmp_path):
    results = run_script(EXAMPLES / "optimize_closed_form.mission", tmp_path, {
        "NLP(Radius2 <= 4);": "NLP(Radius2 <= 4, {Tolerance = 1e-12});"})
    entry = only_solver(results)
    assert entry["ipopt_options"]["constr_viol_tol"] == 1e-12  # overrides FeasibilityTolerance 1e-10
    assert entry["ipopt_options"]["tol"] == 1e-10 and entry["ipopt_options"]["max_iter"] == 100
    goal = entry["goals"]["Radius2 <= 4"]
    assert goal["tolerance"] == 1e-12 and 0.0 <= goal["violation"] <= 1e-12
    assert goal["difference"] == pytest.approx(results["variables"]["Radius2"] - 4.0, abs=1e-15)


def test_target_nested_in_optimize(tmp_path):
    from scipy.optimize import brentq

    results = run_script(FIXTURES / "target_nested_in_optimize.mission", tmp_path)
    inner, outer = results["solvers"]  # the inner Target is recorded for the final outer pass only
    assert (inner["kind"], outer["kind"]) == ("Target", "Optimize")
    assert inner["converged"] is True and outer["converged"] is True
    # stationary point of (sqrt(a) - 3)^2 + (a - 4)^2 / 100
    a_star = brentq(lambda a: (math.sqrt(a) - 3) / math.sqrt(a) + (a - 4) / 50, 1, 20, xtol=1e-14)
    v = results["variables"]
    assert abs(v["a"] - a_star) < 1e-7 and abs(v["x"] - math.sqrt(a_star)) < 1e-7
    assert v["Passes"] > outer["function_evaluations"]  # Variables are not restored between passes


def test_expression_goals_are_keyed_by_the_command_label(tmp_path):
    results = run_script(EXAMPLES / "optimize_closed_form.mission", tmp_path, {
        "NLP(Radius2 <= 4);": "NLP(x1^2 + x2^2 <= 4);", "NLP(Cost);": "NLP((x1 - 2)^2 + (x2 - 2)^2);"})
    entry = only_solver(results)
    assert set(entry["goals"]) == {"objective", "Inside the disc"}
    assert abs(entry["goals"]["objective"] - (12 - 8 * math.sqrt(2))) < 1e-8
