"""The lunar CubeSat transfer scripts (missions/lunar_cubesat) against outside facts.

Outside truth used here: the finite-burn ΔV is T·Δt/m (the paper's conversion, 1 mN, 14 kg);
Artemis I flew by the Moon on 2022-11-21; the DRO of the feasibility study has a period of
11.64 d and stays 52,000-94,000 km from the Moon; the Moon's radius is 1738.2 km (so a flyby
"altitude" is RMAG - 1738.2). Long runs are marked slow.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import missionseq

HERE = Path(__file__).resolve().parents[2] / "missions" / "lunar_cubesat"
SCRIPTS = sorted(HERE.glob("*.mission"))


def _rows(path: Path) -> list[list[str]]:
    lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    return [ln.split() for ln in lines[1:]]


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.name for s in SCRIPTS])
def test_scripts_pass_the_checker(script):
    mission = missionseq.load(script)          # raises ScriptError on any error
    assert [w.render() for w in mission.warnings] == []   # and nothing to warn about


def test_forward_leg_targets_the_flyby_altitude(tmp_path):
    results = missionseq.load(HERE / "forward_flyby.mission").run(out=tmp_path)
    assert results["status"] == "completed"
    solver = results["solvers"][0]
    assert solver["converged"]
    rows = _rows(tmp_path / "flyby.txt")
    day, mon, year = rows[0][0], rows[0][1], rows[0][2]
    assert (day, mon, year) == ("21", "Nov", "2022")            # Artemis I's flyby date
    pre_dur, pre_dv, alt, rmag_free = (float(v) for v in rows[0][4:8])
    assert alt == pytest.approx(800.0, abs=0.01)
    # ΔV of a constant-mass 1 mN burn on 14 kg, T·Δt/m, in m/s
    assert pre_dv == pytest.approx(1e-3 * pre_dur * 86400 / 14, rel=1e-12)
    assert 1.0 < pre_dur < 4.0                                    # the paper's 2.3-day class
    # the flyby sends the spacecraft far beyond the Moon (Sun-Earth L1 distance class)
    assert float(rows[1][-1]) > 1.0e6


def test_dro_is_bounded_for_90_days_and_backward_burn_leaves_it(tmp_path):
    results = missionseq.load(HERE / "dro_backward.mission").run(out=tmp_path)
    assert results["status"] == "completed"
    rows = _rows(tmp_path / "dro_check.txt")
    rmin, rmax = float(rows[0][-2]), float(rows[0][-1])
    # the study's DRO: 52,000-94,000 km from the Moon for 90 days (allow the epoch's spread)
    assert 45_000 < rmin < 62_000 and 62_000 < rmax < 100_000
    # a braking burn integrated backward (same thrust vector) raises the Moon-relative energy:
    # dE/dt = a.v < 0 forward. A sign flip in BackProp would lower it instead.
    c3_arrival, c3_before_burn = float(rows[1][-1]), float(rows[2][-1])
    assert c3_arrival < 0                       # captured
    assert c3_before_burn > c3_arrival + 0.02   # 43 m/s at ~0.3 km/s: about 2 v dv = 0.03 km^2/s^2


def _summary(path: Path) -> dict[str, list[str]]:
    out = {}
    for line in path.read_text().splitlines():
        if "   " in line:
            label, _, rest = line.partition("   ")
            out.setdefault(label.strip(), rest.split())
    return out


def test_transfer_initial_guess_reproduces_the_design_tool_gap(tmp_path):
    """RunInitialGuess of the planner: the script's match-point gap equals the gap the Python
    mirror (tools/lunar_design/planner.py) reported for the same guesses (design.inc header)."""
    text = (HERE / "transfer.mission").read_text().replace(
        "{SolveMode = Solve,", "{SolveMode = RunInitialGuess,")
    script = tmp_path / "transfer_rig.mission"
    script.write_text(text)
    for inc in ("resources.inc", "dro_arrival.inc", "design.inc"):
        (tmp_path / inc).write_text((HERE / inc).read_text())
    results = missionseq.load(script).run(out=tmp_path / "out")
    assert results["status"] == "completed"
    header = (HERE / "design.inc").read_text().splitlines()[3]
    gap_km = float(header.split("gap of ")[1].split(" km")[0])
    v = results["variables"]
    assert np.sqrt(v["dX"] ** 2 + v["dY"] ** 2 + v["dZ"] ** 2) == pytest.approx(gap_km, rel=1e-6, abs=1e-3)
    # burns converted as the paper does: dV = T dt / m with 1 mN and 14 kg
    assert v["PreDV"] == pytest.approx(1e-3 * v["PreDur"] * 86400 / 14, rel=1e-12)
    assert v["DRODV"] == pytest.approx(43.2, abs=0.05)            # the paper's 7-day DRO burn


@pytest.mark.slow
@pytest.mark.xfail(reason="the match-point connection is not converged yet (see missions/lunar_cubesat/README.md)",
                   strict=True)
def test_transfer_connects_and_captures(tmp_path):
    results = missionseq.load(HERE / "transfer.mission").run(out=tmp_path)
    v = results["variables"]
    assert results["solvers"][0]["converged"]
    assert v["ArrDR"] < 1.0 and v["ArrDV"] < 1e-5
    assert 45_000 < v["RMin"] and v["RMax"] < 100_000
