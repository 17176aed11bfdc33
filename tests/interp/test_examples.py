"""The foundation's examples against outside truth (vis-viva and an independent element conversion)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import missionseq

EXAMPLES = Path(__file__).resolve().parents[2] / "missions" / "examples"
MU_EARTH = 398600.4415  # GMAT's value, km^3/s^2


def _rows(path: Path) -> tuple[list[str], list[list[str]]]:
    lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    header = lines[0].split()
    return header, [ln.split() for ln in lines[1:]]


def test_hohmann_reaches_apoapsis_at_the_analytic_radius(tmp_path):
    results = missionseq.load(EXAMPLES / "hohmann.mission").run(out=tmp_path)
    assert results["status"] == "completed"
    header, rows = _rows(tmp_path / "hohmann.txt")
    # Gregorian epochs take four columns: '01 Jan 2025 17:19:38.154'
    rmag_at_apoapsis = float(rows[1][-1])
    assert abs(rmag_at_apoapsis - 42164.0) < 1e-6
    # vis-viva burns, computed independently here
    r1, r2 = 7000.0, 42164.0
    a = (r1 + r2) / 2
    dv1 = math.sqrt(MU_EARTH * (2 / r1 - 1 / a)) - math.sqrt(MU_EARTH / r1)
    assert results["variables"]["DV1"] == pytest.approx(dv1, rel=1e-14)
    # after the circularisation the orbit is circular at R2
    assert float(rows[2][-2]) < 1e-9
    assert float(rows[2][-1]) == pytest.approx(42164.0, abs=1e-5)
    # the coast took half the transfer period (Kepler's third law)
    half_period = math.pi * math.sqrt(a**3 / MU_EARTH)
    sc = results["spacecraft"]["Sat"]
    start = 789_004_869.184  # 01 Jan 2025 12:00:00 UTC in TDB seconds past J2000 (69.184 s TT-UTC + TDB-TT)
    assert sc["epoch_tdb_seconds_past_j2000"] - start == pytest.approx(half_period + 86400.0, abs=2e-3)


def _independent_elements(r: np.ndarray, v: np.ndarray, mu: float) -> dict[str, float]:
    """Textbook RV->COE (Vallado, Fundamentals of Astrodynamics, Algorithm 9), written independently."""
    h = np.cross(r, v)
    n = np.cross([0.0, 0.0, 1.0], h)
    rm, vm = np.linalg.norm(r), np.linalg.norm(v)
    e_vec = ((vm**2 - mu / rm) * r - np.dot(r, v) * v) / mu
    e = np.linalg.norm(e_vec)
    energy = vm**2 / 2 - mu / rm
    a = -mu / (2 * energy)
    inc = math.degrees(math.acos(h[2] / np.linalg.norm(h)))
    raan = math.degrees(math.acos(n[0] / np.linalg.norm(n)))
    if n[1] < 0:
        raan = 360 - raan
    aop = math.degrees(math.acos(np.dot(n, e_vec) / (np.linalg.norm(n) * e)))
    if e_vec[2] < 0:
        aop = 360 - aop
    ta = math.degrees(math.acos(np.clip(np.dot(e_vec, r) / (e * rm), -1, 1)))
    if np.dot(r, v) < 0:
        ta = 360 - ta
    return {"SMA": a, "ECC": e, "INC": inc, "RAAN": raan, "AOP": aop, "TA": ta,
            "RadPer": a * (1 - e), "RadApo": a * (1 + e), "OrbitPeriod": 2 * math.pi * math.sqrt(a**3 / mu)}


def test_keplerian_report_matches_an_independent_conversion(tmp_path):
    missionseq.load(EXAMPLES / "keplerian_report.mission").run(out=tmp_path)
    header, rows = _rows(tmp_path / "elements.txt")
    assert len(rows) == 6
    names = [h.split(".")[-1] for h in header]
    for row in rows:
        vals = dict(zip(names, map(float, row)))
        r = np.array([vals["X"], vals["Y"], vals["Z"]])
        v = np.array([vals["VX"], vals["VY"], vals["VZ"]])
        truth = _independent_elements(r, v, MU_EARTH)
        for k, expected in truth.items():
            assert vals[k] == pytest.approx(expected, rel=1e-9), k
