"""Tests of the tabulated Earth and Moon orientation kernels against erfa and jplephem."""

from __future__ import annotations

import de421
import erfa
import numpy as np
import pytest
from jplephem.ephem import Ephemeris
from scipy.spatial.transform import Rotation

from missionseq.ephem import DE421Ephemeris
from missionseq.frames import earth_fixed_rotation
from missionseq.kernels.orientation import EarthOrientationTable, MoonOrientationTable

DAY = 86400.0


def _angle(R1, R2):
    """Rotation angle (rad) of R1 R2^T."""
    D = R1 @ R2.T
    return float(np.arccos(np.clip((np.trace(D) - 1.0) / 2.0, -1.0, 1.0))) if np.trace(D) < 2.999 else float(
        np.linalg.norm([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]]) / 2.0
    )


def _erfa_c2t(t_tdb):
    """Independent chain: TDB -> TT (erfa.dtdb) -> TAI -> UTC (erfa.dat) -> c2t06a, UT1 = UTC.

    UT1 is taken as the uniform scale TAI - (TAI - UTC) (erfa's quasi-JD UTC stretches the
    leap-second day and is not a uniform UT1).
    """
    tt2 = t_tdb / DAY
    for _ in range(3):  # TDB - TT as a function of TT
        dt = erfa.dtdb(2451545.0, tt2, 0.0, 0.0, 0.0, 0.0)
        tt2 = (t_tdb - dt) / DAY
    tai2 = tt2 - 32.184 / DAY
    utc1, utc2 = erfa.taiutc(2451545.0, tai2)
    iy, im, iday, fd = erfa.jd2cal(utc1, utc2)
    dat = erfa.dat(iy, im, iday, fd)
    return erfa.c2t06a(2451545.0, tt2, 2451545.0, tai2 - dat / DAY, 0.0, 0.0)


@pytest.fixture(scope="module")
def earth_2016():
    # spans the leap second of 2017-01-01 (TDB ~ 5.367e8 s)
    t_leap = (57754.0 - 51544.5) * DAY + 69.184
    return EarthOrientationTable.build(t_leap - 30 * DAY, t_leap + 30 * DAY), t_leap


def test_earth_vs_erfa_random_epochs(earth_2016):
    table, t_leap = earth_2016
    assert list(table.tt_minus_utc) == [68.184, 69.184]
    assert abs(table.leap_t[1] - t_leap) < 0.01
    rng = np.random.default_rng(7)
    ts = np.concatenate([rng.uniform(table.t_start, table.t_end, 150), [table.t_start, table.t_end]])
    worst = 0.0
    for t in ts:
        if abs(t - t_leap) < 2.0:
            continue  # the leap second itself (UTC ambiguous)
        R, _ = table.rotation(t)
        worst = max(worst, _angle(R, _erfa_c2t(t)))
    assert worst < 1e-10


def test_earth_rate_vs_finite_difference(earth_2016):
    table, _ = earth_2016
    for t in np.linspace(table.t_start + DAY, table.t_start + 20 * DAY, 7):
        R, Rd = table.rotation(t)
        # h = 10 s: truncation ~ w^3 h^2 / 6 = 7e-12, rounding of t (~1e-7 s) ~ 1e-12
        h = 10.0
        fd = (table.rotation(t + h)[0] - table.rotation(t - h)[0]) / (2 * h)
        assert np.abs(Rd - fd).max() < 2e-11
        _, Rd_frames = earth_fixed_rotation(t)
        assert np.abs(Rd - Rd_frames).max() < 1e-13
        # orthogonality and R^T Rdot skew (angular velocity ~ 7.292e-5 rad/s about z)
        assert np.abs(R @ R.T - np.eye(3)).max() < 1e-13
        W = R.T @ Rd  # not skew in general; R Rd^T is
        w = R @ Rd.T
        assert np.abs(w + w.T).max() < 1e-15
        assert np.linalg.norm(W) == pytest.approx(np.sqrt(2) * 7.2921158e-5, rel=1e-6)


def test_earth_rotation_jumps_one_second_at_leap(earth_2016):
    table, t_leap = earth_2016
    Rb, _ = table.rotation(t_leap - 0.5)
    Ra, _ = table.rotation(t_leap + 0.5)
    # UT1 = UTC steps back by 1 s: over 1 s of TDB the rotation advances ~0 instead of ~7.29e-5 rad
    assert _angle(Ra, Rb) < 1e-8


@pytest.mark.parametrize("t_start", [-3.0e8, 7.5e8])
def test_moon_vs_jplephem_librations(t_start):
    span = 60 * DAY
    table = MoonOrientationTable.build(t_start, t_start + span, DE421Ephemeris())
    eph = Ephemeris(de421)
    rng = np.random.default_rng(3)
    for t in rng.uniform(t_start, t_start + span, 40):
        jd = t / DAY  # two-part JD 2451545.0 + jd keeps the epoch's precision
        ang = eph.position("librations", 2451545.0, jd).ravel()
        ref = Rotation.from_euler("ZXZ", ang).as_matrix().T  # R3(psi) R1(theta) R3(phi)
        R, Rd = table.rotation(t)
        # psi ~ 2e4 rad carries ~4e-12 rad of rounding in the DE421 coefficients themselves
        assert np.abs(R - ref).max() < 2e-11
        h = 100.0  # truncation ~ w^3 h^2 / 6 = 3e-14; angle rounding 4e-12 / (2 h) = 2e-14
        angp = eph.position("librations", 2451545.0, jd + h / DAY).ravel()
        angm = eph.position("librations", 2451545.0, jd - h / DAY).ravel()
        fd = (Rotation.from_euler("ZXZ", angp).as_matrix().T - Rotation.from_euler("ZXZ", angm).as_matrix().T) / (2 * h)
        assert np.abs(Rd - fd).max() < 1e-13
        # the PA frame spins at ~2.66e-6 rad/s (27.32-day period)
        w = R @ Rd.T
        assert np.linalg.norm(w) / np.sqrt(2) == pytest.approx(2.0 * np.pi / (27.3217 * DAY), rel=0.05)


@pytest.mark.parametrize("body", ["Mars", "Venus", "Jupiter"])
def test_iau_table_matches_the_frames_iau_rotation(body):
    """The kernel's IAU table (Chebyshev Euler angles) against the frames package's
    ``iau_body_rotation`` (GMAT's linear IAU parameters, computed directly)."""
    from missionseq.frames.orientation import GMAT_IAU_ORIENTATION, iau_body_rotation
    from missionseq.kernels.orientation import IAUOrientationTable

    t0, t1 = 3.0e8, 3.0e8 + 400 * 86400.0
    tab = IAUOrientationTable.build(GMAT_IAU_ORIENTATION[body], t0, t1)
    w0, w1 = GMAT_IAU_ORIENTATION[body][4:]
    for t in np.linspace(t0, t1, 23):
        R, Rd = tab.rotation(t)
        R2, Rd2 = iau_body_rotation(body, t)
        # both round the prime meridian W (1e6 deg and more, in rad) differently: a few ulps of W
        tol = 10.0 * np.finfo(float).eps * abs(np.radians(w0 + w1 * t / 86400.0))
        assert np.abs(R - R2).max() < tol
        assert np.abs(Rd - Rd2).max() < tol * np.abs(Rd2).max()  # the same rounding, times the spin rate
