"""Coordinate systems, points and transforms: analytic and independent-library checks."""
from __future__ import annotations

import erfa
import numpy as np
import pytest
from scipy.optimize import brentq

from missionseq.frames.coordinates import (
    MJ2000EC_ROTATION,
    BarycenterSpec,
    CoordinateSystemSpec,
    FrameContext,
    LibrationPointSpec,
    SpacecraftPointSpec,
    axes_rotation,
    libration_point_gamma,
    point_state,
    transform,
)
from missionseq.frames.errors import FrameError
from frames_fake_ephem import D_MOON, MU_E, MU_M

EM_ROT = CoordinateSystemSpec("EarthMoonRot", origin="Earth", axes="ObjectReferenced",
                              primary="Earth", secondary="Luna", x_axis="R", z_axis="N")
SE_ROT = CoordinateSystemSpec("SunEarthRot", origin="Earth", axes="ObjectReferenced",
                              primary="Sun", secondary="Earth", x_axis="R", z_axis="N")
EMB = BarycenterSpec("EMBary", ("Earth", "Luna"))
BARY_ROT = CoordinateSystemSpec("BaryRot", origin="EMBary", axes="ObjectReferenced",
                                primary="Earth", secondary="Luna", x_axis="R", z_axis="N")
POINTS = {"EMBary": EMB, **{f"EM{p}": LibrationPointSpec(f"EM{p}", "Earth", "Luna", p)
                            for p in ("L1", "L2", "L3", "L4", "L5")},
          "SEL2": LibrationPointSpec("SEL2", "Sun", "EMBary", "L2")}
SYSTEMS = {s.name: s for s in (
    EM_ROT, SE_ROT, BARY_ROT,
    CoordinateSystemSpec("LunaMJ2000Eq", "Luna", "MJ2000Eq"),
    CoordinateSystemSpec("L1Ec", "EML1", "MJ2000Ec"),
    CoordinateSystemSpec("VNBLike", "Earth", "ObjectReferenced", "Earth", "Luna", x_axis="V", y_axis="N", z_axis=""),
    CoordinateSystemSpec("MinusFrame", "Luna", "ObjectReferenced", "Earth", "Luna", x_axis="-R", z_axis="-N"),
    CoordinateSystemSpec("SEL2Rot", "SEL2", "ObjectReferenced", "Sun", "EMBary", x_axis="R", z_axis="N"),
)}
T = np.linspace(-4e7, 6e8, 9)


@pytest.fixture
def ctx(fake_ephem):
    return FrameContext(fake_ephem, points=POINTS, systems=SYSTEMS)


def _relerr(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def test_object_referenced_axes_orthonormal_x_along_r(ctx, fake_ephem):
    R, Rd = axes_rotation("EarthMoonRot", T, ctx)
    np.testing.assert_allclose(R @ np.transpose(R, (0, 2, 1)), np.broadcast_to(np.eye(3), R.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)
    r, v = fake_ephem.posvel("Luna", "Earth", T)
    np.testing.assert_allclose(R[:, 0], r / np.linalg.norm(r, axis=1)[:, None], atol=1e-15)
    h = np.cross(r, v)
    np.testing.assert_allclose(R[:, 2], h / np.linalg.norm(h, axis=1)[:, None], atol=1e-15)
    # The Moon itself sits still on +X at its distance in the Earth-Moon rotating frame
    moon = transform(np.concatenate([r, v], axis=1), T, "EarthMJ2000Eq", "EarthMoonRot", ctx)
    np.testing.assert_allclose(moon[:, 0], D_MOON, rtol=1e-13)
    np.testing.assert_allclose(moon[:, 1:], 0.0, atol=1e-9)
    # Rdot R^T is the skew matrix of the rotation rate: |omega| = mean motion
    W = Rd @ np.transpose(R, (0, 2, 1))
    np.testing.assert_allclose(W + np.transpose(W, (0, 2, 1)), 0.0, atol=1e-20)
    n = np.sqrt((MU_E + MU_M) / D_MOON**3)
    np.testing.assert_allclose(W[:, 0, 1], n, rtol=1e-12)


def test_negative_axes_and_v_axis(ctx):
    R1, _ = axes_rotation("EarthMoonRot", T, ctx)
    R2, _ = axes_rotation("MinusFrame", T, ctx)
    np.testing.assert_allclose(R2[:, 0], -R1[:, 0], atol=1e-15)
    np.testing.assert_allclose(R2[:, 2], -R1[:, 2], atol=1e-15)
    np.testing.assert_allclose(R2[:, 1], R1[:, 1], atol=1e-15)  # (-z) x (-x) = z x x
    R3, _ = axes_rotation("VNBLike", T, ctx)
    np.testing.assert_allclose(R3[:, 1], R1[:, 2], atol=1e-15)  # Y = N


def test_invalid_object_referenced_specs():
    with pytest.raises(FrameError):
        CoordinateSystemSpec("bad", axes="ObjectReferenced", x_axis="R", y_axis="V", z_axis="N")
    with pytest.raises(FrameError):
        CoordinateSystemSpec("bad", axes="ObjectReferenced", x_axis="R", y_axis="", z_axis="-R")
    with pytest.raises(FrameError):
        CoordinateSystemSpec("bad", axes="Topocentric")


@pytest.mark.parametrize("cs", ["EarthMoonRot", "SunEarthRot", "BaryRot", "VNBLike", "MinusFrame", "SEL2Rot",
                                "L1Ec", "LunaMJ2000Eq", "EarthMJ2000Ec"])
def test_round_trip(ctx, cs):
    rng = np.random.default_rng(2)
    s = np.column_stack([rng.uniform(-4e5, 4e5, (9, 3)), rng.uniform(-2, 2, (9, 3))])
    there = transform(s, T, "EarthMJ2000Eq", cs, ctx)
    back = transform(there, T, cs, "EarthMJ2000Eq", ctx)
    assert _relerr(back[:, :3], s[:, :3]) < 1e-12
    assert _relerr(back[:, 3:], s[:, 3:]) < 1e-12
    one = transform(s[3], T[3], "EarthMJ2000Eq", cs, ctx)
    np.testing.assert_allclose(one, there[3], rtol=1e-15, atol=1e-12)


# GMAT's zero-acceleration ObjectReferenced rates (exact=False) are exact only when r x a = 0,
# true for the fake Earth-Moon pair but not for Sun-Earth (the Earth wobbles about the EMB)
@pytest.mark.parametrize("cs,exact", [(c, True) for c in ("EarthMoonRot", "SunEarthRot", "SEL2Rot", "L1Ec",
                                                          "EarthFixed")]
                         + [(c, False) for c in ("EarthMoonRot", "SEL2Rot", "L1Ec", "EarthFixed")])
def test_velocity_is_derivative_of_position(fake_ephem, cs, exact):
    ctx = FrameContext(fake_ephem, points=POINTS, systems=SYSTEMS, object_referenced_acceleration=exact)
    # a spacecraft in straight-line inertial motion near the Earth; the transformed velocity
    # must equal the time derivative of the transformed position (fourth-order central difference)
    r0, v0 = np.array([50000.0, -20000.0, 10000.0]), np.array([0.3, 1.1, -0.2])
    # step: the difference's truncation error grows as (omega h)^4, its round-off (positions of
    # 1.5e8 km for Sun-EMB origins, ~1e-7 km each) as 1/h; 20 s for the Earth's rotation, 2000 s
    # for the slow Earth-Moon and Sun-Earth frames keeps both far below the tolerance
    t0, h = 1.0e8, (20.0 if cs == "EarthFixed" else 2000.0)

    def pos(t):
        s = np.concatenate([r0 + v0 * (t - t0), v0])
        return transform(s, t, "EarthMJ2000Eq", cs, ctx)[:3]

    fd = (-pos(t0 + 2 * h) + 8 * pos(t0 + h) - 8 * pos(t0 - h) + pos(t0 - 2 * h)) / (12 * h)
    v = transform(np.concatenate([r0, v0]), t0, "EarthMJ2000Eq", cs, ctx)[3:]
    np.testing.assert_allclose(v, fd, rtol=0, atol=1e-9 * max(1.0, np.linalg.norm(v)))


def test_object_referenced_rates_with_acceleration_option(fake_ephem):
    # V axis: GMAT neglects the acceleration (dV/dt = 0); with the option the rates are exact
    ctx = FrameContext(fake_ephem, points=POINTS, systems=SYSTEMS, object_referenced_acceleration=True)
    t0, h = 2.0e7, 30.0
    R = lambda t: axes_rotation("VNBLike", np.array([t]), ctx)[0][0]  # noqa: E731
    fd = (R(t0 + h) - R(t0 - h)) / (2 * h)
    np.testing.assert_allclose(axes_rotation("VNBLike", np.array([t0]), ctx)[1][0], fd, atol=1e-13)


def _cr3bp_collinear(mu):
    """Independent CR3BP solution: roots of dU/dx on the x axis, barycentric units."""
    f = lambda x: x - (1 - mu) * (x + mu) / abs(x + mu) ** 3 - mu * (x - 1 + mu) / abs(x - 1 + mu) ** 3  # noqa: E731
    eps = 1e-9
    return (brentq(f, -mu + eps, 1 - mu - eps), brentq(f, 1 - mu + eps, 2.0), brentq(f, -2.0, -mu - eps))


def test_libration_points_against_cr3bp(ctx):
    mu = MU_M / (MU_E + MU_M)
    x1, x2, x3 = _cr3bp_collinear(mu)
    assert mu == pytest.approx(0.01215, abs=1e-5)
    assert x1 == pytest.approx(0.8369, abs=2e-4)  # textbook Earth-Moon L1 (Szebehely)
    t = T[:4]
    for name, x in (("EML1", x1), ("EML2", x2), ("EML3", x3)):
        s = transform(np.zeros(6), t, CoordinateSystemSpec("o", name), "BaryRot", ctx)
        np.testing.assert_allclose(s[:, 0] / D_MOON, x, atol=1e-9)
        np.testing.assert_allclose(s[:, 1:3], 0.0, atol=1e-6)
        np.testing.assert_allclose(s[:, 3:], 0.0, atol=1e-10)  # co-rotating (circular); FD acceleration noise
    assert libration_point_gamma(mu, "L1") == pytest.approx(1 - mu - x1, abs=1e-9)
    for name, sign in (("EML4", 1), ("EML5", -1)):
        s = transform(np.zeros(6), t, CoordinateSystemSpec("o", name), "EarthMoonRot", ctx)
        np.testing.assert_allclose(s[:, 0], D_MOON / 2, rtol=1e-12)
        np.testing.assert_allclose(s[:, 1], sign * D_MOON * np.sqrt(3) / 2, rtol=1e-12)
        np.testing.assert_allclose(s[:, 3:], 0.0, atol=1e-10)
        # equilateral: equal distance to the Moon
        moon = point_state(ctx, "Luna", t, name)
        np.testing.assert_allclose(np.linalg.norm(moon[:, :3], axis=1), D_MOON, rtol=1e-12)


def test_barycenter_matches_gm_weighting(ctx, fake_ephem):
    r, v = fake_ephem.posvel("EarthMoonBarycenter", "Sun", T)
    s = point_state(ctx, "EMBary", T, "Sun")
    np.testing.assert_allclose(s[:, :3], r, rtol=1e-13)
    np.testing.assert_allclose(s[:, 3:], v, rtol=1e-12)


def test_spacecraft_as_origin(fake_ephem):
    sc = np.array([7000.0, 100.0, -50.0, 0.1, 7.5, 1.0])
    ctx = FrameContext(fake_ephem, points={"Sat": SpacecraftPointSpec("Sat")},
                       systems={"SatEq": CoordinateSystemSpec("SatEq", "Sat")},
                       spacecraft={"Sat": lambda t: ("Earth", np.tile(sc, (np.size(t), 1)))})
    np.testing.assert_allclose(transform(sc, 0.0, "EarthMJ2000Eq", "SatEq", ctx), 0.0, atol=1e-12)
    moon = np.concatenate(fake_ephem.posvel("Luna", "Earth", np.array([0.0])), axis=1)[0]
    np.testing.assert_allclose(transform(moon, 0.0, "EarthMJ2000Eq", "SatEq", ctx), moon - sc, rtol=1e-13)


def test_chain_consistency(ctx):
    rng = np.random.default_rng(9)
    s = np.column_stack([rng.uniform(-4e5, 4e5, (9, 3)), rng.uniform(-2, 2, (9, 3))])
    names = ["EarthMJ2000Eq", "EarthMoonRot", "L1Ec", "SunEarthRot", "EarthFixed", "SEL2Rot", "LunaMJ2000Eq"]
    for a in names:
        for b in names:
            for c in ("EarthMoonRot", "EarthFixed", "SEL2Rot"):
                direct = transform(s, T, a, c, ctx)
                via = transform(transform(s, T, a, b, ctx), T, b, c, ctx)
                assert _relerr(via[:, :3], direct[:, :3]) < 1e-12, (a, b, c)
                assert _relerr(via[:, 3:], direct[:, 3:]) < 1e-11, (a, b, c)


def test_mj2000ec_obliquity_is_gmat_iau1976():
    eps = np.arccos(MJ2000EC_ROTATION[1, 1])
    assert np.degrees(eps) == pytest.approx(23.43929111, abs=1e-8)
    # GMAT's value is the IAU 1976 mean obliquity at J2000 (84381.448 arcsec), i.e. erfa.obl80
    assert eps == pytest.approx(erfa.obl80(2451545.0, 0.0), abs=1e-10)  # GMAT rounds to 1e-8 deg
    # the ecliptic pole in equatorial coordinates is (0, -sin eps, cos eps)
    np.testing.assert_allclose(MJ2000EC_ROTATION.T @ [0, 0, 1], [0, -np.sin(eps), np.cos(eps)], atol=1e-15)


def test_errors(ctx):
    with pytest.raises(FrameError):
        transform(np.ones(6), 0.0, "EarthMJ2000Eq", "NoSuchCS", ctx)
    with pytest.raises(FrameError):
        transform(np.ones(6), 0.0, "EarthMJ2000Eq", CoordinateSystemSpec("x", "EML1", "BodyFixed"), ctx)
    with pytest.raises(FrameError):
        LibrationPointSpec("L", "Earth", "Earth", "L1")
    with pytest.raises(FrameError):
        LibrationPointSpec("L", "Earth", "Luna", "L6")
