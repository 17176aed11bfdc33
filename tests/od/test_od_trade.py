"""The OD-strategy trade: ΔV dispersion and 99 % budget against closed forms, od.strategies from a
script (an Analyze output linear in the state: the unscented transform is exact), and the lunar
trade script itself (slow)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.parser import parse_text
from missionseq.od.budget import burn_vectors, dv_dispersion

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "missions" / "examples" / "od_simulate_estimate.mission"
MAXWELL_99 = float(np.sqrt(stats.chi2.ppf(0.99, 3)))  # 3.368: the 99 % point of |N(0, I3)|


def test_burn_vectors_from_output_names():
    names = ["PreVec(1)", "PreVec(2)", "PreVec(3)", "TOI.Element1", "TOI.Element2", "TOI.Element3", "PreDV", "A(1)"]
    g = burn_vectors(names)
    assert g == {"PreVec": ([0, 1, 2], 1.0), "TOI": ([3, 4, 5], 1e3)}


def test_one_isotropic_burn_is_maxwell():
    sigma, budget = dv_dispersion(["V(1)", "V(2)", "V(3)"], np.eye(3) * 0.04)
    assert sigma == {"V": pytest.approx(0.2 * np.sqrt(3))}
    assert budget == pytest.approx(0.2 * MAXWELL_99, rel=0.01)


def test_two_identical_burns_add():
    """Fully correlated burns (the same vector twice): Σ|δΔV| = 2|δΔV|, the budget doubles."""
    C1 = np.diag([1.0, 0.25, 0.25])
    C = np.block([[C1, C1], [C1, C1]])
    names = [f"A({k})" for k in (1, 2, 3)] + [f"B({k})" for k in (1, 2, 3)]
    _, b2 = dv_dispersion(names, C)
    _, b1 = dv_dispersion(names[:3], C1)
    assert b2 == pytest.approx(2 * b1, rel=0.01)


@pytest.fixture(scope="module")
def trade(tmp_path_factory):
    """The simulate-and-estimate example with two strategies (batch, filter), each mapped 6 h on and
    sampled by a UT whose output is the velocity in m/s (linear in the state: exact)."""
    text = EXAMPLE.read_text()
    extra = ["Create UnscentedTransform UT", "Create Array Vel[3,1]"]
    for est, name in (("bat", "batch"), ("ekf", "filter")):
        extra += [f"{est}.EstimationEpochFormat = UTCGregorian", f"{est}.EstimationEpoch = '11 Jun 2010 06:00:00.000'",
                  f"{est}.Strategy = '{name}'"]
    extra += ["ekf.MonteCarloRuns = 60", "bat.UseInitialCovariance = true"]
    body = "   Vel(1,1) = Sat.VX * 1000;\n   Vel(2,1) = Sat.VY * 1000;\n   Vel(3,1) = Sat.VZ * 1000;\n"
    mission = "".join(f"Analyze '{n}' UT ({sc}) {{Outputs = {{Vel}}}};\n{body.replace('Sat', sc)}EndAnalyze;\n"
                      for n, sc in (("A batch", "EstSat"), ("A filter", "EstSat2")))
    text = text.replace("BeginMissionSequence;", "\n".join(extra) + "\nBeginMissionSequence;") + mission
    out = tmp_path_factory.mktemp("trade")
    return run_checked(check(parse_text(text, str(EXAMPLE))), out, quiet=True), out


def test_strategies_in_run_json_with_the_exact_velocity_dispersion(trade):
    res, out = trade
    rows = {r["name"]: r for r in res["od"]["strategies"]}
    assert set(rows) == {"batch", "filter"}
    for name, est in (("batch", "bat"), ("filter", "ekf")):
        r = rows[name]
        e = next(x for x in res["estimation"] if x.get("estimator") == est)
        P = np.array(e["covariance"])
        np.testing.assert_allclose(r["position_sigma_km"], np.sqrt(np.diag(P))[:3], rtol=1e-12)
        np.testing.assert_allclose(r["velocity_sigma_mmps"], np.sqrt(np.diag(P))[3:] * 1e6, rtol=1e-12)
        # linear output: |δΔV| = sqrt(trace P_vv) in m/s
        assert r["dv_sigma_mps"]["Vel"] == pytest.approx(1e3 * np.sqrt(np.trace(P[3:, 3:])), rel=1e-6)
        # the 99 % point of |N(0, P_vv)| from an independent sample
        draws = np.random.default_rng(99).multivariate_normal(np.zeros(3), P[3:, 3:] * 1e6, 400_000)
        assert r["dv_budget_99_mps"] == pytest.approx(np.quantile(np.linalg.norm(draws, axis=1), 0.99), rel=0.01)
        assert r["planning_epoch_utc"].startswith("2010-06-11T06:00:00")
    assert rows["batch"]["consistent"] is None and rows["filter"]["consistent"] is True
    assert "filter" in (out / "od_strategies.txt").read_text()
    assert (out / "od_strategies.png").read_bytes()[:4] == b"\x89PNG"
    on_disk = json.loads((out / "run.json").read_text())
    assert on_disk["od"]["strategies"][0]["name"] == "batch"


@pytest.mark.slow
def test_lunar_od_trade_script(tmp_path):
    """missions/lunar_cubesat/od_trade.mission (about 80 s): four strategies, each consistent, the
    two-way DSN tracking the smallest budget and the reduced schedule above the full one."""
    import missionseq

    res = missionseq.load(ROOT / "missions" / "lunar_cubesat" / "od_trade.mission").run(out=tmp_path)
    rows = {r["name"]: r for r in res["od"]["strategies"]}
    assert len(rows) == 4 and all(r["consistent"] for r in rows.values())
    assert all(len(r["position_sigma_km"]) == 3 and len(r["velocity_sigma_mmps"]) == 3 for r in rows.values())
    assert all(set(r["dv_sigma_mps"]) == {"PreVec", "L1Vec", "L2Vec"} for r in rows.values())
    budget = {k: r["dv_budget_99_mps"] for k, r in rows.items()}
    assert min(budget, key=budget.get) == "DSN two-way range+Doppler"
    assert budget["USA one-way Doppler, first 6 h"] > budget["USA one-way Doppler"]
    assert all(r["replans_failed"] == 0 for r in rows.values())
