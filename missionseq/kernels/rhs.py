"""Compiled equations of motion: central body, point masses, finite thrust, variational equations.

Everything here is ``@njit(cache=True)`` on plain floats and arrays. The force model is handed to
the kernels as one tuple ``model`` (built by :func:`missionseq.dynamics.assembly.build_model`):

``model = (mu_c, rad_c, pm_mu, pm_tab, pm_rad, cheb, cheb_t0, cheb_seg, thr, wr, wv, wk)``

===========  ==========================  ====================================================
mu_c         float                       central body GM, km^3/s^2
rad_c        float                       central body radius for impact checks, km (0: off)
pm_mu        float64[npm]                GM of each point mass (third body), km^3/s^2
pm_tab       int64[npm]                  row of that body in ``cheb``
pm_rad       float64[npm]                its radius for impact checks, km (0: off)
cheb         float64[nb, nseg, 3, nc]    Chebyshev table of body positions rel. central body
cheb_t0      float                       TDB s of the first segment
cheb_seg     float                       segment length, s
thr          float64[nthr, NTHR]         active thrusters (columns ``T_*`` below)
wr, wv       float64[nb, 3]              work space for body positions / velocities
wk           float64[NWORK]              scratch space of the right-hand side
===========  ==========================  ====================================================

State layout: for ``nsc`` spacecraft the flat state holds ``nd`` numbers per spacecraft,
``[x y z vx vy vz m]`` (km, km/s, kg) and, when ``nd == 43``, the 6x6 state transition matrix
row-major after them. Units: km, s, kg; thrust in N is converted with the factor 1e-3.

Equations (central-body-centred, with the indirect terms of the point masses):

    a = -mu_c r/|r|^3 + sum_k mu_k [ (r_k - r)/|r_k - r|^3 - r_k/|r_k|^3 ] + a_thrust
    dm/dt = sum of the thrusters' mass flow (<= 0; the same in backward propagation)
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from missionseq.kernels.chebyshev import cheb_posvel

# thruster table columns
T_SC = 0  #: spacecraft index
T_AXES = 1  #: 0 inertial (ICRF / MJ2000Eq), 1 VNB, 2 LVLH
T_DIR = 2  #: 2..4: unit thrust direction in those axes
T_F = 5  #: applied thrust magnitude, N (scale factor and duty cycle included)
T_MDOT = 6  #: mass flow dm/dt, kg/s (<= 0)
T_ORIGIN = 7  #: Chebyshev-table row of the VNB/LVLH origin body; -1 = central body
NTHR = 8

AXES_INERTIAL = 0
AXES_VNB = 1
AXES_LVLH = 2

NWORK = 48
ND_PLAIN = 7
ND_STM = 43


@njit(cache=True)
def body_states(t, model):
    """Fill the work arrays ``wr``/``wv`` of ``model`` with every table body's state at ``t``."""
    cheb = model[5]
    wr = model[9]
    wv = model[10]
    for b in range(cheb.shape[0]):
        cheb_posvel(cheb[b], model[6], model[7], t, wr[b], wv[b])


@njit(cache=True)
def _frame_dir(axes, d0, d1, d2, rx, ry, rz, vx, vy, vz, out):
    """Unit thrust direction in inertial axes for VNB/LVLH (GMAT definitions) or inertial axes."""
    if axes == AXES_INERTIAL:
        out[0] = d0
        out[1] = d1
        out[2] = d2
        return
    # N = r x v / |r x v|
    nx = ry * vz - rz * vy
    ny = rz * vx - rx * vz
    nz = rx * vy - ry * vx
    nn = math.sqrt(nx * nx + ny * ny + nz * nz)
    nx /= nn
    ny /= nn
    nz /= nn
    if axes == AXES_VNB:
        vn = math.sqrt(vx * vx + vy * vy + vz * vz)
        ex = vx / vn
        ey = vy / vn
        ez = vz / vn
        # B = V x N
        bx = ey * nz - ez * ny
        by = ez * nx - ex * nz
        bz = ex * ny - ey * nx
        out[0] = d0 * ex + d1 * nx + d2 * bx
        out[1] = d0 * ey + d1 * ny + d2 * by
        out[2] = d0 * ez + d1 * nz + d2 * bz
    else:
        # LVLH: X = R, Z = N, Y = Z x X
        rn = math.sqrt(rx * rx + ry * ry + rz * rz)
        ex = rx / rn
        ey = ry / rn
        ez = rz / rn
        yx = ny * ez - nz * ey
        yy = nz * ex - nx * ez
        yz = nx * ey - ny * ex
        out[0] = d0 * ex + d1 * yx + d2 * nx
        out[1] = d0 * ey + d1 * yy + d2 * ny
        out[2] = d0 * ez + d1 * yz + d2 * nz


@njit(cache=True)
def _thrust_accel(sc, x, m, model, out, tmp):
    """Sum of the thrust accelerations (km/s^2) on spacecraft ``sc`` at state ``x`` (6,), mass m."""
    thr = model[8]
    wr = model[9]
    wv = model[10]
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    mdot = 0.0
    for k in range(thr.shape[0]):
        if int(thr[k, T_SC]) != sc:
            continue
        o = int(thr[k, T_ORIGIN])
        rx = x[0]
        ry = x[1]
        rz = x[2]
        vx = x[3]
        vy = x[4]
        vz = x[5]
        if o >= 0:
            rx -= wr[o, 0]
            ry -= wr[o, 1]
            rz -= wr[o, 2]
            vx -= wv[o, 0]
            vy -= wv[o, 1]
            vz -= wv[o, 2]
        _frame_dir(int(thr[k, T_AXES]), thr[k, T_DIR], thr[k, T_DIR + 1], thr[k, T_DIR + 2],
                   rx, ry, rz, vx, vy, vz, tmp)
        f = thr[k, T_F] * 1e-3 / m
        out[0] += f * tmp[0]
        out[1] += f * tmp[1]
        out[2] += f * tmp[2]
        mdot += thr[k, T_MDOT]
    return mdot


@njit(cache=True)
def rhs(t, y, dy, nsc, nd, model):
    """Time derivative of the stacked state ``y`` (nsc*nd,) into ``dy`` at TDB ``t`` (s)."""
    mu_c = model[0]
    pm_mu = model[2]
    pm_tab = model[3]
    thr = model[8]
    wr = model[9]
    npm = pm_mu.shape[0]
    if model[5].shape[0] > 0:
        body_states(t, model)
    wk = model[11]
    a = wk[0:3]
    tmp = wk[3:6]
    tmp2 = wk[6:9]
    xs = wk[9:15]
    G = wk[15:24].reshape((3, 3))
    Tr = wk[24:33].reshape((3, 3))
    Tv = wk[33:42].reshape((3, 3))
    for s in range(nsc):
        o = s * nd
        x = y[o]
        yy = y[o + 1]
        z = y[o + 2]
        r2 = x * x + yy * yy + z * z
        r = math.sqrt(r2)
        r3 = r2 * r
        a[0] = -mu_c * x / r3
        a[1] = -mu_c * yy / r3
        a[2] = -mu_c * z / r3
        want_stm = nd == ND_STM
        if want_stm:
            r5 = r3 * r2
            p = (x, yy, z)
            for i in range(3):
                for j in range(3):
                    G[i, j] = 3.0 * mu_c * p[i] * p[j] / r5
                G[i, i] -= mu_c / r3
        for k in range(npm):
            b = pm_tab[k]
            mu = pm_mu[k]
            bx = wr[b, 0]
            by = wr[b, 1]
            bz = wr[b, 2]
            dx = bx - x
            dyy = by - yy
            dz = bz - z
            d2 = dx * dx + dyy * dyy + dz * dz
            d = math.sqrt(d2)
            d3 = d2 * d
            b2 = bx * bx + by * by + bz * bz
            b3 = b2 * math.sqrt(b2)
            a[0] += mu * (dx / d3 - bx / b3)
            a[1] += mu * (dyy / d3 - by / b3)
            a[2] += mu * (dz / d3 - bz / b3)
            if want_stm:
                d5 = d3 * d2
                q = (dx, dyy, dz)
                for i in range(3):
                    for j in range(3):
                        G[i, j] += 3.0 * mu * q[i] * q[j] / d5
                    G[i, i] -= mu / d3
        mdot = 0.0
        has_thrust = False
        for k in range(thr.shape[0]):
            if int(thr[k, T_SC]) == s:
                has_thrust = True
                break
        if has_thrust:
            for i in range(6):
                xs[i] = y[o + i]
            m = y[o + 6]
            mdot = _thrust_accel(s, xs, m, model, tmp, tmp2)
            a[0] += tmp[0]
            a[1] += tmp[1]
            a[2] += tmp[2]
            if want_stm:
                # partials of the thrust acceleration by central differences (zero for inertial
                # directions; VNB/LVLH depend on r and v)
                for j in range(6):
                    hstep = 1e-6 * max(abs(xs[j]), 1e-3)
                    xj = xs[j]
                    xs[j] = xj + hstep
                    _thrust_accel(s, xs, m, model, tmp, tmp2)
                    ap0 = tmp[0]
                    ap1 = tmp[1]
                    ap2 = tmp[2]
                    xs[j] = xj - hstep
                    _thrust_accel(s, xs, m, model, tmp, tmp2)
                    xs[j] = xj
                    if j < 3:
                        Tr[0, j] = (ap0 - tmp[0]) / (2.0 * hstep)
                        Tr[1, j] = (ap1 - tmp[1]) / (2.0 * hstep)
                        Tr[2, j] = (ap2 - tmp[2]) / (2.0 * hstep)
                    else:
                        Tv[0, j - 3] = (ap0 - tmp[0]) / (2.0 * hstep)
                        Tv[1, j - 3] = (ap1 - tmp[1]) / (2.0 * hstep)
                        Tv[2, j - 3] = (ap2 - tmp[2]) / (2.0 * hstep)
        dy[o] = y[o + 3]
        dy[o + 1] = y[o + 4]
        dy[o + 2] = y[o + 5]
        dy[o + 3] = a[0]
        dy[o + 4] = a[1]
        dy[o + 5] = a[2]
        dy[o + 6] = mdot
        if want_stm:
            # Phi' = A Phi with A = [[0, I], [G + Tr, Tv]]; Phi row-major at o+7
            p0 = o + 7
            for i in range(3):
                for j in range(6):
                    dy[p0 + i * 6 + j] = y[p0 + (i + 3) * 6 + j]
            for i in range(3):
                for j in range(6):
                    acc = 0.0
                    for k in range(3):
                        acc += (G[i, k] + Tr[i, k]) * y[p0 + k * 6 + j]
                        acc += Tv[i, k] * y[p0 + (k + 3) * 6 + j]
                    dy[p0 + (i + 3) * 6 + j] = acc
        if has_thrust and want_stm:
            for i in range(3):
                for j in range(3):
                    Tr[i, j] = 0.0
                    Tv[i, j] = 0.0


@njit(cache=True)
def impact_check(t, y, nsc, nd, model):
    """Return ``(sc, body)`` of the first spacecraft inside a body, else ``(-1, -2)``.

    ``body`` is -1 for the central body, else the point-mass index ``k``.
    """
    rad_c = model[1]
    pm_tab = model[3]
    pm_rad = model[4]
    wr = model[9]
    if model[5].shape[0] > 0:
        body_states(t, model)
    for s in range(nsc):
        o = s * nd
        x = y[o]
        yy = y[o + 1]
        z = y[o + 2]
        if rad_c > 0.0 and x * x + yy * yy + z * z < rad_c * rad_c:
            return s, -1
        for k in range(pm_tab.shape[0]):
            rk = pm_rad[k]
            if rk <= 0.0:
                continue
            b = pm_tab[k]
            dx = wr[b, 0] - x
            dyy = wr[b, 1] - yy
            dz = wr[b, 2] - z
            if dx * dx + dyy * dyy + dz * dz < rk * rk:
                return s, k
    return -1, -2


@njit(cache=True)
def body_distance(t, y, sc, nd, body, model):
    """Distance (km) of spacecraft ``sc`` from ``body`` (-1 central, else point-mass index)."""
    o = sc * nd
    if body < 0:
        return math.sqrt(y[o] ** 2 + y[o + 1] ** 2 + y[o + 2] ** 2)
    body_states(t, model)
    b = model[3][body]
    wr = model[9]
    return math.sqrt((wr[b, 0] - y[o]) ** 2 + (wr[b, 1] - y[o + 1]) ** 2 + (wr[b, 2] - y[o + 2]) ** 2)
