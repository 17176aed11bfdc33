"""Body orientation against erfa, DE421 librations and the Earth's rotation rate."""
from __future__ import annotations

import erfa
import numpy as np
import pytest

from missionseq.frames.coordinates import FrameContext, point_state, transform
from missionseq.frames.coordinates import BarycenterSpec
from missionseq.frames.orientation import (
    _r1,
    _r3,
    earth_fixed_rotation,
    iau_body_rotation,
    moon_fixed_rotation,
)
from missionseq.time import from_tdb, tdb_minus_tt

T = np.array([-3.0e8, 0.0, 3.1e8, 7.0e8])
ASEC = np.pi / 180 / 3600


def _angle(A, B):
    return np.arccos(np.clip((np.trace(A @ np.swapaxes(B, -1, -2), axis1=-2, axis2=-1) - 1) / 2, -1, 1))


def test_earth_fixed_matches_erfa_c2t06a():
    R, Rd = earth_fixed_rotation(T)
    tt = T - tdb_minus_tt(T)
    utc = from_tdb(T, "UTCModJulian")
    ref = erfa.c2t06a(2451545.0, tt / 86400.0, 2430000.0, utc, 0.0, 0.0)
    assert np.max(_angle(R, ref)) < 1e-11  # rad (UT1 = UTC, xp = yp = 0)
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-15)


def test_earth_rotation_rate_and_equator_point():
    R, Rd = earth_fixed_rotation(T)
    W = Rd @ np.swapaxes(R, 1, 2)
    # sidereal rotation rate about the body-fixed z axis: IERS 7.292115146706979e-5 rad/s
    # (precession adds ~1e-11 relative)
    np.testing.assert_allclose(W[:, 0, 1], 7.292115146706979e-5, rtol=1e-9)
    assert np.max(np.abs(W[:, :2, 2])) < 1e-10
    # a point fixed on the equator at Greenwich moves at omega R in inertial space
    Re = 6378.1363
    r_bf, v_bf = np.array([Re, 0, 0]), np.zeros(3)
    r_i = np.einsum("kji,j->ki", R, r_bf)
    v_i = np.einsum("kji,kj->ki", R, v_bf - np.einsum("kij,kj->ki", Rd, r_i))
    np.testing.assert_allclose(np.linalg.norm(v_i, axis=1), 7.292115e-5 * Re, rtol=1e-7)
    # and its inertial longitude is the Earth rotation angle (CIO based, no polar motion)
    era = erfa.era00(2430000.0, from_tdb(T, "UTCModJulian"))
    c2i = erfa.c2i06a(2451545.0, (T - tdb_minus_tt(T)) / 86400.0)
    r_cirs = np.einsum("kij,kj->ki", c2i, r_i)
    np.testing.assert_allclose(np.arctan2(r_cirs[:, 1], r_cirs[:, 0]) % (2 * np.pi), era % (2 * np.pi), atol=1e-9)


def test_earth_fixed_rate_is_derivative():
    t0, h = 1.23e8, 1.0
    Rp, _ = earth_fixed_rotation(t0 + h)
    Rm, _ = earth_fixed_rotation(t0 - h)
    _, Rd = earth_fixed_rotation(t0)
    np.testing.assert_allclose(Rd, (Rp - Rm) / (2 * h), atol=1e-13)


@pytest.fixture(scope="module")
def de421():
    from missionseq.ephem import DE421Ephemeris

    return DE421Ephemeris()


def test_moon_pa_frame_vs_iau2009(de421):
    Rpa, Rdpa = moon_fixed_rotation(T, de421, "DE")
    Rme_iau, Rd_iau = moon_fixed_rotation(T, model="IAU2009")
    # PA and mean-Earth frames differ by ~ 0.03 deg; with DE421's PA->ME rotation
    # (NAIF moon_080317.tf: 67.92", 78.56", 0.30" about z, y, x) the IAU 2009 model agrees with
    # DE421's mean-Earth frame to its stated accuracy (~150 m at the surface, ~18")
    def r2(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])

    M = _r1(np.array(-0.30 * ASEC)) @ r2(-78.56 * ASEC) @ _r3(np.array(-67.92 * ASEC))
    raw = _angle(Rpa, Rme_iau) / ASEC
    me = _angle(M @ Rpa, Rme_iau) / ASEC
    assert np.all((raw > 80) & (raw < 130))
    assert np.all(me < 20)
    # rotation rates: lunar sidereal rate about z, both models
    for R, Rd in ((Rpa, Rdpa), (Rme_iau, Rd_iau)):
        W = Rd @ np.swapaxes(R, 1, 2)
        np.testing.assert_allclose(W[:, 0, 1], 2 * np.pi / (27.321661 * 86400), rtol=2e-3)


def test_moon_rates_are_derivatives(de421):
    t0, h = 2.0e8, 10.0
    for model in ("DE", "IAU2009"):
        Rp, _ = moon_fixed_rotation(t0 + h, de421, model)
        Rm, _ = moon_fixed_rotation(t0 - h, de421, model)
        _, Rd = moon_fixed_rotation(t0, de421, model)
        np.testing.assert_allclose(Rd, (Rp - Rm) / (2 * h), atol=1e-14)


def test_iau_body_rotation_pole():
    # Mars pole direction: the body z axis in ICRF equals (alpha0, delta0) of GMAT's parameters
    R, _ = iau_body_rotation("Mars", 0.0)
    a, d = np.radians(317.68143), np.radians(52.88650)
    np.testing.assert_allclose(R[2], [np.cos(d) * np.cos(a), np.cos(d) * np.sin(a), np.sin(d)], atol=1e-15)


def test_barycenter_vs_de421_emb(de421):
    # GMAT's Earth/Moon GM ratio (398600.4415 / 4902.8005821478 = 81.3005618) differs from DE421's
    # EMRAT (81.3005691, the DE421 header constant): the GM-weighted barycentre is displaced from
    # DE421's Earth-Moon barycentre along the Earth-Moon line by |delta f| * |r_EM| (~0.4 m)
    import de421 as de421_data
    from jplephem import Ephemeris

    emrat = Ephemeris(de421_data).EMRAT
    ctx = FrameContext(de421, points={"EMB": BarycenterSpec("EMB", ("Earth", "Luna"))})
    s = point_state(ctx, "EMB", T, "Sun")
    r, v = de421.posvel("EarthMoonBarycenter", "Sun", T)
    rem, vem = de421.posvel("Luna", "Earth", T)
    df = 1 / (1 + emrat) - 1 / (1 + ctx.mu["Earth"] / ctx.mu["Luna"])
    np.testing.assert_allclose(s[:, :3] - r, -df * rem, rtol=1e-3, atol=5e-8)  # 1 AU round-off
    assert np.all(np.linalg.norm(s[:, :3] - r, axis=1) < 1e-3)  # under a metre
    np.testing.assert_allclose(s[:, 3:], v - df * vem, atol=1e-12)


def test_lunafixed_round_trip_with_de421(de421):
    from missionseq.frames.coordinates import CoordinateSystemSpec

    ctx = FrameContext(de421, systems={"LunaFixed": CoordinateSystemSpec("LunaFixed", "Luna", "BodyFixed")})
    s = np.array([1800.0, 200.0, -300.0, 0.1, 1.6, 0.2])
    there = transform(s, T, "LunaFixed", "EarthMJ2000Eq", ctx)
    back = transform(there, T, "EarthMJ2000Eq", "LunaFixed", ctx)
    np.testing.assert_allclose(back, np.tile(s, (T.size, 1)), rtol=1e-12, atol=1e-9)
