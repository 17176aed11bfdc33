"""Tests of the SRP kernel and the conical shadow function."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from missionseq.kernels.srp import (
    AU_KM,
    FLUX_W_M2,
    SUN_RADIUS_KM,
    conical_shadow_fraction,
    srp_accel,
)

R_EARTH = 6378.1363
R_MOON = 1738.2


def _srp(r, cr=1.8, area=1.0, mass=850.0, flux=FLUX_W_M2, au=AU_KM, nu=1.0, partials=True):
    a = np.zeros(3)
    G = np.zeros((3, 3))
    srp_accel(np.asarray(r, float), cr, area, mass, flux, au, nu, a, G, partials)
    return a, G


def test_magnitude_at_1au_is_flux_over_c():
    d = np.array([0.6, -0.64, 0.48]) * AU_KM  # |d| = 1 AU
    a, _ = _srp(d, cr=1.8, area=1.0, mass=850.0)
    P = 1367.0 / 299792458.0  # N/m^2 = 4.56e-6
    expected = 1.8 * P * 1.0 / 850.0 / 1000.0  # km/s^2
    assert np.linalg.norm(a) == pytest.approx(expected, rel=1e-14)
    assert P == pytest.approx(4.5598e-6, rel=1e-4)
    np.testing.assert_allclose(a / np.linalg.norm(a), d / np.linalg.norm(d), rtol=0, atol=1e-15)
    # inverse square law, linear in nu, Cr, area; inverse in mass
    a2, _ = _srp(2.0 * d, cr=0.9, area=3.0, mass=425.0, nu=0.5)
    assert np.linalg.norm(a2) == pytest.approx(expected / 4.0 * 0.5 * 0.5 * 3.0 * 2.0, rel=1e-14)
    a0, _ = _srp(d, nu=0.0)
    assert np.all(a0 == 0.0)


def test_partials_vs_finite_differences():
    r = np.array([1.2e8, -8.0e7, 3.0e7])
    _, G = _srp(r)
    h = 1.0e3
    fd = np.empty((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd[:, j] = (_srp(r + e, partials=False)[0] - _srp(r - e, partials=False)[0]) / (2 * h)
    np.testing.assert_allclose(G, fd, rtol=0, atol=1e-8 * np.abs(G).max())
    assert abs(np.trace(G)) < 1e-12 * np.abs(G).max()  # 1/r^2 field is harmonic


SUN = np.array([AU_KM, 0.0, 0.0])
EARTH = np.zeros(3)


def test_full_sun_and_umbra():
    # sunward side, far off-axis, and far behind but well off the shadow axis: full sun
    for r in ([7000.0, 0.0, 0.0], [0.0, 42164.0, 0.0], [-42164.0, 30000.0, 0.0], [-4.0e5, 0.0, 3.0e4]):
        assert conical_shadow_fraction(np.array(r), SUN, EARTH, SUN_RADIUS_KM, R_EARTH) == 1.0
    # directly behind the Earth at LEO and GEO distance: umbra
    for r in ([-7000.0, 0.0, 0.0], [-42164.0, 0.0, 0.0], [-7000.0, 1000.0, -800.0]):
        assert conical_shadow_fraction(np.array(r), SUN, EARTH, SUN_RADIUS_KM, R_EARTH) == 0.0
    # inside the body
    assert conical_shadow_fraction(np.array([-100.0, 0, 0]), SUN, EARTH, SUN_RADIUS_KM, R_EARTH) == 0.0


def test_penumbra_monotonic_across_the_shadow_edge():
    # at GEO distance behind the Earth, move outward across the penumbra
    zs = np.linspace(5000.0, 8000.0, 301)
    nus = np.array(
        [conical_shadow_fraction(np.array([-42164.0, 0.0, z]), SUN, EARTH, SUN_RADIUS_KM, R_EARTH) for z in zs]
    )
    assert nus[0] == 0.0 and nus[-1] == 1.0
    assert np.all(np.diff(nus) >= 0.0)
    inside = (nus > 0.0) & (nus < 1.0)
    assert inside.sum() > 20  # a real penumbra of finite width
    assert np.all(np.diff(nus[inside]) > 0.0)


def _independent_visible_fraction(a, b, c):
    """1 - overlap(disk radius a at 0, disk radius b at distance c) / (pi a^2), by quadrature."""

    def chord(x):
        half = math.sqrt(max(0.0, a * a - x * x))
        dy2 = b * b - (x - c) ** 2
        if dy2 <= 0.0:
            return 0.0
        return 2.0 * min(half, math.sqrt(dy2))

    lo, hi = max(-a, c - b), min(a, c + b)
    if hi <= lo:
        return 1.0
    area, _ = quad(chord, lo, hi, epsabs=0.0, epsrel=1e-13, limit=200)
    return 1.0 - area / (math.pi * a * a)


@pytest.mark.parametrize("z", [6200.0, 6300.0, 6378.0, 6450.0, 6550.0])
def test_penumbra_against_independent_overlap_area(z):
    r_sc = np.array([-42164.0, 0.0, z])
    nu = conical_shadow_fraction(r_sc, SUN, EARTH, SUN_RADIUS_KM, R_EARTH)
    s = SUN - r_sc
    o = EARTH - r_sc
    a = math.asin(SUN_RADIUS_KM / np.linalg.norm(s))
    b = math.asin(R_EARTH / np.linalg.norm(o))
    c = math.acos(s @ o / (np.linalg.norm(s) * np.linalg.norm(o)))
    ref = _independent_visible_fraction(a, b, c)
    assert 0.0 < ref < 1.0  # the point is in the penumbra
    assert nu == pytest.approx(ref, abs=1e-9)


def test_annular_eclipse_by_small_distant_body():
    # Moon-sized body on the Sun line, far from the spacecraft: annular fraction 1 - (b/a)^2
    moon = np.array([-1.0e6, 0.0, 0.0])
    r_sc = np.array([-1.0e6 - 4.0e5, 0.0, 0.0])
    nu = conical_shadow_fraction(r_sc, SUN, moon, SUN_RADIUS_KM, R_MOON)
    a = math.asin(SUN_RADIUS_KM / np.linalg.norm(SUN - r_sc))
    b = math.asin(R_MOON / 4.0e5)
    assert b < a
    assert nu == pytest.approx(1.0 - (b / a) ** 2, rel=1e-14)
    assert nu == pytest.approx(_independent_visible_fraction(a, b, 0.0), abs=1e-9)
