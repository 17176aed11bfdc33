"""Outputs a run writes (ReportFile with Add, CCSDS OEM, plots, run.json) and the CLI's exit codes."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import missionseq
from missionseq.io.oem import read_oem

SCRIPT = """Create Spacecraft Sat;
Sat.DateFormat = UTCGregorian;
Sat.Epoch = '16 Nov 2022 12:30:00.000';
Sat.SMA = 8000;
Sat.ECC = 0.05;
Sat.INC = 51.6;
Create Propagator P;
P.MaxStep = 300;
Create ReportFile Steps;
Steps.Filename = '../../escaped_report.txt';
Steps.Add = {Sat.UTCModJulian, Sat.X, Sat.Y, Sat.Z, Sat.Earth.SMA};
Create EphemerisFile Eph;
Eph.Spacecraft = Sat;
Eph.Filename = 'sat.oem';
Create XYPlot Plot;
Plot.XVariable = Sat.ElapsedSecs;
Plot.YVariables = {Sat.RMAG};
Create OrbitView View;
View.Add = {Sat, Earth};
BeginMissionSequence;
Propagate P(Sat) {Sat.ElapsedSecs = 7200};
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("outputs")
    script = d / "outputs.mission"
    script.write_text(SCRIPT)
    out = d / "out"
    return missionseq.load(script).run(out=out), out


def test_report_add_list_writes_every_step_and_escaping_paths_are_kept_inside(run):
    results, out = run
    report = out / "escaped_report.txt"
    assert report.exists()
    assert not (out.parent.parent / "escaped_report.txt").exists()
    assert any("W205" in w for w in results["warnings"])
    lines = [ln.split() for ln in report.read_text().splitlines()[1:] if ln.strip()]
    assert len(lines) > 10
    sma = np.array([float(ln[-1]) for ln in lines])
    assert np.allclose(sma, 8000.0, rtol=1e-9)  # two-body: SMA is constant along the arc


def test_oem_holds_the_trajectory_and_ends_at_the_final_state(run):
    results, out = run
    (seg,) = read_oem(out / "sat.oem")
    final = np.array(results["spacecraft"]["Sat"]["state"])
    assert np.allclose(seg.states[-1], final, rtol=0, atol=1e-9)
    r = np.linalg.norm(seg.states[:, :3], axis=1)
    assert r.min() > 8000 * 0.95 - 1 and r.max() < 8000 * 1.05 + 1
    # every row, not only the ends: the two-body solution (Kepler's equation, solved independently
    # in tests/propagation/kepler.py) from the first row to each row's epoch. 1e-4 km covers the
    # microsecond rounding of the OEM epochs (7.5 km/s x 0.5 us) and UTC vs TDB seconds (< 3 us here)
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "propagation"))
    from kepler import kepler_propagate

    t = np.array([(np.datetime64(e) - np.datetime64(seg.epochs[0])) / np.timedelta64(1, "ns") for e in seg.epochs]) * 1e-9
    assert len(t) > 20 and t[-1] == pytest.approx(7200.0, abs=1e-3)
    want = np.array([np.concatenate(kepler_propagate(seg.states[0, :3], seg.states[0, 3:], 398600.4415, dt))
                     for dt in t])
    assert np.abs(seg.states[:, :3] - want[:, :3]).max() < 1e-4
    assert np.abs(seg.states[:, 3:] - want[:, 3:]).max() < 1e-7
    assert str(out / "sat.oem") in " ".join(results["outputs"]) or any(o.endswith("sat.oem") for o in results["outputs"])


def test_plots_are_written(run):
    _, out = run
    for name in ("Plot.png", "View.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_run_json_lists_outputs_and_final_state(run):
    results, out = run
    on_disk = json.loads((out / "run.json").read_text())
    assert on_disk["status"] == "completed"
    # ElapsedSecs counts TDB seconds (the internal scale); over two hours TDB and UTC seconds differ
    # by the rate of TDB-TT, a few microseconds (GMAT counts A1 seconds: documented difference)
    from datetime import datetime

    end = datetime.fromisoformat(on_disk["spacecraft"]["Sat"]["epoch_utc"])
    assert abs((end - datetime(2022, 11, 16, 14, 30)).total_seconds()) < 5e-6
    assert on_disk["spacecraft"]["Sat"]["state"] == pytest.approx(results["spacecraft"]["Sat"]["state"])


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "missionseq.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def test_exit_codes(tmp_path):
    good = tmp_path / "good.mission"
    good.write_text(SCRIPT.replace("../../escaped_report.txt", "r.txt"))
    bad = tmp_path / "bad.mission"
    bad.write_text("Create Spacecraft Sat\nSat.SMAA = 7000\nBeginMissionSequence\n")
    impact = tmp_path / "impact.mission"
    impact.write_text(SCRIPT.replace("Sat.ECC = 0.05;", "Sat.ECC = 0.5;"))
    assert _cli("check", str(good)).returncode == 0
    r = _cli("run", str(bad), "--out", str(tmp_path / "b"))
    assert r.returncode == 1 and "bad.mission:2:5: error[E103]" in r.stderr and "Traceback" not in r.stderr
    r = _cli("run", str(impact), "--out", str(tmp_path / "i"), "-q")
    assert r.returncode == 2 and "impact with Earth" in r.stderr and "impact.mission:21:1" in r.stderr
    assert json.loads((tmp_path / "i" / "run.json").read_text())["status"] == "failed"
    assert (tmp_path / "i" / "sat.oem").exists()  # outputs written so far are kept
    assert _cli("--version").stdout.startswith("missionseq ")


def test_check_imports_no_numerics(tmp_path):
    code = ("import sys, missionseq.cli as c; c.main(['check', sys.argv[1]]); "
            "print('numpy' in sys.modules, 'scipy' in sys.modules)")
    good = tmp_path / "g.mission"
    good.write_text(SCRIPT)
    r = subprocess.run([sys.executable, "-c", code, str(good)], capture_output=True, text=True, timeout=120)
    assert r.stdout.strip().endswith("False False")


def test_backward_propagation_starts_a_new_oem_segment(tmp_path):
    script = tmp_path / "back.mission"
    script.write_text("Create Spacecraft Sat\nCreate Propagator P\nCreate EphemerisFile E\nE.Spacecraft = Sat\n"
                      "E.Filename = 'e.oem'\nBeginMissionSequence\nPropagate P(Sat) {Sat.ElapsedSecs = 600}\n"
                      "Propagate BackProp P(Sat) {Sat.ElapsedSecs = 300}\nPropagate P(Sat) {Sat.ElapsedSecs = 900}\n")
    results = missionseq.load(script).run(out=tmp_path / "out")
    segs = read_oem(tmp_path / "out" / "e.oem")
    assert len(segs) == 3
    for seg in segs:
        assert np.all(np.diff([np.datetime64(e) for e in seg.epochs]).astype(float) > 0)
    # the backward arc ends (in time order: starts) where the run went, 300 s after the start
    final = np.array(results["spacecraft"]["Sat"]["state"])
    assert np.allclose(segs[-1].states[-1], final, atol=1e-9)
    assert np.allclose(segs[1].states[-1], segs[0].states[-1], atol=1e-9)  # backward arc starts at 600 s
