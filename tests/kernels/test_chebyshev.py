"""Chebyshev kernels against numpy.polynomial.chebyshev (independent) and the DE421 table."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import chebyshev as C

from missionseq.ephem.table import reexpansion_matrix
from missionseq.kernels.chebyshev import cheb_eval_np, cheb_posvel, cheb_posvel_all

RNG = np.random.default_rng(7)


def random_table(nseg=5, ncoef=13):
    return RNG.normal(size=(nseg, 3, ncoef)) * (1.0 / (1 + np.arange(ncoef)) ** 2)


def truth(coef_b, t0, seg_len, t):
    i = min(max(int(np.floor((t - t0) / seg_len)), 0), coef_b.shape[0] - 1)
    u = 2.0 * (t - t0 - i * seg_len) / seg_len - 1.0
    r = np.array([C.chebval(u, coef_b[i, a]) for a in range(3)])
    v = np.array([C.chebval(u, C.chebder(coef_b[i, a])) for a in range(3)]) * 2.0 / seg_len
    return r, v


@pytest.mark.parametrize("ncoef", [1, 2, 3, 6, 14])
def test_posvel_matches_numpy_chebval_and_chebder(ncoef):
    coef = random_table(ncoef=ncoef)
    t0, seg_len = -3.0e5, 345600.0
    r, v = np.empty(3), np.empty(3)
    for t in RNG.uniform(t0, t0 + 5 * seg_len, 200):
        cheb_posvel(coef, t0, seg_len, t, r, v)
        rt, vt = truth(coef, t0, seg_len, t)
        assert np.allclose(r, rt, rtol=0, atol=1e-13)
        assert np.allclose(v, vt, rtol=0, atol=1e-17)


def test_numpy_twin_matches_kernel():
    coef = random_table()
    t0, seg_len = 0.0, 1000.0
    ts = RNG.uniform(0, 5000.0, 100)
    i = np.clip(np.floor(ts / seg_len).astype(int), 0, 4)
    f, df = cheb_eval_np(coef[i], (2.0 * (ts - i * seg_len) / seg_len - 1.0)[:, None])
    r, v = np.empty(3), np.empty(3)
    for k, t in enumerate(ts):
        cheb_posvel(coef, t0, seg_len, t, r, v)
        assert np.allclose(r, f[k], atol=1e-14) and np.allclose(v, df[k] * 2 / seg_len, atol=1e-17)


def test_velocity_is_derivative_of_position():
    coef = random_table()
    r1, r2, r, v, w = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    t, h = 1234.5, 1e-3
    cheb_posvel(coef, 0.0, 1000.0, t + h, r1, w)
    cheb_posvel(coef, 0.0, 1000.0, t - h, r2, w)
    cheb_posvel(coef, 0.0, 1000.0, t, r, v)
    assert np.allclose((r1 - r2) / (2 * h), v, rtol=1e-6, atol=1e-9)


def test_out_of_table_clamps_to_end_segments():
    coef = random_table(nseg=3)
    r, v = np.empty(3), np.empty(3)
    cheb_posvel(coef, 0.0, 10.0, 35.0, r, v)   # segment 2, u = 2.0 (extrapolated polynomial)
    assert np.allclose(r, [C.chebval(2.0, coef[2, a]) for a in range(3)])
    cheb_posvel(coef, 0.0, 10.0, -5.0, r, v)   # segment 0, u = -2.0
    assert np.allclose(r, [C.chebval(-2.0, coef[0, a]) for a in range(3)])


def test_all_bodies_kernel():
    coef = np.stack([random_table(), random_table()])
    out_r, out_v = np.empty((2, 3)), np.empty((2, 3))
    cheb_posvel_all(coef, 0.0, 100.0, 250.0, out_r, out_v)
    for b in range(2):
        rt, vt = truth(coef[b], 0.0, 100.0, 250.0)
        assert np.allclose(out_r[b], rt, atol=1e-13) and np.allclose(out_v[b], vt, atol=1e-16)


@pytest.mark.parametrize("m", [1, 2, 4, 8])
def test_reexpansion_is_exact_restriction(m):
    c = RNG.normal(size=14)
    u = np.linspace(-1, 1, 257)
    for j in range(m):
        M = reexpansion_matrix(14, m, j)
        assert np.allclose(np.triu(M), M)
        x = (u + 2 * j + 1 - m) / m
        f = C.chebval(x, c)
        # round-off of Clenshaw sums scales with sum |c_k|
        assert np.max(np.abs(C.chebval(u, M @ c) - f)) < 16 * np.finfo(float).eps * np.sum(np.abs(c))


def test_kernel_on_de421_table_equals_table_posvel():
    from missionseq.ephem import DE421Ephemeris

    eph = DE421Ephemeris()
    table = eph.table(["Sun", "Luna"], "Earth", 6.0e8, 6.0e8 + 30 * 86400.0)
    r, v = np.empty(3), np.empty(3)
    ts = RNG.uniform(6.0e8, 6.0e8 + 30 * 86400.0, 300)
    for b, name in enumerate(table.bodies):
        rt, vt = table.posvel(name, ts)
        for k, t in enumerate(ts):
            cheb_posvel(table.coef[b], table.t0, table.seg_len, t, r, v)
            assert np.max(np.abs(r - rt[k])) < 1e-7 and np.max(np.abs(v - vt[k])) < 1e-13


@pytest.mark.parametrize("ncoef", [1, 2, 8, 13])
def test_compiled_rows_are_the_numpy_twin_to_the_bit(ncoef):
    """cheb_eval_rows (what DE421Ephemeris.posvel uses for one or k epochs) computes exactly what
    cheb_eval_np computes: same operations, same order, no fused multiply-adds."""
    from missionseq.kernels.chebyshev import cheb_eval_rows

    coef = random_table(nseg=7, ncoef=ncoef) * 3.0e5
    idx = RNG.integers(0, 7, size=400)
    u = RNG.uniform(-1.0, 1.0, size=400)
    u[:3] = (-1.0, 1.0, 0.0)
    f, df = np.empty((400, 3)), np.empty((400, 3))
    cheb_eval_rows(coef, idx, u, f, df)
    f0, df0 = cheb_eval_np(coef[idx], u[:, None])
    assert f.tobytes() == f0.tobytes() and df.tobytes() == df0.tobytes()
    # and the values are the Chebyshev series (numpy.polynomial, independent)
    j = 5
    assert f[j] == pytest.approx([C.chebval(u[j], coef[idx[j], a]) for a in range(3)], rel=1e-12, abs=1e-9)
