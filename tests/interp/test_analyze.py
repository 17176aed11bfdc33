"""``Analyze`` blocks in scripts, checked against closed-form answers computed here.

* a body LINEAR in the sampled state: UT and LC give exactly ``M P M^T``; Monte Carlo equals the
  sample covariance of ``M x_k`` over the very inputs stored in ``analysis.sqlite``;
* a quadratic body with known moments (UT exact with the paper's weights, LC the slope at the
  step), and the paper's indefinite case (``|x|^2``, UT variance -18) detected and reported;
* a re-targeted Hohmann transfer: every stored sample's two burns against the two-body answer
  solved independently here (vis-viva and a root find), the UT moments recomputed from them;
* failed samples (a solver out of iterations), bad covariances, missing and resized outputs.
"""
from __future__ import annotations

import json
import math
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from missionseq.covariance import SampleOutcome
from missionseq.interp.analysis_glue import AnalysisOptions
from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.diagnostics import RunError, ScriptError
from missionseq.lang.parser import parse_text

MU = 398600.4415  # GMAT's Earth, km^3/s^2
NOMINAL = np.array([7000.0, 0.0, 0.0, 0.0, 7.5, 0.1])
P_LINEAR = np.array([
    [1, 0.2, 0, 1e-4, 0, 0],
    [0.2, 2, 0, 0, 0, 0],
    [0, 0, 3, 0, 0, 1e-3],
    [1e-4, 0, 0, 1e-6, 0, 0],
    [0, 0, 0, 0, 2e-6, 0],
    [0, 0, 1e-3, 0, 0, 3e-6],
])


def _matrix(P: np.ndarray) -> str:
    return "[" + "; ".join(" ".join(repr(float(v)) for v in row) for row in P) + "]"


def _script(body: str, *, outputs: str, cov: np.ndarray | None = None, methods: str = "UT LC MC",
            extra: str = "", samples: int = 300, options: str = "") -> str:
    cov_line = "" if cov is None else f"Sat.OrbitErrorCovariance = {_matrix(cov)}\n"
    return f"""Create Spacecraft Sat
Sat.DateFormat = UTCGregorian
Sat.Epoch = '01 Jan 2025 12:00:00.000'
Sat.CoordinateSystem = EarthMJ2000Eq
Sat.X = 7000
Sat.Y = 0
Sat.Z = 0
Sat.VX = 0
Sat.VY = 7.5
Sat.VZ = 0.1
{cov_line}Create UnscentedTransform UT
UT.Kappa = -3
Create LinearCovariance LC
Create MonteCarlo MC
MC.Samples = {samples}
MC.Seed = 11
Create Variable x1 x2 q
Create Array A[2,1]
{extra}
BeginMissionSequence
Analyze 'blk' {methods} (Sat) {{Outputs = {outputs}{options}}}
{body}
EndAnalyze
"""


def _run(text: str, out: Path, name: str = "case.mission", **opts) -> dict:
    path = out / name
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    checked = check(parse_text(text, str(path)))
    return run_checked(checked, out / "run", quiet=True, progress=False,
                       analysis=AnalysisOptions(plots=opts.pop("plots", False), **opts))


def _by_method(results: dict) -> dict:
    return {a["method"]: a for a in results["analyses"]}


def _stored_inputs(out: Path, run: str) -> np.ndarray:
    con = sqlite3.connect(out / "run" / "analysis.sqlite")
    rows = con.execute("SELECT input FROM samples WHERE run_id = ? ORDER BY idx", (run,)).fetchall()
    con.close()
    return np.array([np.frombuffer(r[0], dtype="<f8") for r in rows])


def _stored(out: Path, run: str) -> tuple[np.ndarray, np.ndarray, list]:
    con = sqlite3.connect(out / "run" / "analysis.sqlite")
    rows = con.execute("SELECT input, outputs, status FROM samples WHERE run_id = ? ORDER BY idx", (run,)).fetchall()
    con.close()
    X = np.array([np.frombuffer(r[0], dtype="<f8") for r in rows])
    Y = np.array([np.frombuffer(r[1], dtype="<f8") for r in rows])
    return X, Y, [r[2] for r in rows]


# --------------------------------------------------------------------------- linear body
LINEAR_BODY = """x1 = 2*Sat.X - Sat.VY*1000
x2 = Sat.Z + 3*Sat.VZ
A(1,1) = Sat.Y
A(2,1) = Sat.X + Sat.Y
"""
M = np.array([
    [2, 0, 0, 0, -1000, 0],
    [0, 0, 1, 0, 0, 3],
    [0, 1, 0, 0, 0, 0],
    [1, 1, 0, 0, 0, 0],
], dtype=float)


@pytest.fixture(scope="module")
def linear(tmp_path_factory):
    out = tmp_path_factory.mktemp("linear")
    text = _script(LINEAR_BODY, outputs="{x1, x2, A}", cov=P_LINEAR, extra="Create ReportFile RF",
                   options=", ReportFile = RF")
    return out, _run(text, out, plots=True)


def test_linear_body_ut_and_lc_give_M_P_Mt(linear):
    _, results = linear
    truth = M @ P_LINEAR @ M.T
    by = _by_method(results)
    for method in ("UnscentedTransform", "LinearCovariance"):
        a = by[method]
        assert a["outputs"] == ["x1", "x2", "A(1)", "A(2)"]
        np.testing.assert_allclose(np.array(a["cov"]), truth, rtol=1e-9, atol=1e-9 * np.abs(truth).max())
        np.testing.assert_allclose(a["sigma"], np.sqrt(np.diag(truth)), rtol=1e-9)
        np.testing.assert_allclose(a["mean"], M @ NOMINAL, rtol=1e-12)
        assert a["failed"] == 0 and a["success"]
    assert by["UnscentedTransform"]["calls"] == 13 and by["LinearCovariance"]["calls"] == 7


def test_linear_body_monte_carlo_is_the_sample_covariance_of_its_stored_inputs(linear):
    out, results = linear
    mc = _by_method(results)["MonteCarlo"]
    X = _stored_inputs(out, "blk/MC")
    assert X.shape == (300, 6) and mc["samples"] == 300
    U = X @ M.T
    np.testing.assert_allclose(mc["mean"], U.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(np.array(mc["cov"]), np.cov(U.T, ddof=1), rtol=1e-9, atol=1e-12)
    # the chi-square interval of every sigma covers the exact sigma for this seed
    exact = np.sqrt(np.diag(M @ P_LINEAR @ M.T))
    lo, hi = np.array(mc["ci95"]["sigma"]["lo"]), np.array(mc["ci95"]["sigma"]["hi"])
    assert np.all(lo < exact) and np.all(exact < hi)
    # the inputs are draws from the declared distribution (mean within 4 standard errors)
    se = np.sqrt(np.diag(P_LINEAR) / 300)
    assert np.all(np.abs(X.mean(axis=0) - NOMINAL) < 4 * se)


def test_linear_run_writes_table_plots_and_input_description(linear):
    out, results = linear
    table = (out / "run" / "RF.txt").read_text()
    assert "Analyze blk: outputs 1-sigma" in table and "95% CI" in table
    # the Array output is a vector group with its own |delta|, and every output is compared with MC
    assert "Analyze blk: A 1-sigma" in table and "each method against Monte Carlo" in table
    mc = _by_method(results)["MonteCarlo"]
    assert [c["group"] for c in mc["comparison"]] == ["x1", "x2", "A"]
    a = mc["comparison"][2]
    assert a["components"] == [2, 3] and a["mc_delta"] == pytest.approx(math.hypot(*mc["sigma"][2:4]))
    # linear outputs: UT and LC are both exact, so neither is closer in any resample
    assert all(abs(p["difference"]) < 1e-9 * c["mc_delta"] and not p["significant"]
               for c in mc["comparison"] for p in c["pairs"])
    scalars = table[table.index("Analyze blk: outputs 1-sigma"):]
    row = next(ln for ln in scalars.splitlines() if ln.startswith("UT "))
    assert f"{math.sqrt(6.0):.6f}" in row  # sigma x1 = sqrt(4*1 + 1e6*2e-6)
    for kind in ("inputs", "outputs", "mc_convergence"):
        assert (out / "run" / f"blk_{kind}.png").stat().st_size > 10_000
    inp = results["analyses"][0]["input"]
    assert inp["frame"] == "EarthMJ2000Eq" and inp["source"] == "Sat.OrbitErrorCovariance"
    np.testing.assert_array_equal(inp["mean"], NOMINAL)
    assert inp["repair"] is None


# --------------------------------------------------------------------------- nonlinear bodies
def test_quadratic_body_known_moments(tmp_path):
    P = np.diag([4.0, 1.0, 1.0, 1e-6, 1e-6, 1e-6])  # sigma_X = 2 km
    body = "q = (Sat.X - 7000)^2\n"
    results = _run(_script(body, outputs="{q}", cov=P, samples=2000), tmp_path)
    by = _by_method(results)
    s2 = 4.0
    ut = by["UnscentedTransform"]
    # kappa = 3 - L matches the fourth moment: UT mean and variance are exact for a 1-D quadratic
    assert ut["mean"][0] == pytest.approx(s2, rel=1e-9)
    assert ut["cov"][0][0] == pytest.approx(2 * s2**2, rel=1e-9)
    lc = by["LinearCovariance"]
    h = 1.0  # PositionStep: slope ((h)^2 - 0)/h = h
    assert lc["mean"][0] == pytest.approx(0.0, abs=1e-12)
    assert lc["cov"][0][0] == pytest.approx(h**2 * s2, rel=1e-9)
    mc = by["MonteCarlo"]
    assert abs(mc["mean"][0] - s2) < 4 * math.sqrt(2 * s2**2 / 2000)
    assert mc["ci95"]["sigma"]["lo"][0] < math.sqrt(2) * s2 < mc["ci95"]["sigma"]["hi"][0]
    # the block's comparison (on the MC entry): UT is exact, LC sees the slope h, so UT is closer,
    # significantly, by |sigma_LC - sigma_MC| - |sigma_UT - sigma_MC|
    (c,) = mc["comparison"]
    assert c["group"] == "q" and c["samples"] == 2000 and c["mc_delta"] == pytest.approx(mc["sigma"][0])
    (p,) = c["pairs"]
    assert (p["closer"], p["farther"], p["significant"]) == ("UT", "LC", True) and p["ci"][0] > 0
    err = {k: abs(math.sqrt(by[t]["cov"][0][0]) - mc["sigma"][0]) for k, t in
           (("UT", "UnscentedTransform"), ("LC", "LinearCovariance"))}
    assert p["difference"] == pytest.approx(err["LC"] - err["UT"], rel=1e-9)


def test_paper_weights_indefinite_output_is_detected_and_reported(tmp_path):
    """u = |z|^2, z ~ N(0, I6) (normalised state): UT (1, 0, -3) variance -18 (true 12)."""
    P = np.diag([1.0, 1.0, 1.0, 1e-6, 1e-6, 1e-6])
    body = ("q = (Sat.X - 7000)^2 + Sat.Y^2 + Sat.Z^2 + 1e6*(Sat.VX^2 + (Sat.VY - 7.5)^2 + (Sat.VZ - 0.1)^2)\n"
            "x1 = q\n")
    results = _run(_script(body, outputs="{q, x1}", cov=P, methods="UT"), tmp_path)
    ut = results["analyses"][0]
    assert ut["mean"][0] == pytest.approx(6.0, rel=1e-9)
    assert ut["cov"][0][0] == pytest.approx(-18.0, rel=1e-9)
    assert ut["indefinite"] is True and math.isnan(ut["sigma"][0])
    written = json.loads((tmp_path / "run" / "run.json").read_text())["analyses"][0]
    assert written["sigma"][0] is None  # NaN is written as null
    assert any("indefinite" in w for w in ut["warnings"])
    assert any("W602" in w and "indefinite" in w for w in results["warnings"])


# --------------------------------------------------------------------------- re-targeted Hohmann
HOHMANN_EXTRA = """Create Propagator TwoBody
TwoBody.Accuracy = 1e-12
TwoBody.MaxStep = 3000
Create ImpulsiveBurn TOI GOI
TOI.Axes = VNB
GOI.Axes = VNB
Create DifferentialCorrector DC
"""
HOHMANN_BODY = """Target DC
   Vary DC(TOI.Element1 = 2.3, {Perturbation = 1e-5, MaxStep = 0.2})
   Maneuver TOI(Sat)
   Propagate TwoBody(Sat) {Sat.Apoapsis}
   Achieve DC(Sat.Earth.RMAG = 42164, {Tolerance = 1e-6})
   Vary DC(GOI.Element1 = 1.4, {Perturbation = 1e-5, MaxStep = 0.2})
   Maneuver GOI(Sat)
   Achieve DC(Sat.Earth.ECC = 0, {Tolerance = 1e-10})
EndTarget
"""
P_HOHMANN = np.diag([1.0, 1.0, 1.0, 1e-6, 1e-6, 1e-6])


def _two_body_burns(x: np.ndarray, ra: float = 42164.0) -> tuple[float, float]:
    """Independent answer: tangential dv1 raising apoapsis to ``ra``, dv2 circularising there."""
    r, v = x[:3], x[3:]
    rm, vm = np.linalg.norm(r), np.linalg.norm(v)

    def apo(dv: float) -> float:
        w = v * (1 + dv / vm)
        energy = w @ w / 2 - MU / rm
        a = -MU / (2 * energy)
        h = np.linalg.norm(np.cross(r, w))
        e = math.sqrt(max(0.0, 1 - h * h / (MU * a)))
        return a * (1 + e) - ra

    dv1 = brentq(apo, 1.0, 3.0, xtol=1e-15, rtol=1e-15)
    w = v * (1 + dv1 / vm)
    h = np.linalg.norm(np.cross(r, w))
    return dv1, math.sqrt(MU / ra) - h / ra


def test_retargeted_hohmann_every_sample_matches_two_body_truth(tmp_path):
    nominal = np.array([7000.0, 0, 0, 0, math.sqrt(MU / 7000.0), 0])
    text = _script(HOHMANN_BODY, outputs="{TOI, GOI}", cov=P_HOHMANN, extra=HOHMANN_EXTRA, samples=12)
    text = text.replace("Sat.VY = 7.5\nSat.VZ = 0.1", f"Sat.VY = {float(nominal[4])!r}\nSat.VZ = 0")
    results = _run(text, tmp_path)
    by = _by_method(results)
    for label in ("blk/UT", "blk/LC", "blk/MC"):
        X, Y, status = _stored(tmp_path, label)
        assert all(s == "converged" for s in status), status
        for x, y in zip(X, Y):
            dv1, dv2 = _two_body_burns(x)
            assert y[0] == pytest.approx(dv1, abs=2e-9) and y[3] == pytest.approx(dv2, abs=2e-9)
            assert y[1] == y[2] == y[4] == y[5] == 0.0
    ut, lc = by["UnscentedTransform"], by["LinearCovariance"]
    # UT moments recomputed here from the two-body answers at the stored sigma points
    X, _, _ = _stored(tmp_path, "blk/UT")
    U = np.array([_two_body_burns(x) for x in X])
    W = np.r_[-1.0, np.full(12, 1 / 6)]  # alpha 1, beta 0, kappa -3, L = 6
    mu = W @ U
    C = (U - mu).T @ np.diag(W) @ (U - mu)
    np.testing.assert_allclose(np.array(ut["cov"])[np.ix_([0, 3], [0, 3])], C, rtol=2e-5)
    # near-linear planner: UT and LC agree, sigma of TOI ~ 1.3 m/s for 1 km / 1 m/s errors
    assert np.array(ut["sigma"])[[0, 3]] == pytest.approx(np.array(lc["sigma"])[[0, 3]], rel=0.02)
    assert 1e-3 < ut["sigma"][0] < 2e-3
    assert ut["outputs"][:3] == ["TOI.Element1", "TOI.Element2", "TOI.Element3"]
    assert by["MonteCarlo"]["failed"] == 0
    # the nominal pass ran with outputs: its Target result is in run.json, converged
    assert len(results["solvers"]) == 1 and results["solvers"][0]["converged"]
    assert ut["nominal"][0] == pytest.approx(_two_body_burns(nominal)[0], abs=2e-9)


def test_non_converged_samples_are_recorded_excluded_and_stated(tmp_path):
    extra = HOHMANN_EXTRA + "DC.MaximumIterations = 2\n"
    body = HOHMANN_BODY.replace("TOI.Element1 = 2.3,", "TOI.Element1 = 2.0,")
    text = _script(body, outputs="{TOI}", cov=P_HOHMANN * 1e4, extra=extra, samples=8, methods="UT MC")
    results = _run(text, tmp_path)
    by = _by_method(results)
    ut, mc = by["UnscentedTransform"], by["MonteCarlo"]
    assert ut["failed"] > 0 and ut["success"] is False and math.isnan(ut["sigma"][0])
    assert mc["failed"] + mc["samples"] == 8 and mc["failed"] > 0
    assert "did not converge" in mc["failures"][0]["status"]
    assert "excluded from the statistics" in mc["message"] or not mc["success"]
    assert results["status"] == "completed"


# --------------------------------------------------------------------------- bad input
P_BROKEN = np.array([  # the paper's printed P_xx: not positive semi-definite
    [0.4, .07, 0.6, 9e-6, 3e-6, 7e-6],
    [.07, 0.2, -1, -3e-6, 7e-6, -1e-5],
    [0.6, -1, 20, 1e-4, -4e-5, 2e-4],
    [9e-6, -3e-6, 1e-4, 6e-10, -1e-10, 9e-10],
    [3e-6, 7e-6, -4e-5, -1e-10, 2e-10, -3e-10],
    [7e-6, -1e-5, 2e-4, 9e-10, -3e-10, 2e-9],
])


def test_non_psd_covariance_is_rejected_by_the_checker():
    text = _script(LINEAR_BODY, outputs="{x1}", cov=P_BROKEN)
    with pytest.raises(ScriptError) as err:
        check(parse_text(text, "broken.mission"))
    assert "OrbitErrorCovariance" in str(err.value)


def test_covariance_repair_is_applied_and_reported(tmp_path):
    text = _script(LINEAR_BODY, outputs="{x1, x2}", cov=P_BROKEN, methods="UT LC")
    text = text.replace("Create UnscentedTransform", "Sat.CovarianceRepair = Correlation\nCreate UnscentedTransform")
    results = _run(text, tmp_path)
    inp = results["analyses"][0]["input"]
    rep = inp["repair"]
    assert rep["method"] == "Correlation" and rep["min_eigenvalue_before"] < 0
    fixed = np.array(inp["cov"])
    assert np.linalg.eigvalsh(fixed / np.sqrt(np.outer(np.diag(fixed), np.diag(fixed)))).min() > -1e-10
    np.testing.assert_allclose(np.diag(fixed), np.diag(P_BROKEN), rtol=1e-12)  # the sigmas are kept
    assert any("W601" in w and "repaired" in w for w in results["warnings"])
    # the analyses used the repaired matrix: LC of the linear body is M P_fixed M^T
    lc = _by_method(results)["LinearCovariance"]
    np.testing.assert_allclose(np.array(lc["cov"]), M[:2] @ fixed @ M[:2].T, rtol=1e-9)


def test_named_covariance_that_is_not_psd_is_a_positioned_error(tmp_path):
    extra = "Create Array C[6,6]\n"
    body = "C(1,2) = 5\nx1 = Sat.X\n"
    text = _script(body, outputs="{x1}", cov=np.eye(6), extra=extra, methods="UT", options=", Covariance = C")
    # C is all zeros except C(1,2) set in the body: at block entry it is the zero matrix (PSD);
    # make it indefinite before the block instead
    text = text.replace("Analyze 'blk'", "C(1,1) = 1\nC(2,2) = 1\nC(1,2) = 2\nC(2,1) = 2\nAnalyze 'blk'")
    with pytest.raises(RunError) as err:
        _run(text, tmp_path)
    assert err.value.code == "R601" and "C" in err.value.message
    assert err.value.span.line == text.splitlines().index(next(ln for ln in text.splitlines()
                                                               if ln.startswith("Analyze"))) + 1


def test_output_the_body_never_sets_is_a_positioned_error(tmp_path):
    text = _script("x1 = Sat.X\n", outputs="{x1, x2}", cov=np.eye(6) * 1e-2, methods="UT")
    with pytest.raises(RunError) as err:
        _run(text, tmp_path)
    assert err.value.code == "R602" and "'x2'" in err.value.message
    line = next(i for i, ln in enumerate(text.splitlines(), 1) if ln.startswith("Analyze"))
    col = text.splitlines()[line - 1].index("x2") + 1
    assert (err.value.span.line, err.value.span.col) == (line, col)


def test_output_size_change_between_samples_is_a_positioned_error(tmp_path):
    """The planner reports a size different from the nominal pass; the glue positions it."""
    from missionseq.interp.analysis_glue import _check_sizes
    from missionseq.interp.planner import SIZE_STATUS, BlockPlanner
    from missionseq.covariance import unscented_transform

    text = _script("x1 = Sat.X\n", outputs="{x1}", cov=np.eye(6) * 1e-2, methods="UT")
    checked = check(parse_text(text, "size.mission"))
    from missionseq.interp import analysis_glue as G
    from missionseq.interp.build import body_constants, collect, initial_world
    from missionseq.interp.executor import Executor, RunContext
    from missionseq.interp.frames_adapter import FrameService
    from missionseq.interp.outputs import OutputManager
    from missionseq.interp.run import _default_ephemeris

    res = collect(checked)
    frames = FrameService(res, body_constants(res), _default_ephemeris)
    world = initial_world(res, frames)
    ctx = RunContext(out_dir=tmp_path, quiet=True)
    ex = Executor(res, world, frames, ctx, OutputManager(res, tmp_path, ctx, frames))
    block = checked.script.mission[0]
    items = G._output_items(ex, block)
    planner = BlockPlanner(checked, block, "Sat", items, [2], world, {}, "test", _default_ephemeris)
    out = planner(NOMINAL.copy())
    assert isinstance(out, SampleOutcome) and out.status.startswith(SIZE_STATUS) and not out.success
    r = unscented_transform(planner, NOMINAL, np.eye(6) * 1e-2)
    with pytest.raises(RunError) as err:
        _check_sizes(r, items, [2])
    assert err.value.code == "R602" and err.value.span == items[0].span


# --------------------------------------------------------------------------- local axes
STATE_BODY = """S(1) = Sat.X
S(2) = Sat.Y
S(3) = Sat.Z
S(4) = Sat.VX
S(5) = Sat.VY
S(6) = Sat.VZ
"""
P_LOCAL = np.diag([0.63, 0.49, 4.9, 25e-6, 15e-6, 47e-6]) ** 2


def _hand_axes(kind: str) -> np.ndarray:
    """The local axes of NOMINAL written out by hand (columns, EarthMJ2000Eq)."""
    h = np.array([0.0, -7000 * 0.1, 7000 * 7.5])        # r x v for r = (7000, 0, 0), v = (0, 7.5, 0.1)
    c = h / np.linalg.norm(h)
    if kind == "RIC":                                     # radial, in-track (c x r), cross-track
        return np.column_stack([[1.0, 0, 0], np.cross(c, [1.0, 0, 0]), c])
    v = np.array([0.0, 7.5, 0.1]) / np.hypot(7.5, 0.1)    # VNB: velocity, normal, binormal
    return np.column_stack([v, c, np.cross(v, c)])


@pytest.mark.parametrize("axes", ["RIC", "LVLH", "VNB"])
def test_covariance_given_in_local_axes_is_rotated_into_the_inertial_frame(tmp_path, axes):
    """A covariance quoted along local axes (sigma in RIC or VNB at the epoch): the samples are
    drawn from T P Tᵀ, T = diag(A, A) with A the axes built by hand here; LC of the state itself
    returns that matrix, and run.json keeps the matrix as given."""
    text = _script(STATE_BODY, outputs="{S}", cov=P_LOCAL, methods="LC", extra="Create Array S[6,1]",
                   options=f", CovarianceAxes = {axes}")
    a = _by_method(_run(text, tmp_path))["LinearCovariance"]
    A = _hand_axes("VNB" if axes == "VNB" else "RIC")
    T = np.kron(np.eye(2), A)
    truth = T @ P_LOCAL @ T.T
    inp = a["input"]
    np.testing.assert_allclose(inp["cov"], truth, rtol=1e-12, atol=1e-15 * np.abs(truth).max())
    np.testing.assert_allclose(a["cov"], truth, rtol=1e-6, atol=1e-9 * np.abs(truth).max())
    assert inp["axes"] == axes and inp["axes_origin"] == "Earth"
    np.testing.assert_array_equal(np.array(inp["given"]), P_LOCAL)
    # the radial sigma (0.63 km) is along X here: RIC puts it there, VNB does not
    assert math.isclose(math.sqrt(truth[0, 0]), 0.63, rel_tol=1e-12) == (axes != "VNB")


def test_bad_covariance_axes_are_positioned_errors():
    text = _script(STATE_BODY, outputs="{S}", cov=P_LOCAL, methods="LC", extra="Create Array S[6,1]",
                   options=", CovarianceAxes = RTN, CovarianceOrigin = Pluto2")
    with pytest.raises(ScriptError) as exc:
        check(parse_text(text, "case.mission"))
    msg = "\n".join(f"{d.span}: {d.message}" for d in exc.value.diagnostics)
    assert "CovarianceAxes must be one of MJ2000Eq, VNB, LVLH, RIC" in msg
    assert "CovarianceOrigin must be a celestial body" in msg
    assert "case.mission:" in msg
