"""The example missions/examples/od_covariance.mission against an independent computation.

Everything the engine does for RunCovarianceAnalysis is redone here from outside sources: the
trajectory by Kepler's equation (tests/propagation/kepler.py), the partials of each measurement
with respect to the state at the estimation epoch by central differences through that Kepler
propagation (no STM, no analytic partials), the stations by erfa (gd2gce, c2t06a with UT1 = UTC),
the epochs by erfa's time scales. The covariance stored in the spacecraft and used by the
following Analyze block must be the one computed here.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import erfa
import numpy as np
import pytest

import missionseq

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "propagation"))
from kepler import kepler_propagate  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[2] / "missions" / "examples" / "od_covariance.mission"
MU, RE, F = 398600.4415, 6378.1363, 0.0033527
SITES = {"Goldstone": (35.4267, 243.1100, 1.0), "Madrid": (40.4314, 355.7519, 0.83),
         "Canberra": (-35.4014, 148.9817, 0.69)}


def _tdb_seconds(y, mo, d, h, mi, s):
    u1, u2 = erfa.dtf2d("UTC", y, mo, d, h, mi, s)
    t1, t2 = erfa.taitt(*erfa.utctai(u1, u2))
    return ((t1 - 2451545.0) + t2) * 86400.0 + erfa.dtdb(t1, t2, 0.0, 0.0, 0.0, 0.0)


def _erfa_dates(t_tdb):
    """TT and UTC (= UT1) two-part Julian dates of TDB seconds (inverting dtdb once is enough: < 1 ns)."""
    tt2 = t_tdb / 86400.0
    tt2 = tt2 - erfa.dtdb(2451545.0, tt2, 0.0, 0.0, 0.0, 0.0) / 86400.0
    tt1 = np.full_like(tt2, 2451545.0)
    u1, u2 = erfa.taiutc(*erfa.tttai(tt1, tt2))
    return tt1, tt2, u1, u2


def _stations(t_tdb):
    tt1, tt2, u1, u2 = _erfa_dates(t_tdb)
    c2t = erfa.c2t06a(tt1, tt2, u1, u2, 0.0, 0.0)
    out = {}
    for name, (lat, lon, h) in SITES.items():
        r_f = erfa.gd2gce(RE, F, math.radians(lon), math.radians(lat), h)
        la, lo = math.radians(lat), math.radians(lon)
        up_f = np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])
        r = np.einsum("kji,j->ki", c2t, r_f)
        # station velocity: the Earth's rotation (precession-nutation rates add < 1e-9 km/s)
        w = np.array([0.0, 0.0, 7.292115146706979e-5])
        v = np.einsum("kji,j->ki", c2t, np.cross(w, r_f))
        out[name] = (r, v, np.einsum("kji,j->ki", c2t, up_f))
    return out


def _reference_covariance(x0, t0, times, kinds, sigma, bias_per_station):
    """P = (Σ HᵀWH)⁻¹ with H by central differences of the measurements through Kepler's equation."""
    st = _stations(times)

    def traj(x):
        return np.array([np.concatenate(kepler_propagate(x[:3], x[3:], MU, t - t0)) for t in times])

    nom = traj(x0)
    rows = []  # (station, epoch index)
    for name, (r, _, up) in st.items():
        rho = nom[:, :3] - r
        el = np.degrees(np.arcsin(np.einsum("ki,ki->k", rho, up) / np.linalg.norm(rho, axis=1)))
        rows += [(name, k) for k in np.flatnonzero(el >= 10.0)]
    seen = sorted({n for n, _ in rows}, key=list(SITES).index)
    nb = len(seen) if bias_per_station else 0

    def z(x):
        s = traj(x)
        out = []
        for name, k in rows:
            r, v, _ = st[name]
            rho, rhod = s[k, :3] - r[k], s[k, 3:] - v[k]
            if "Range" in kinds:
                out.append(np.linalg.norm(rho))
            if "RangeRate" in kinds:
                out.append(rho @ rhod / np.linalg.norm(rho))
        return np.array(out)

    steps = np.array([1e-3, 1e-3, 1e-3, 1e-6, 1e-6, 1e-6])
    H = np.zeros((len(rows) * len(kinds), 6 + nb))
    for j in range(6):
        e = np.zeros(6)
        e[j] = steps[j]
        H[:, j] = (z(x0 + e) - z(x0 - e)) / (2 * steps[j])
    if nb:
        for i, (name, _) in enumerate(rows):
            H[i, 6 + seen.index(name)] = 1.0
    w = np.tile(1.0 / np.asarray(sigma), len(rows))
    lam = (H * w[:, None] ** 2).T @ H
    return np.linalg.inv(lam), len(rows), seen


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("od_example")
    return missionseq.load(EXAMPLE).run(out=out), out


def test_covariances_match_an_independent_computation(run):
    results, out = run
    assert results["status"] == "completed"
    a, e, inc, raan = 24582.0, 0.715238, math.radians(28.5), math.radians(45.0)
    rp, vp = a * (1 - e), math.sqrt(MU * (1 + e) / (a * (1 - e)))
    x_start = np.array([rp * math.cos(raan), rp * math.sin(raan), 0.0,
                        -vp * math.sin(raan) * math.cos(inc), vp * math.cos(raan) * math.cos(inc), vp * math.sin(inc)])
    t_start = _tdb_seconds(2025, 1, 1, 0, 0, 0.0)
    t_end = _tdb_seconds(2025, 1, 1, 12, 0, 0.0)
    times = t_start + 60.0 * np.arange(int(math.floor((t_end - t_start) / 60.0 + 1e-9)) + 1)
    t0 = t_start + 43200.0  # Propagate ... {ElapsedSecs = 43200}: the estimation epoch
    x0 = np.concatenate(kepler_propagate(x_start[:3], x_start[3:], MU, 43200.0))
    cases = {"OneWay": (("RangeRate",), (15e-6,), True), "TwoWay": (("Range", "RangeRate"), (0.010, 1e-6), False)}
    est = {e["estimator"]: e for e in results["estimation"]}
    for name, (kinds, sigma, bias) in cases.items():
        P_ref, n_epochs, seen = _reference_covariance(x0, t0, times, kinds, sigma, bias)
        got = est[name]
        assert got["total_measurements"] == n_epochs * len(kinds)
        assert got["epoch_tdb_seconds_past_j2000"] == pytest.approx(t0, abs=1e-3)
        P = np.array(got["covariance"])
        # agreement in the metric of the reference: whitened difference well below the statistical scale
        L = np.linalg.cholesky(P_ref[:6, :6])
        Li = np.linalg.inv(L)
        diff = Li @ (P - P_ref[:6, :6]) @ Li.T
        assert np.max(np.abs(diff)) < 1e-4, (name, np.max(np.abs(diff)))
        np.testing.assert_allclose(np.sqrt(np.diag(P)), np.sqrt(np.diag(P_ref[:6, :6])), rtol=1e-5)
        if bias:
            biases = {b["station"]: b["sigma"] for b in got["solved_biases"]}
            assert [s + "RR" for s in seen] == list(biases)
            np.testing.assert_allclose(list(biases.values()), np.sqrt(np.diag(P_ref)[6:]), rtol=1e-5)


def test_the_analyze_blocks_sample_the_stored_covariance(run):
    results, out = run
    est = {e["spacecraft"]: e for e in results["estimation"]}
    for a in results["analyses"]:
        sc = a["input"]["spacecraft"]
        np.testing.assert_array_equal(np.array(a["input"]["cov"]), np.array(est[sc]["covariance"]))
        assert a["input"]["epoch_tdb_seconds_past_j2000"] == est[sc]["epoch_tdb_seconds_past_j2000"]
    # the better tracking gives the smaller delta-V dispersion (UT, LC and MC alike)
    delta = {(a["input"]["spacecraft"], a["method"]): a["delta"] for a in results["analyses"]}
    for m in ("UnscentedTransform", "LinearCovariance", "MonteCarlo"):
        assert delta[("SatB", m)] < delta[("SatA", m)]
    report = (out / "od_covariance_estimation.txt").read_text()
    assert report.count("RunCovarianceAnalysis") == 2 and "stored in SatA.OrbitErrorCovariance" in report


def test_lunar_planning_epoch_example_runs(tmp_path):
    """The study's planning-epoch OD (translunar coast, Earth-Moon-Sun point masses): both strategies
    see the same passes, and adding two-way range to the Doppler (without biases) shrinks every σ."""
    path = EXAMPLE.parents[1] / "lunar_cubesat" / "od_lunar_planning.mission"
    results = missionseq.load(path).run(out=tmp_path)
    assert results["status"] == "completed"
    doppler, ranging = results["estimation"]
    assert doppler["solved_biases"] and not ranging["solved_biases"]
    for a, b in zip(doppler["stations"], ranging["stations"]):
        assert a["measurements"]["RangeRate"] == b["measurements"]["Range"] == b["measurements"]["RangeRate"]
        assert [p["epochs"] for p in a["passes"]] == [p["epochs"] for p in b["passes"]]
    assert np.all(np.array(ranging["sigma_position_km"]) < np.array(doppler["sigma_position_km"]))
    assert np.all(np.array(ranging["sigma_velocity_km_s"]) < np.array(doppler["sigma_velocity_km_s"]))
    # the last command's covariance is the one the spacecraft carries on
    # (its ElapsedDays stops count A.1 seconds, as GMAT: they end on the UTC clock time itself)
    assert results["estimation"][-1]["epoch_utc"].startswith("2022-11-17T02:30:00.0000")
