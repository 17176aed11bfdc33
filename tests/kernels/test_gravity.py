"""Tests of the spherical-harmonic kernel against independent formulations.

Outside truths used here:
* a direct Legendre-function summation (scipy.special.lpmv, un-normalized with exact
  factorials), differentiated analytically in spherical coordinates;
* a 30-digit mpmath evaluation of the potential, differentiated numerically by mpmath
  (acceleration and gradient);
* the closed-form J2 acceleration.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from scipy.special import lpmv

from missionseq.dynamics.gravity_field import load_gravity_field
from missionseq.kernels.gravity import harmonic_accel, harmonic_potential


def _norm(n: int, m: int) -> float:
    """Geodesy normalization N_nm (C_unnorm = N_nm * Cbar)."""
    return math.sqrt((2 - (m == 0)) * (2 * n + 1) * (math.factorial(n - m) / math.factorial(n + m)))


def _reference_accel(r, mu, R, C, S, degree, order):
    """Acceleration of degrees 2..degree by direct summation in spherical coordinates."""
    x, y, z = r
    rr = math.sqrt(x * x + y * y + z * z)
    phi = math.asin(z / rr)
    lam = math.atan2(y, x)
    t = math.sin(phi)
    dUr = dUphi = dUlam = 0.0
    for n in range(2, degree + 1):
        rn = (R / rr) ** n
        for m in range(0, min(n, order) + 1):
            nn = _norm(n, m)
            p = (-1) ** m * lpmv(m, n, t) * nn  # normalized, no Condon-Shortley phase
            p1 = (-1) ** (m + 1) * lpmv(m + 1, n, t) * nn if m < n else 0.0
            dp = p1 - m * math.tan(phi) * p
            cs = C[n, m] * math.cos(m * lam) + S[n, m] * math.sin(m * lam)
            sc = m * (-C[n, m] * math.sin(m * lam) + S[n, m] * math.cos(m * lam))
            dUr += -(n + 1) * rn * p * cs
            dUphi += rn * dp * cs
            dUlam += rn * p * sc
    dUr *= mu / rr**2
    dUphi *= mu / rr
    dUlam *= mu / rr
    cp, sp_ = math.cos(phi), math.sin(phi)
    cl, sl = math.cos(lam), math.sin(lam)
    er = np.array([cp * cl, cp * sl, sp_])
    ephi = np.array([-sp_ * cl, -sp_ * sl, cp])
    elam = np.array([-sl, cl, 0.0])
    return dUr * er + dUphi / rr * ephi + dUlam / (rr * cp) * elam


def _mp_legendre(n: int, m: int, t):
    """Associated Legendre function P_nm(t) (no Condon-Shortley phase) from Rodrigues' formula."""
    total = mpmath.mpf(0)
    for k in range(0, (n - m) // 2 + 1):
        p = n - 2 * k  # power of t in P_n
        coef = mpmath.mpf((-1) ** k * math.comb(n, k) * math.comb(2 * n - 2 * k, n))
        total += coef * mpmath.mpf(math.factorial(p) // math.factorial(p - m)) * t ** (p - m)
    return total / mpmath.mpf(2) ** n * (1 - t * t) ** (mpmath.mpf(m) / 2)


def _mp_potential(mu, R, C, S, degree, order):
    """Non-central potential as an mpmath function of (x, y, z)."""
    norms = {
        (n, m): mpmath.sqrt(mpmath.mpf((2 - (m == 0)) * (2 * n + 1)) * math.factorial(n - m) / math.factorial(n + m))
        for n in range(2, degree + 1)
        for m in range(0, min(n, order) + 1)
    }

    def U(x, y, z):
        rr = mpmath.sqrt(x * x + y * y + z * z)
        t = z / rr
        lam = mpmath.atan2(y, x)
        u = mpmath.mpf(0)
        for (n, m), nn in norms.items():
            p = _mp_legendre(n, m, t) * nn
            u += (R / rr) ** n * p * (mpmath.mpf(C[n, m]) * mpmath.cos(m * lam) + mpmath.mpf(S[n, m]) * mpmath.sin(m * lam))
        return mu / rr * u

    return U


def _kernel(r, g, degree, order, partials=True):
    a = np.zeros(3)
    G = np.zeros((3, 3))
    harmonic_accel(np.asarray(r, float), g.mu, g.radius, g.C, g.S, degree, order, a, G, partials)
    return a, G


POSITIONS = [
    (7000.0, -1200.0, 3000.0),
    (-4100.0, 5200.0, -2900.0),
    (6678.0, 0.0, 0.0),
    (1500.0, 900.0, 6900.0),  # high latitude
    (30000.0, 25000.0, -8000.0),
]


@pytest.mark.parametrize("deg", [8, 20])
@pytest.mark.parametrize("r", POSITIONS)
def test_accel_vs_direct_legendre_summation(r, deg):
    g = load_gravity_field("JGM2", deg, deg)
    a, _ = _kernel(r, g, deg, deg, partials=False)
    ref = _reference_accel(r, g.mu, g.radius, g.C, g.S, deg, deg)
    assert np.linalg.norm(a - ref) <= 1e-12 * np.linalg.norm(ref)


@pytest.mark.parametrize("name,r", [("JGM3", (6800.0, 2100.0, -1500.0)), ("LP165P", (1200.0, -1100.0, 900.0))])
def test_accel_and_gradient_vs_mpmath(name, r):
    deg = 8
    g = load_gravity_field(name, deg, deg)
    mpmath.mp.dps = 30
    U = _mp_potential(g.mu, g.radius, g.C, g.S, deg, deg)
    x = [mpmath.mpf(v) for v in r]
    a, G = _kernel(r, g, deg, deg)
    ref_a = np.array([float(mpmath.diff(U, x, tuple(int(i == k) for i in range(3)))) for k in range(3)])
    ref_G = np.empty((3, 3))
    for i in range(3):
        for j in range(i, 3):
            order = [0, 0, 0]
            order[i] += 1
            order[j] += 1
            ref_G[i, j] = ref_G[j, i] = float(mpmath.diff(U, x, tuple(order)))
    assert np.linalg.norm(a - ref_a) <= 1e-13 * np.linalg.norm(ref_a)
    assert np.abs(G - ref_G).max() <= 1e-12 * np.abs(ref_G).max()
    u = harmonic_potential(np.asarray(r, float), g.mu, g.radius, g.C, g.S, deg, deg)
    assert abs(u - float(U(*x))) <= 1e-13 * abs(float(U(*x)))


@pytest.mark.parametrize("r", POSITIONS)
def test_j2_closed_form(r):
    g = load_gravity_field("JGM2", 2, 0)
    a, G = _kernel(r, g, 2, 0)
    J2 = -math.sqrt(5.0) * g.C[2, 0]
    x, y, z = r
    rr = math.sqrt(x * x + y * y + z * z)
    f = -1.5 * J2 * g.mu * g.radius**2 / rr**5
    q = 5.0 * z * z / rr**2
    ref = f * np.array([x * (1 - q), y * (1 - q), z * (3 - q)])
    assert np.linalg.norm(a - ref) <= 1e-14 * np.linalg.norm(ref)
    # the J2 gradient is traceless (Laplace) and symmetric
    assert abs(np.trace(G)) <= 1e-13 * np.abs(G).max()


@pytest.mark.parametrize("deg,order", [(4, 4), (8, 8), (20, 20), (12, 5)])
def test_partials_vs_finite_differences(deg, order):
    g = load_gravity_field("EGM96", deg, order)
    rng = np.random.default_rng(deg * 100 + order)
    for _ in range(5):
        r = rng.normal(size=3)
        r *= rng.uniform(6600.0, 12000.0) / np.linalg.norm(r)
        _, G = _kernel(r, g, deg, order)
        # 4th-order central differences of the kernel's own acceleration
        h = 0.05
        fd = np.empty((3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            ap2, _ = _kernel(r + 2 * e, g, deg, order, False)
            ap1, _ = _kernel(r + e, g, deg, order, False)
            am1, _ = _kernel(r - e, g, deg, order, False)
            am2, _ = _kernel(r - 2 * e, g, deg, order, False)
            fd[:, j] = (-ap2 + 8 * ap1 - 8 * am1 + am2) / (12 * h)
        assert np.abs(G - fd).max() <= 1e-8 * np.abs(G).max()
        assert np.allclose(G, G.T, rtol=0, atol=1e-14 * np.abs(G).max())
        assert abs(np.trace(G)) <= 1e-12 * np.abs(G).max()  # Laplace: the field is harmonic


def test_order_truncation_and_degree_below_two():
    g = load_gravity_field("JGM2", 8, 8)
    r = np.array([7000.0, -1200.0, 3000.0])
    a_z, _ = _kernel(r, g, 8, 0, False)
    zonal = load_gravity_field("JGM2", 8, 0)
    a_ref = _reference_accel(r, zonal.mu, zonal.radius, zonal.C, zonal.S, 8, 0)
    assert np.linalg.norm(a_z - a_ref) <= 1e-12 * np.linalg.norm(a_ref)
    a0, G0 = _kernel(r, g, 1, 1)
    assert np.all(a0 == 0.0) and np.all(G0 == 0.0)

