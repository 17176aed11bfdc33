"""Ground stations and measurement models against outside truth: erfa's geodetic conversion and
celestial-to-terrestrial matrix, finite differences of the models, closed-form geometry."""
from __future__ import annotations

import erfa
import numpy as np
import pytest

from missionseq.od import (ODError, Strand, TrackingGeometry, design, elevation_deg, formal_covariance,
                           geodetic_to_body_fixed, information_matrix, measure, schedule, station_from_location)

RE, F = 6378.1363, 0.0033527  # GMAT's Earth (km, flattening)
# DSN complexes (approximate geodetic coordinates: deg, deg, km)
GOLDSTONE = (35.4267, -116.8900, 1.0)
MADRID = (40.4314, -4.2481, 0.83)
CANBERRA = (-35.4014, 148.9817, 0.69)


def _tdb_seconds_and_erfa_dates(utc_dates):
    """Independent time chain (erfa only): UTC calendar dates -> (TDB s past J2000, TT jd pair, UTC jd pair)."""
    out = []
    for (y, mo, d, h, mi, s) in utc_dates:
        u1, u2 = erfa.dtf2d("UTC", y, mo, d, h, mi, s)
        a1, a2 = erfa.utctai(u1, u2)
        t1, t2 = erfa.taitt(a1, a2)
        dtdb = erfa.dtdb(t1, t2, 0.0, 0.0, 0.0, 0.0)  # geocentric TDB - TT, s
        tdb_s = ((t1 - 2451545.0) + t2) * 86400.0 + dtdb
        out.append((tdb_s, (t1, t2), (u1, u2)))
    return out


@pytest.mark.parametrize("site", [GOLDSTONE, MADRID, CANBERRA, (89.9, 10.0, 0.0), (0.0, 0.0, -0.1)])
def test_geodetic_position_matches_erfa_gd2gce(site):
    lat, lon, h = site
    ref = erfa.gd2gce(RE, F, np.radians(lon), np.radians(lat), h)
    np.testing.assert_allclose(geodetic_to_body_fixed(lat, lon, h, RE, F), ref, rtol=0, atol=1e-9)  # km: 1 um


def test_station_inertial_state_matches_erfa_c2t06a():
    st = station_from_location("GDS", "Spherical", "Ellipsoid", GOLDSTONE, RE, F)
    dates = [(2023, 3, 1, 12, 0, 0.0), (2022, 11, 20, 3, 17, 42.5), (2025, 7, 4, 23, 59, 59.0)]
    r_f = erfa.gd2gce(RE, F, np.radians(GOLDSTONE[1]), np.radians(GOLDSTONE[0]), GOLDSTONE[2])
    for tdb_s, (t1, t2), (u1, u2) in _tdb_seconds_and_erfa_dates(dates):
        rv, enu = st.inertial(np.array([tdb_s]))
        c2t = erfa.c2t06a(t1, t2, u1, u2, 0.0, 0.0)  # UT1 = UTC, no polar motion (docs/frames.md)
        # km: 0.1 mm (measured up to 2.8e-8 km: ~60 ns between our UTC/TDB chain and erfa's)
        np.testing.assert_allclose(rv[0, :3], c2t.T @ r_f, rtol=0, atol=1e-7)
        # velocity: central difference (+-5 s) of erfa positions; truncation ~ w^3 r h^2 / 6 ~ 1e-8 km/s
        h = 5.0 / 86400.0
        rp = erfa.c2t06a(t1, t2 + h, u1, u2 + h, 0.0, 0.0).T @ r_f
        rm = erfa.c2t06a(t1, t2 - h, u1, u2 - h, 0.0, 0.0).T @ r_f
        np.testing.assert_allclose(rv[0, 3:], (rp - rm) / 10.0, rtol=0, atol=2e-8)
        assert abs(np.linalg.norm(rv[0, 3:]) - 7.2921150e-5 * np.hypot(r_f[0], r_f[1])) < 1e-6
        # the horizon's up axis is the geodetic normal (erfa's geodetic latitude of the station)
        lat = np.radians(GOLDSTONE[0])
        lon = np.radians(GOLDSTONE[1])
        up_f = np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
        np.testing.assert_allclose(enu[0, 2], c2t.T @ up_f, rtol=0, atol=1e-11)
        np.testing.assert_allclose(enu[0] @ enu[0].T, np.eye(3), rtol=0, atol=1e-14)


def test_sphere_and_cartesian_locations():
    # Sphere: geocentric latitude, height above the sphere
    st = station_from_location("S", "Spherical", "Sphere", (30.0, 45.0, 1.0), RE, F)
    np.testing.assert_allclose(np.linalg.norm(st.r_bf), RE + 1.0, rtol=1e-15)
    np.testing.assert_allclose(st.enu_bf[2], st.r_bf / np.linalg.norm(st.r_bf), rtol=0, atol=1e-15)
    # Cartesian + Ellipsoid: the up axis is the geodetic normal of the same point given geodetically
    geo = station_from_location("G", "Spherical", "Ellipsoid", MADRID, RE, F)
    cart = station_from_location("C", "Cartesian", "Ellipsoid", geo.r_bf, RE, F)
    np.testing.assert_allclose(cart.enu_bf, geo.enu_bf, rtol=0, atol=1e-12)
    with pytest.raises(ODError, match="latitude"):
        station_from_location("X", "Spherical", "Ellipsoid", (95.0, 0.0, 0.0), RE, F)
    with pytest.raises(ODError, match="MinimumElevationAngle"):
        station_from_location("X", "Spherical", "Ellipsoid", MADRID, RE, F, min_elevation_deg=91.0)


@pytest.mark.parametrize("kind", ["Range", "RangeRate", "Azimuth", "Elevation"])
def test_partials_match_central_differences(kind):
    rng = np.random.default_rng(7)
    st = station_from_location("CAN", "Spherical", "Ellipsoid", CANBERRA, RE, F)
    st_rv, enu = st.inertial(np.array([7.3e8, 7.3e8 + 3600.0, 7.3e8 + 7200.0]))
    # spacecraft above the station's horizon, at LEO to lunar distances
    sc = []
    for k, dist in enumerate((2000.0, 40000.0, 380000.0)):
        d = enu[k, 2] + 0.6 * enu[k, 0] - 0.3 * enu[k, 1]
        sc.append(np.concatenate([st_rv[k, :3] + dist * d / np.linalg.norm(d), rng.normal(0.0, 3.0, 3)]))
    sc = np.array(sc)
    z, H = measure(kind, sc, st_rv, enu)
    for k in range(3):
        for j in range(6):
            h = 1e-4 * max(1.0, np.linalg.norm(sc[k, :3] - st_rv[k, :3]) / 1e3) if j < 3 else 1e-7
            p, m = sc[k:k + 1].copy(), sc[k:k + 1].copy()
            p[0, j] += h
            m[0, j] -= h
            fd = (measure(kind, p, st_rv[k:k + 1], enu[k:k + 1])[0] - measure(kind, m, st_rv[k:k + 1], enu[k:k + 1])[0])
            fd = fd[0] / (2 * h)
            assert abs(fd - H[k, j]) <= 1e-6 * np.max(np.abs(H[k])) + 1e-13, (kind, k, j, fd, H[k, j])


def test_angles_and_range_rate_values():
    st = station_from_location("GDS", "Spherical", "Ellipsoid", GOLDSTONE, RE, F)
    rv, enu = st.inertial(np.array([0.0]))
    e, n, u = enu[0]
    for direction, az, el in ((u, None, 90.0), (n + u, 0.0, 45.0), (e, 90.0, 0.0), (-n, 180.0, 0.0), (-e + u, 270.0, 45.0)):
        sc = np.concatenate([rv[0, :3] + 1000.0 * direction, rv[0, 3:]])[None, :]
        assert elevation_deg(sc, rv, enu)[0] == pytest.approx(el, abs=1e-9)
        assert measure("Elevation", sc, rv, enu)[0][0] == pytest.approx(el, abs=1e-9)
        if az is not None:
            got = measure("Azimuth", sc, rv, enu)[0][0]
            assert 0.0 <= got < 360.0
            assert (got - az + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-9)  # circular
    # range-rate: moving straight away from the station at 2 km/s relative to it
    sc = np.concatenate([rv[0, :3] + 5000.0 * u, rv[0, 3:] + 2.0 * u])[None, :]
    assert measure("RangeRate", sc, rv, enu)[0][0] == pytest.approx(2.0, abs=1e-12)
    assert measure("Range", sc, rv, enu)[0][0] == pytest.approx(5000.0, abs=1e-9)


def test_information_matrix_closed_form_straight_line():
    """Range-only tracking of a spacecraft in straight-line motion: Φ(t) = [[I, tI], [0, I]] exactly,
    so Λ = Σ [[u uᵀ, t u uᵀ], [t u uᵀ, t² u uᵀ]] / σ²; a short span makes Λ_rr = Σ u uᵀ / σ²."""
    st = station_from_location("MAD", "Spherical", "Ellipsoid", MADRID, RE, F, min_elevation_deg=0.0)
    times = np.arange(0.0, 601.0, 60.0)
    geometry = TrackingGeometry.build([Strand(st, ("Range",), (0.002,))], times)
    rs, enu = geometry.station_rv[0], geometry.station_enu[0]
    x0 = np.concatenate([rs[0, :3] + 3000.0 * enu[0, 2] + 500.0 * enu[0, 0], [1.0, -2.0, 0.5]])
    sc = np.array([np.concatenate([x0[:3] + t * x0[3:], x0[3:]]) for t in times])
    stm = np.array([np.block([[np.eye(3), t * np.eye(3)], [np.zeros((3, 3)), np.eye(3)]]) for t in times])
    obs = schedule(geometry, sc)
    assert len(obs) == len(times)
    _, H = design(geometry, obs, sc, stm)
    lam = information_matrix(H, obs.sigma)
    expected = np.zeros((6, 6))
    for k, t in enumerate(times):
        u = (sc[k, :3] - rs[k, :3]) / np.linalg.norm(sc[k, :3] - rs[k, :3])
        uu = np.outer(u, u) / 0.002**2
        expected += np.block([[uu, t * uu], [t * uu, t * t * uu]])
    np.testing.assert_allclose(lam, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    # range only from one station over 10 minutes: nearly the same line of sight, so the state is not
    # determined; the refusal is explicit
    with pytest.raises(ODError, match="does not determine"):
        formal_covariance(lam)
    # one station, many passes in straight-line geometry still leaves the along-u block rank-deficient
    # with two epochs: the 1-D closed form. Two measurements of range along the same fixed u at t=0
    # and t=T determine u·r0 and u·v0 with var(u·r0) = σ², var(u·v0) = 2σ²/T².
    u = np.array([0.0, 0.0, 1.0])
    Hs = np.array([np.concatenate([u, 0 * u]), np.concatenate([u, 600.0 * u])])
    lam1 = information_matrix(Hs, np.array([0.002, 0.002]))
    P = formal_covariance(lam1[np.ix_([2, 5], [2, 5])])
    np.testing.assert_allclose(np.diag(P), [0.002**2, 2 * 0.002**2 / 600.0**2], rtol=1e-12)
