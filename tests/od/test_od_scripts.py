"""Orbit-determination resources and RunCovarianceAnalysis in scripts: positioned errors (exit 1 from
the checker, exit 2 at run time, never a traceback), GMAT's fields accepted, the a priori, and the
result recorded in run.json and the report."""
from __future__ import annotations

import json

import numpy as np
import pytest

from missionseq.cli import main
from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.diagnostics import RunError, ScriptError
from missionseq.lang.parser import parse_text

BASE = """Create Spacecraft Sat
Sat.DateFormat = UTCGregorian
Sat.Epoch = '01 Jan 2025 00:00:00.000'
Sat.X = -12000
Sat.Y = 21000
Sat.Z = 6000
Sat.VX = -3.1
Sat.VY = -1.2
Sat.VZ = 1.9
Sat.SolveFors = {CartesianState}
Create Propagator Prop
Prop.Accuracy = 1e-12
Create ErrorModel R RR
R.Type = 'Range'
R.NoiseSigma = 0.005
RR.Type = 'RangeRate'
RR.NoiseSigma = 1e-6
Create GroundStation GDS MAD
GDS.StateType = Spherical
GDS.HorizonReference = Ellipsoid
GDS.Location1 = 35.4267
GDS.Location2 = -116.89
GDS.Location3 = 1.0
GDS.MinimumElevationAngle = 10
GDS.ErrorModels = {R, RR}
MAD.StateType = Spherical
MAD.HorizonReference = Ellipsoid
MAD.Latitude = 40.4314
MAD.Longitude = -4.2481
MAD.Altitude = 0.83
MAD.ErrorModels = {R, RR}
Create TrackingFileSet Data
Data.AddTrackingConfig = {{GDS, Sat, GDS}, 'Range', 'RangeRate'}
Data.AddTrackingConfig = {{MAD, Sat, MAD}, 'Range', 'RangeRate'}
Create BatchEstimator BLS
BLS.Measurements = {Data}
BLS.Propagator = Prop
BLS.EpochFormat = UTCGregorian
BLS.InitialEpoch = '01 Jan 2025 00:00:00.000'
BLS.FinalEpoch = '02 Jan 2025 00:00:00.000'
BLS.MeasurementTimeStep = 300
BeginMissionSequence
Propagate Prop(Sat) {Sat.ElapsedDays = 1}
RunCovarianceAnalysis 'OD' BLS
"""


def _variant(replace: dict[str, str | None] | None = None, add: str = "", mission_add: str = "") -> str:
    lines = BASE.splitlines()
    out = []
    for ln in lines:
        key = next((k for k in (replace or {}) if ln.startswith(k)), None)
        if key is None:
            out.append(ln)
        elif replace[key] is not None:
            out.append(replace[key])
        if ln == "BeginMissionSequence" and add:
            out.insert(len(out) - 1, add)
    return "\n".join(out) + "\n" + mission_add


def _errors(text: str) -> list[tuple[str, int, str]]:
    with pytest.raises(ScriptError) as ei:
        check(parse_text(text, "od.mission"))
    return [(d.code, d.span.line, d.message) for d in ei.value.diagnostics]


def _line(text: str, start: str) -> int:
    return next(i for i, ln in enumerate(text.splitlines(), 1) if ln.startswith(start))


@pytest.mark.parametrize("replace, code, at, words", [
    ({"Data.AddTrackingConfig = {{MAD": "Data.AddTrackingConfig = {{MADX, Sat, MADX}, 'Range'}"}, "E102",
     "Data.AddTrackingConfig = {{MADX", "unknown name 'MADX'"),
    ({"GDS.MinimumElevationAngle": "GDS.MinimumElevationAngle = 95"}, "E105", "GDS.MinimumElevationAngle",
     "<= 90"),
    ({"GDS.Location1": "GDS.Location1 = 135"}, "E105", "GDS.Location1", "latitude"),
    ({"RR.NoiseSigma": None}, "E117", "Create ErrorModel", "no NoiseSigma"),
    ({"MAD.ErrorModels": "MAD.ErrorModels = {R}"}, "E117", "Data.AddTrackingConfig = {{MAD",
     "no ErrorModel of Type 'RangeRate'"),
    ({"Data.AddTrackingConfig = {{MAD": "Data.AddTrackingConfig = {{MAD, Sat, MAD}, 'DSN_TCP'}"}, "E104",
     "Data.AddTrackingConfig = {{MAD", "not modelled"),
    ({"Data.AddTrackingConfig = {{MAD": "Data.AddTrackingConfig = {{MAD, Sat, GDS}, 'Range'}"}, "E104",
     "Data.AddTrackingConfig = {{MAD", "three-way"),
    ({"Data.AddTrackingConfig = {{MAD": "Data.AddTrackingConfig = {{MAD, Prop}, 'Range'}"}, "E108",
     "Data.AddTrackingConfig = {{MAD", "is a Propagator"),
    ({"BLS.Propagator": None}, "E117", "RunCovarianceAnalysis", "no Propagator"),
    ({"BLS.FinalEpoch": None}, "E117", "RunCovarianceAnalysis", "no FinalEpoch"),
    ({"BLS.Measurements": None}, "E117", "RunCovarianceAnalysis", "no Measurements"),
    ({"RunCovarianceAnalysis": "RunCovarianceAnalysis Prop"}, "E108", "RunCovarianceAnalysis", "BatchEstimator"),
    ({"RunCovarianceAnalysis": "RunCovarianceAnalysis BLX"}, "E102", "RunCovarianceAnalysis", "unknown name"),
    ({"GDS.StateType": "GDS.StateType = Cartesian", "GDS.Location1": "GDS.Latitude = 35"}, "E105", "GDS.Latitude",
     "StateType = Spherical"),
])
def test_check_errors_are_positioned(replace, code, at, words):
    text = _variant(replace)
    errs = _errors(text)
    assert any(c == code and ln == _line(text, at) and words in msg for c, ln, msg in errs), errs


def test_two_spacecraft_in_one_estimator_is_an_error():
    text = _variant(add="Create Spacecraft Sat2\nData.AddTrackingConfig = {{GDS, Sat2, GDS}, 'Range'}")
    errs = _errors(text)
    assert any(c == "E117" and "one spacecraft per estimator" in m for c, _, m in errs), errs


def test_gmat_estimation_fields_are_accepted_with_warnings():
    extra = "\n".join(["Create Antenna HGA", "Create Transponder XPDR", "Sat.AddHardware = {HGA, XPDR}",
                       "Data.UseLightTime = true", "Data.FileName = {'sim.gmd'}", "BLS.MaximumIterations = 10",
                       "GDS.IonosphereModel = 'IRI2007'", "R.Bias = 0.0", "R.SolveFors = {}"])
    checked = check(parse_text(_variant(add=extra), "od.mission"))
    codes = [(w.code, w.message) for w in checked.warnings]
    assert any(c == "W207" and "UseLightTime" in m for c, m in codes), codes
    assert any(c == "W207" and "SolveFors" in m for c, m in codes), codes  # Spacecraft.SolveFors
    assert any(c == "W201" and "Antenna" in m for c, m in codes), codes


def test_run_stores_the_covariance_and_records_it(tmp_path):
    res = run_checked(check(parse_text(_variant(), "od.mission")), tmp_path, quiet=True)
    e = res["estimation"][0]
    assert e["label"] == "OD" and e["spacecraft"] == "Sat" and e["apriori"] == "none"
    assert e["measurements"]["Range"] == e["measurements"]["RangeRate"] > 0
    assert sum(s["measurements"]["Range"] for s in e["stations"]) == e["measurements"]["Range"]
    P = np.array(e["covariance"])
    assert np.all(np.linalg.eigvalsh(P) > 0)
    np.testing.assert_allclose(e["sigma_position_km"], np.sqrt(np.diag(P))[:3])
    assert e["epoch_utc"].startswith("2025-01-01T23:59:59") or e["epoch_utc"].startswith("2025-01-02T00:00:00")
    on_disk = json.loads((tmp_path / "run.json").read_text())
    assert on_disk["estimation"][0]["covariance"] == e["covariance"]
    text = (tmp_path / "BLS.txt").read_text()
    assert "formal covariance of Sat" in text and "GDS (two-way, mask 10 deg)" in text


def test_a_priori_from_the_spacecraft_tightens_the_covariance(tmp_path):
    free = run_checked(check(parse_text(_variant(), "od.mission")), tmp_path / "a", quiet=True)
    P_free = np.array(free["estimation"][0]["covariance"])
    P0 = np.diag([1e-4, 1e-4, 1e-4, 1e-10, 1e-10, 1e-10])
    # the spacecraft's covariance is taken as the a priori at the estimation epoch (not mapped)
    cov = "Sat.OrbitErrorCovariance = [" + "; ".join(" ".join(repr(float(v)) for v in row) for row in P0) + "]"
    text = _variant(add=cov + "\nBLS.UseInitialCovariance = true")
    with_prior = run_checked(check(parse_text(text, "od.mission")), tmp_path / "b", quiet=True)
    e = with_prior["estimation"][0]
    assert e["apriori"] == "Sat.OrbitErrorCovariance"
    P = np.array(e["covariance"])
    # information adds: P⁻¹ = P_free⁻¹ + P0⁻¹ (same tracking, same epoch)
    np.testing.assert_allclose(np.linalg.inv(P), np.linalg.inv(P_free) + np.linalg.inv(P0), rtol=1e-8)


def test_no_measurements_is_a_positioned_run_time_error(tmp_path, capsys):
    text = _variant({"GDS.MinimumElevationAngle": "GDS.MinimumElevationAngle = 89.99",
                     "MAD.ErrorModels": "MAD.ErrorModels = {R, RR}\nMAD.MinimumElevationAngle = 89.99"})
    path = tmp_path / "od.mission"
    path.write_text(text)
    rc = main(["run", str(path), "--out", str(tmp_path / "out"), "-q"])
    err = capsys.readouterr().err
    assert rc == 2
    assert f"od.mission:{_line(text, 'RunCovarianceAnalysis')}:1: error[R702]" in err and "no measurements" in err
    assert "Traceback" not in err


def test_undetermined_state_is_a_positioned_run_time_error(tmp_path):
    # one station, range only, two epochs: six parameters cannot be determined
    text = _variant({"Data.AddTrackingConfig = {{GDS": "Data.AddTrackingConfig = {{GDS, Sat, GDS}, 'Range'}",
                     "Data.AddTrackingConfig = {{MAD": None, "BLS.MeasurementTimeStep": "BLS.MeasurementTimeStep = 43200"})
    with pytest.raises(RunError) as ei:
        run_checked(check(parse_text(text, "od.mission")), tmp_path, quiet=True)
    assert ei.value.code == "R701" and ei.value.span.line == _line(text, "RunCovarianceAnalysis")
    assert "does not determine the orbit" in ei.value.message


def test_bad_epoch_is_a_check_error_and_a_reversed_span_a_run_time_error(tmp_path):
    text = _variant({"BLS.FinalEpoch": "BLS.FinalEpoch = '31 Dec 2024 00:00:00.000'"})
    with pytest.raises(RunError) as ei:
        run_checked(check(parse_text(text, "od.mission")), tmp_path / "a", quiet=True)
    assert ei.value.code == "R701" and "before its InitialEpoch" in ei.value.message
    assert ei.value.span.line == _line(text, "BLS.FinalEpoch")
    # an impossible date is found by the checker now (issue 12, item 9), at the literal
    from missionseq.lang.diagnostics import ScriptError

    text = _variant({"BLS.InitialEpoch": "BLS.InitialEpoch = '32 Jan 2025 00:00:00.000'"})
    with pytest.raises(ScriptError) as se:
        check(parse_text(text, "od.mission"))
    (d,) = se.value.diagnostics
    line = _line(text, "BLS.InitialEpoch")
    assert (d.code, d.span.line, d.span.col) == ("E105", line, text.splitlines()[line - 1].index("'32") + 1)
    assert "no such calendar date" in d.message


def test_angles_and_a_cartesian_station(tmp_path):
    """Azimuth/elevation data run; a Cartesian station at erfa's geodetic position of Goldstone gives
    the covariance of the Spherical/Ellipsoid one."""
    import erfa

    x, y, z = erfa.gd2gce(6378.1363, 0.0033527, np.radians(-116.89), np.radians(35.4267), 1.0)
    angles = {"Data.AddTrackingConfig = {{GDS": "Data.AddTrackingConfig = {{GDS, Sat, GDS}, 'Range', 'Azimuth', "
                                                "'Elevation'}",
              "GDS.ErrorModels": "GDS.ErrorModels = {R, RR, AZ, EL}"}
    add = "Create ErrorModel AZ EL\nAZ.Type = 'Azimuth'\nAZ.NoiseSigma = 0.01\nEL.Type = 'Elevation'\nEL.NoiseSigma = 0.01"
    geo = run_checked(check(parse_text(_variant(angles, add=add), "od.mission")), tmp_path / "a", quiet=True)
    cart = dict(angles)
    cart.update({"GDS.StateType": "GDS.StateType = Cartesian", "GDS.Location1": f"GDS.Location1 = {float(x)!r}",
                 "GDS.Location2": f"GDS.Location2 = {float(y)!r}", "GDS.Location3": f"GDS.Location3 = {float(z)!r}"})
    car = run_checked(check(parse_text(_variant(cart, add=add), "od.mission")), tmp_path / "b", quiet=True)
    e1, e2 = geo["estimation"][0], car["estimation"][0]
    assert e1["measurements"]["Azimuth"] == e1["measurements"]["Elevation"] > 0
    assert e1["measurements"] == e2["measurements"]
    np.testing.assert_allclose(e2["covariance"], e1["covariance"], rtol=1e-9, atol=0)


def test_too_many_epochs_is_refused(tmp_path):
    text = _variant({"BLS.MeasurementTimeStep": "BLS.MeasurementTimeStep = 0.01"})
    with pytest.raises(RunError) as ei:
        run_checked(check(parse_text(text, "od.mission")), tmp_path, quiet=True)
    assert ei.value.code == "R701" and ei.value.span.line == _line(text, "BLS.MeasurementTimeStep")


def test_a_covariance_used_at_another_epoch_is_flagged(tmp_path):
    """Analyze samples Sat.OrbitErrorCovariance as it is; if the spacecraft moved after the OD, W603."""
    analyze = """Create MonteCarlo MC
MC.Samples = 3
Create Variable r"""
    mission = "Propagate Prop(Sat) {Sat.ElapsedSecs = 600}\nAnalyze MC (Sat) {Outputs = {r}}\n   r = Sat.RMAG\nEndAnalyze\n"
    res = run_checked(check(parse_text(_variant(add=analyze, mission_add=mission), "od.mission")), tmp_path / "a",
                      quiet=True)
    assert any("warning[W603]" in w and "not mapped" in w for w in res["warnings"]), res["warnings"]
    # right after the command: no warning, and the sampled covariance is the estimated one
    mission = "Analyze MC (Sat) {Outputs = {r}}\n   r = Sat.RMAG\nEndAnalyze\n"
    res = run_checked(check(parse_text(_variant(add=analyze, mission_add=mission), "od.mission")), tmp_path / "b",
                      quiet=True)
    assert not any("W603" in w for w in res["warnings"])
    assert res["analyses"][0]["input"]["cov"] == res["estimation"][0]["covariance"]


@pytest.mark.parametrize("value, code", [
    ("5", "E104"), ("{}", "E104"), ("{{}, 'Range'}", "E104"), ("{{MAD, Sat, MAD}}", "E104"),
    ("{{MAD, Sat, MAD}, 5}", "E104"), ("{MAD, 'Range'}", "E104"), ("{{MAD, Sat.X, MAD}, 'Range'}", "E104"),
    ("{{MAD, Sat, MAD, Sat}, 'Range'}", "E104"), ("{{Sat}, 'Range'}", "E104"), ("[1 2]", "E104"),
    ("{{Earth, Sat}, 'Range'}", "E108"), ("{{MAD, Sat, MAD}, 'Rnge'}", "E104"),
])
def test_malformed_tracking_configs_are_positioned_errors(value, code):
    text = _variant({"Data.AddTrackingConfig = {{MAD": f"Data.AddTrackingConfig = {value}"})
    errs = _errors(text)
    assert any(c == code and ln == _line(text, f"Data.AddTrackingConfig = {value}") for c, ln, _ in errs), errs


def test_run_estimator_needs_a_data_file():
    text = _variant({"RunCovarianceAnalysis": "RunEstimator BLS"})
    errs = _errors(text)
    assert any(c == "E117" and ln == _line(text, "Create TrackingFileSet") and "FileName" in m for c, ln, m in errs), errs


def test_the_propagator_central_body_does_not_change_the_covariance(tmp_path):
    """Tracking at lunar distance with Earth-, then Moon-centred integration of the same Earth-Moon-Sun
    point-mass dynamics: the states and STMs are converted to the stations' Earth-centred frame, so the
    covariances agree (measured whitened difference 7e-6). The Sun must be in both: without it the two
    are different dynamics (the neglected solar tide is relative to a different origin; measured 0.056)."""
    covs = {}
    for central in ("Earth", "Luna"):
        rep = {"Create Propagator Prop": f"Create ForceModel FM\nFM.CentralBody = {central}\n"
                                         "FM.PointMasses = {Earth, Luna, Sun}\nCreate Propagator Prop\nProp.FM = FM",
               "Sat.X": "Sat.X = 300000", "Sat.Y": "Sat.Y = 200000", "Sat.Z": "Sat.Z = 50000",
               "Sat.VX": "Sat.VX = -0.5", "Sat.VY": "Sat.VY = 0.6", "Sat.VZ": "Sat.VZ = 0.1"}
        res = run_checked(check(parse_text(_variant(rep), "od.mission")), tmp_path / central, quiet=True)
        covs[central] = np.array(res["estimation"][0]["covariance"])
    Li = np.linalg.inv(np.linalg.cholesky(covs["Earth"]))
    assert np.max(np.abs(Li @ (covs["Luna"] - covs["Earth"]) @ Li.T)) < 1e-4
