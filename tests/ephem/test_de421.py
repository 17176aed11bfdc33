"""DE421 provider and its re-tabulated tables against jplephem's own evaluation."""
from __future__ import annotations

import numpy as np
import pytest

from missionseq.ephem import BODIES, EphemerisRangeError, UnknownBodyError, GMAT_BODY_CONSTANTS
from missionseq.time import to_tdb

SERIES = {"Sun": "sun", "Mercury": "mercury", "Venus": "venus", "EarthMoonBarycenter": "earthmoon",
          "Mars": "mars", "Jupiter": "jupiter", "Saturn": "saturn", "Uranus": "uranus",
          "Neptune": "neptune", "Pluto": "pluto"}
CENTERS = ("Earth", "Luna", "Sun", "SolarSystemBarycenter")


def jpl_ssb(jpl, body, jd, frac):
    """Barycentric position [km] and velocity [km/s] straight from jplephem (truth)."""
    if body == "SolarSystemBarycenter":
        z = np.zeros((jd.size, 3))
        return z, z
    if body in SERIES:
        p, v = jpl.position_and_velocity(SERIES[body], jd, frac)
        return p.T, v.T / 86400.0
    pe, ve = jpl.position_and_velocity("earthmoon", jd, frac)
    pm, vm = jpl.position_and_velocity("moon", jd, frac)
    share = -jpl.earth_share if body == "Earth" else jpl.moon_share
    return (pe + share * pm).T, (ve + share * vm).T / 86400.0


_NEAR = ("Earth", "Luna", "EarthMoonBarycenter")
EPS = np.finfo(float).eps


def jpl_rel(jpl, body, center, jd, frac):
    """Truth for body wrt center and the magnitude its float round-off scales with [km]."""
    if body in _NEAR and center in _NEAR:
        # both on the Earth-Moon line: a multiple of the geocentric Moon series (no SSB subtraction)
        k = {"Earth": 0.0, "Luna": 1.0, "EarthMoonBarycenter": jpl.earth_share}
        p, v = jpl.position_and_velocity("moon", jd, frac)
        w = k[body] - k[center]
        return w * p.T, w * v.T / 86400.0, np.linalg.norm(p.T, axis=1)
    rb, vb = jpl_ssb(jpl, body, jd, frac)
    rc, vc = jpl_ssb(jpl, center, jd, frac)
    return rb - rc, vb - vc, np.linalg.norm(rb, axis=1) + np.linalg.norm(rc, axis=1)


def assert_close(r, v, truth, body):
    """< 1 mm and < 1e-9 km/s, except where float64 itself cannot hold a millimetre (outer
    planets at 3e9 km have a 5e-7 km ulp): there a few ulp of the operands."""
    rj, vj, mag = truth
    err = np.abs(r - rj).max(axis=1)
    assert np.all(err <= np.maximum(1e-6, 8 * EPS * mag)), (body, err.max())
    assert np.all(err <= 1e-9 + 8 * EPS * mag), (body, err.max())
    assert np.max(np.abs(v - vj)) < 1e-9, body


@pytest.mark.parametrize("center", CENTERS)
def test_direct_posvel_equals_jplephem(de421, jpl, center, lattice):
    t, jd, frac = lattice(de421, 1000, seed=11)
    for body in BODIES:
        r, v = de421.posvel(body, center, t)
        assert_close(r, v, jpl_rel(jpl, body, center, jd, frac), body)


@pytest.mark.parametrize("center", CENTERS)
def test_table_equals_jplephem_for_every_body(de421, jpl, center, lattice):
    # a 2-year window (a mission-sized table) plus a few long tables
    lo = (to_tdb("01 Jan 2019 00:00:00.000", "TDBGregorian") - de421.span_tdb[0]) / 86400.0
    t, jd, frac = lattice(de421, 3000, seed=12, lo_day=lo, hi_day=lo + 730.0)
    table = de421.table(BODIES, center, float(t.min()), float(t.max()))
    assert table.seg_len == 4 * 86400.0 or center == "SolarSystemBarycenter"
    for body in BODIES:
        r, v = table.posvel(body, t)
        assert_close(r, v, jpl_rel(jpl, body, center, jd, frac), body)


def test_geocentric_moon_table_to_round_off(de421, jpl, lattice):
    t, jd, frac = lattice(de421, 5000, seed=13)
    table = de421.table(["Luna", "Sun"], "Earth", float(t.min()), float(t.max()))
    r, v = table.posvel("Luna", t)
    rj, vj, _ = jpl_rel(jpl, "Luna", "Earth", jd, frac)
    assert np.max(np.abs(r - rj)) < 1e-9       # 1 micrometre
    assert np.max(np.abs(v - vj)) < 1e-14


def test_table_equals_direct_at_arbitrary_epochs(de421):
    rng = np.random.default_rng(14)
    t0 = to_tdb("01 Jan 2019 00:00:00.000", "TDBGregorian")
    t = t0 + rng.uniform(0, 30 * 86400.0, 4000)
    table = de421.table(["Sun", "Luna", "Jupiter", "Venus"], "Earth", t0, t0 + 30 * 86400.0)
    for body in table.bodies:
        r, v = table.posvel(body, t)
        rd, vd = de421.posvel(body, "Earth", t)
        assert np.max(np.abs(r - rd)) < 1e-6 and np.max(np.abs(v - vd)) < 1e-12


def test_direct_agrees_with_jplephem_two_float_date_to_its_time_resolution(de421, jpl):
    """At arbitrary epochs jplephem rounds (jd - jalpha) + frac to ~6e-12 day (0.5 us), so the
    two differ by at most |v| * 1 us; the single-float JD (the anti-pattern) is ~100x worse."""
    rng = np.random.default_rng(15)
    t = rng.uniform(-3.0e9, 3.0e9, 2000)
    jd0 = 2451545.0 + np.floor(t / 86400.0)
    frac = (t - np.floor(t / 86400.0) * 86400.0) / 86400.0
    r, v = de421.posvel("EarthMoonBarycenter", "SolarSystemBarycenter", t)
    rj, _ = jpl_ssb(jpl, "EarthMoonBarycenter", jd0, frac)
    err = np.linalg.norm(r - rj, axis=1)
    assert np.all(err <= np.linalg.norm(v, axis=1) * 1e-6 + 1e-9)
    rj1, _ = jpl_ssb(jpl, "EarthMoonBarycenter", jd0 + frac, np.zeros_like(frac))
    assert np.median(np.linalg.norm(r - rj1, axis=1)) > 50 * np.median(err)


def test_earth_moon_and_sun_distances_at_known_dates(de421):
    # perigee of 2016-11-14 11:23 UTC: 356,509 km (centre to centre; published "supermoon")
    t = to_tdb("14 Nov 2016 11:23:00.000", "UTCGregorian")
    d_moon = np.linalg.norm(de421.posvel("Luna", "Earth", t)[0])
    assert 356_400 < d_moon < 356_600
    # perihelion 2020-01-05 07:48 UTC: 0.9832436 AU = 147,091,144 km
    t = to_tdb("05 Jan 2020 07:48:00.000", "UTCGregorian")
    d_sun = np.linalg.norm(de421.posvel("Sun", "Earth", t)[0])
    assert abs(d_sun - 147_091_144) < 2_000
    # the Moon's distance stays within 356,000 .. 407,000 km over the whole span
    ts = np.linspace(*de421.span_tdb, 20000)
    dd = np.linalg.norm(de421.posvel("Luna", "Earth", ts)[0], axis=1)
    assert 355_000 < dd.min() < 357_000 and 406_000 < dd.max() < 407_500


def test_out_of_span_is_a_clear_error(de421):
    lo, hi = de421.span_tdb
    for bad in (lo - 1.0, hi + 1.0, to_tdb("01 Jan 2300 00:00:00.000", "TDBGregorian")):
        with pytest.raises(EphemerisRangeError, match="outside DE421"):
            de421.posvel("Sun", "Earth", bad)
        with pytest.raises(EphemerisRangeError):
            de421.table(["Sun"], "Earth", lo + 10.0, bad)
    with pytest.raises(EphemerisRangeError, match="1899"):
        de421.posvel("Luna", "Earth", np.array([0.0, lo - 86400.0]))
    # the ends themselves are inside
    de421.posvel("Luna", "Earth", np.array([lo, hi]))
    table = de421.table(["Luna"], "Earth", 0.0, 86400.0)
    with pytest.raises(EphemerisRangeError, match="outside this ephemeris table"):
        table.posvel("Luna", 2 * 86400.0)
    with pytest.raises(KeyError):
        table.posvel("Sun", 0.0)


def test_unknown_body(de421):
    with pytest.raises(UnknownBodyError, match="Ceres"):
        de421.posvel("Ceres", "Earth", 0.0)


def test_table_is_immutable_and_shaped_per_contract(de421):
    table = de421.table(["Sun", "Luna"], "Earth", 0.0, 10 * 86400.0)
    nbody, nseg, axes, ncoef = table.coef.shape
    assert (nbody, axes) == (2, 3) and ncoef == 13
    assert table.t0 <= 0.0 and table.t0 + nseg * table.seg_len >= 10 * 86400.0
    assert not table.coef.flags.writeable


def test_librations_match_jplephem(de421, jpl, lattice):
    t, jd, frac = lattice(de421, 500, seed=16)
    a, rate = de421.librations(t)
    aj, rj = jpl.position_and_velocity("librations", jd, frac)
    tol = 4 * EPS * (1.0 + np.abs(aj.T))   # psi grows to ~1e4 rad
    assert np.all(np.abs(a - aj.T) <= tol)
    assert np.max(np.abs(rate - rj.T / 86400.0)) < 1e-18
    table = de421.libration_table(float(t.min()), float(t.max()))
    at, _ = table.posvel("LunaLibration", t)
    assert np.all(np.abs(at - aj.T) <= 4 * tol)


def test_de421_constants_consistent_with_gmat_defaults(de421):
    # GMAT's defaults are DE405-era values; DE421's own agree to ~1e-7 relative
    for body in ("Sun", "Earth", "Luna", "Venus", "Mercury"):
        assert de421.gm[body] == pytest.approx(GMAT_BODY_CONSTANTS[body].mu, rel=1e-6), body
    gmat_emrat = GMAT_BODY_CONSTANTS["Earth"].mu / GMAT_BODY_CONSTANTS["Luna"].mu
    assert gmat_emrat == pytest.approx(de421.emrat, rel=1e-6)
    assert de421.constants["AU"] == pytest.approx(149597870.7, abs=1e-3)
    assert de421.constants["CLIGHT"] == 299792.458
