"""Compiled embedded Runge-Kutta integration with GMAT's step control.

One driver, :func:`integrate`, serves every tableau of :mod:`missionseq.kernels.tableaus`. It takes
accepted steps until ``t_end``, ``max_steps`` steps, an impact or a failure, writing the state and
its derivative at every step boundary (for dense output and event location in Python).

GMAT semantics reproduced (``RungeKutta.cpp``, ``ODEModel::EstimateError``, GMAT R2020a):

* the error estimate is ``h * sum_j e_j k_j``; its norm by ``err_ctrl``:
  ``2`` RSSStep (default: |err_r| / |r_new - r_old| per position and per velocity 3-vector),
  ``1`` LargestStep (L1 versions), ``-2`` RSSState (relative to the mean state vector), ``-1``
  LargestState, ``0`` None (no error control: every step accepted, step size kept). A relative
  measure is used only when the reference magnitude (squared for the L2 norms) exceeds 0.1, as in
  GMAT; the maximum over the spacecraft is compared with ``tol`` (GMAT's Accuracy). Mass and STM
  entries are not error controlled.
* rejected: ``h <- 0.9 h (tol/err)^(1/(order-1))``, not below MinStep; accepted:
  ``h_next = 0.9 h (tol/err)^(1/order)``, then limited to ``[MinStep, MaxStep]`` before the next
  step. A step already at MinStep that fails the tolerance raises the accuracy failure when
  ``stop_if_violated`` (StopIfAccuracyIsViolated), otherwise it is accepted. More than
  ``max_attempts`` (MaxStepAttempts) consecutive rejections is a failure.
* the last step to ``t_end`` is shortened to land exactly on it (it may be below MinStep); the
  step size proposed afterwards is the one before the shortening.

Status codes returned: ``ST_DONE`` reached ``t_end``; ``ST_CHUNK`` stopped after ``max_steps``;
``ST_IMPACT`` the last accepted step ended inside a body; ``ST_ACCURACY``; ``ST_ATTEMPTS``;
``ST_MASS`` a spacecraft's mass fell below its limit.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from missionseq.kernels.rhs import impact_check_wr, rhs_core

ST_DONE = 0
ST_CHUNK = 1
ST_IMPACT = 2
ST_ACCURACY = 3
ST_ATTEMPTS = 4
ST_MASS = 5

ERR_NONE = 0
ERR_RSS_STEP = 2
ERR_LARGEST_STEP = 1
ERR_RSS_STATE = -2
ERR_LARGEST_STATE = -1

_SIGMA = 0.9
_REL_THRESHOLD = 0.1


@njit(cache=True, _nrt=False, error_model="numpy")
def _error_norm(err, y0, y1, nsc, nd, err_ctrl):
    """GMAT's ``ODEModel::EstimateError`` over the Cartesian 3-vectors of every spacecraft."""
    worst = 0.0
    for s in range(nsc):
        for blk in range(2):
            i = s * nd + 3 * blk
            if err_ctrl == ERR_RSS_STEP or err_ctrl == ERR_RSS_STATE:
                mag = 0.0
                e2 = 0.0
                for q in range(3):
                    if err_ctrl == ERR_RSS_STEP:
                        v = y1[i + q] - y0[i + q]
                    else:
                        v = 0.5 * (y1[i + q] + y0[i + q])
                    mag += v * v
                    e2 += err[i + q] * err[i + q]
                if mag > _REL_THRESHOLD:
                    e = math.sqrt(e2 / mag)
                else:
                    e = math.sqrt(e2)
            else:
                mag = 0.0
                e = 0.0
                for q in range(3):
                    if err_ctrl == ERR_LARGEST_STEP:
                        mag += abs(y1[i + q] - y0[i + q])
                    else:
                        mag += abs(0.5 * (y1[i + q] + y0[i + q]))
                    e += abs(err[i + q])
                if mag > _REL_THRESHOLD:
                    e = e / mag
            if e > worst:
                worst = e
    return worst


@njit(cache=True, _nrt=False, error_model="numpy", fastmath={"contract"})
def rk_step(a, b, e, c, t, y, h, f0, nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0, cheb_seg, thr,
            wr, wv, wk, ext, k, ytmp, y1, err):
    """One raw Runge-Kutta step of size ``h`` from ``(t, y)`` with ``f0 = f(t, y)`` given.

    Fills ``y1`` with the propagated solution and ``err`` with the error estimate.
    ``k`` is (stages, n) work space.
    """
    s = b.shape[0]
    n = y.shape[0]
    for q in range(n):
        k[0, q] = f0[q]
    for i in range(1, s):
        # stage state: one register accumulation per component (zero a[i, j] add exactly 0)
        for q in range(n):
            acc = 0.0
            for j in range(i):
                acc += a[i, j] * k[j, q]
            ytmp[q] = y[q] + h * acc
        rhs_core(t + c[i] * h, ytmp, k[i], nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0, cheb_seg,
                 thr, wr, wv, wk, ext)
    for q in range(n):
        acc = 0.0
        ea = 0.0
        for j in range(s):
            acc += b[j] * k[j, q]
            ea += e[j] * k[j, q]
        y1[q] = y[q] + h * acc
        err[q] = h * ea


@njit(cache=True, _nrt=False, error_model="numpy", fastmath={"contract"})
def rkn_step(a, b, e, c, t, y, h, f0, nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0, cheb_seg, thr,
             wr, wv, wk, ext, k, ytmp, y1, err):
    """One raw Runge-Kutta-Nystrom step (GMAT's ``RungeKuttaNystrom::RawStep``) of size ``h``.

    ``c`` (s,) are the nodes, ``a`` (s, s) the h^2 coefficients of the stage positions, ``b`` the
    position weights followed by the velocity weights (2s,), ``e`` the position then velocity
    error weights (2s,). Second-order pairs are each spacecraft's position/velocity, the
    position/velocity rows of its STM and of its sensitivity columns; stage states keep the
    step's initial velocities (as GMAT's Nystrom does: accelerations that depend on velocity,
    drag or VNB thrust, are taken at the initial velocity); the mass is carried linearly within
    the step and integrated with the velocity weights.
    """
    s = c.shape[0]
    n = y.shape[0]
    h2 = h * h
    npar = (nd - 43) // 7 if nd >= 43 else 0
    for q in range(n):
        k[0, q] = f0[q]
    for i in range(1, s + 1):
        if i < s:
            for q in range(n):
                ytmp[q] = y[q]
        for sc in range(nsc):
            o = sc * nd
            npairs = 3 + (18 if nd >= 43 else 0) + 3 * npar
            for m in range(npairs):
                if m < 3:
                    p = o + m
                    v = p + 3
                elif m < 21:
                    mm = m - 3
                    p = o + 7 + (mm // 6) * 6 + mm % 6
                    v = p + 18
                else:
                    mm = m - 21
                    p = o + 43 + 7 * (mm // 3) + mm % 3
                    v = p + 3
                if i < s:
                    acc = 0.0
                    for j in range(i):
                        acc += a[i, j] * k[j, v]
                    ytmp[p] = y[p] + c[i] * h * y[v] + h2 * acc
                else:  # the step's end: solution and error estimate
                    ap = 0.0
                    av = 0.0
                    ep = 0.0
                    ev = 0.0
                    for j in range(s):
                        ap += b[j] * k[j, v]
                        av += b[s + j] * k[j, v]
                        ep += e[j] * k[j, v]
                        ev += e[s + j] * k[j, v]
                    y1[p] = y[p] + h * y[v] + h2 * ap
                    y1[v] = y[v] + h * av
                    err[p] = h2 * ep
                    err[v] = h * ev
            if i < s:
                ytmp[o + 6] = y[o + 6] + c[i] * h * f0[o + 6]
            else:
                am = 0.0
                for j in range(s):
                    am += b[s + j] * k[j, o + 6]
                y1[o + 6] = y[o + 6] + h * am
                err[o + 6] = 0.0
                for jj in range(npar):
                    q = o + 43 + 7 * jj + 6
                    y1[q] = y[q]
                    err[q] = 0.0
        if i < s:
            rhs_core(t + c[i] * h, ytmp, k[i], nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0, cheb_seg,
                     thr, wr, wv, wk, ext)


@njit(cache=True, _nrt=False, inline="always", error_model="numpy")
def _accepted(t, y, f0, nsteps, nsc, nd, model, m_min, check_impact, record, out_t, out_y, out_f, wr):
    """After an accepted step: record the boundary, then the mass and impact checks. Returns
    ``(ST_DONE, -1, -2)`` when the integration may go on, else ``(ST_MASS or ST_IMPACT, sc, body)``."""
    n = y.shape[0]
    if record:
        out_t[nsteps] = t
        for q in range(n):
            out_y[nsteps, q] = y[q]
            out_f[nsteps, q] = f0[q]
    for sc in range(nsc):
        if y[sc * nd + 6] < m_min[sc]:
            return ST_MASS, sc, -2
    if check_impact:
        # body positions in wr are those at t (from the right-hand side just evaluated)
        sc, body = impact_check_wr(y, nsc, nd, model[1], model[3], model[4], wr)
        if sc >= 0:
            return ST_IMPACT, sc, body
    return ST_DONE, -1, -2


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def integrate(a, b, e, c, order, t, y, h, t_end, nsc, nd, model,
              tol, hmin, hmax, max_attempts, stop_if_violated, err_ctrl,
              max_steps, m_min, check_impact, record, out_t, out_y, out_f):
    """Integrate ``y`` (modified in place) from ``t`` towards ``t_end``.

    Parameters
    ----------
    a, b, e, c, order
        Tableau (see :mod:`missionseq.kernels.tableaus`); a negative ``order`` marks a
        Runge-Kutta-Nystrom tableau (:func:`rkn_step`).
    t : float
        Start epoch, TDB s.
    y : float64[n]
        Stacked state (``nsc * nd``); overwritten with the final state.
    h : float
        Trial step magnitude, s (sign is taken from ``t_end - t``).
    t_end : float
        Epoch to stop at, TDB s.
    nsc, nd : int
        Number of spacecraft and numbers per spacecraft.
    model : tuple
        Force model (see :mod:`missionseq.kernels.rhs`).
    tol, hmin, hmax : float
        Accuracy, MinStep, MaxStep (s).
    max_attempts : int
        MaxStepAttempts.
    stop_if_violated : bool
        StopIfAccuracyIsViolated.
    err_ctrl : int
        Error-control code (``ERR_*``).
    max_steps : int
        Stop after this many accepted steps (``ST_CHUNK``).
    m_min : float64[nsc]
        Mass limit per spacecraft (kg); ``-inf`` disables the check.
    check_impact : bool
        Check for surface impact after every accepted step.
    record : bool
        Write step boundaries to ``out_*`` (rows ``0..nsteps``); else they are untouched.
    out_t : float64[max_steps + 1]
    out_y, out_f : float64[max_steps + 1, n]
        State and derivative at the boundaries of the accepted steps.

    Returns
    -------
    status : int
        ``ST_*``.
    nsteps : int
        Accepted steps taken.
    t : float
        Epoch reached.
    h_next : float
        Step magnitude to use next, s.
    info : int
        Spacecraft index for ``ST_IMPACT`` / ``ST_MASS`` (body index in ``info2``).
    info2 : int
        Body index for ``ST_IMPACT`` (-1 central body, k point mass).
    """
    n = y.shape[0]
    k = np.empty((b.shape[0], n))
    ytmp = np.empty(n)
    y1 = np.empty(n)
    err = np.empty(n)
    f0 = np.empty(n)
    return _integrate_core(a, b, e, c, order, t, y, h, t_end, nsc, nd, model, tol, hmin, hmax,
                           max_attempts, stop_if_violated, err_ctrl, max_steps, m_min, check_impact,
                           record, out_t, out_y, out_f, k, ytmp, y1, err, f0)


@njit(cache=True, _nrt=False, error_model="numpy", fastmath={"contract"})
def _integrate_core(a, b, e, c, order, t, y, h, t_end, nsc, nd, model, tol, hmin, hmax,
                    max_attempts, stop_if_violated, err_ctrl, max_steps, m_min, check_impact,
                    record, out_t, out_y, out_f, k, ytmp, y1, err, f0):
    """:func:`integrate` on given work arrays ``k`` (stages, n) and ``ytmp, y1, err, f0`` (n,).

    Compiled without numba's reference counting (``_nrt=False``: it allocates nothing), so the
    step loop issues no atomic incref/decref calls on the arrays it passes around.
    """
    mu_c = model[0]
    pm_mu = model[2]
    pm_tab = model[3]
    cheb = model[5]
    cheb_t0 = model[6]
    cheb_seg = model[7]
    thr = model[8]
    wr = model[9]
    wv = model[10]
    wk = model[11]
    ext = model[12]
    n = y.shape[0]
    direction = 1.0 if t_end >= t else -1.0
    h = abs(h)
    rhs_core(t, y, f0, nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0, cheb_seg, thr, wr, wv, wk, ext)
    if record:
        out_t[0] = t
        for q in range(n):
            out_y[0, q] = y[q]
            out_f[0, q] = f0[q]
    nsteps = 0
    nystrom = order < 0  # a Runge-Kutta-Nystrom tableau (tableaus.py marks it with a negative order)
    inc_pow = 1.0 / abs(order)
    dec_pow = 1.0 / (abs(order) - 1)
    while True:
        remaining = (t_end - t) * direction
        if remaining <= 0.0:
            return ST_DONE, nsteps, t, h, -1, -2
        if nsteps >= max_steps:
            return ST_CHUNK, nsteps, t, h, -1, -2
        if h < hmin:
            h = hmin
        if h > hmax:
            h = hmax
        attempts = 0
        while True:
            final = False
            h_try = h
            if h >= remaining or remaining - h < 1e-9 * max(1.0, abs(t)):
                h_try = remaining
                final = True
            else:
                # step over exactly the representable interval [t, fl(t + h)]: epochs are TDB
                # seconds (ulp 1.2e-7 s in 2025), and without this each step would add up to half
                # an ulp of disagreement between the elapsed time and what was integrated (mass
                # flow, thrust) - the final step already spans exactly t_end - t
                h_try = abs((t + direction * h_try) - t)
            if nystrom:
                rkn_step(a, b, e, c, t, y, direction * h_try, f0, nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0,
                         cheb_seg, thr, wr, wv, wk, ext, k, ytmp, y1, err)
            else:
                rk_step(a, b, e, c, t, y, direction * h_try, f0, nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0,
                        cheb_seg, thr, wr, wv, wk, ext, k, ytmp, y1, err)
            if err_ctrl == ERR_NONE:
                h_next = h
                break
            en = _error_norm(err, y, y1, nsc, nd, err_ctrl)
            if en > tol:
                if h_try <= hmin:
                    if stop_if_violated:
                        return ST_ACCURACY, nsteps, t, h, -1, -2
                    h_next = h
                    break
                if final and h_try < h:
                    h = h_try
                h = _SIGMA * h * (tol / en) ** dec_pow
                if h < hmin:
                    h = hmin
                attempts += 1
                if attempts >= max_attempts:
                    return ST_ATTEMPTS, nsteps, t, h, -1, -2
                continue
            if en > 0.0:
                h_next = _SIGMA * h_try * (tol / en) ** inc_pow
            else:
                h_next = hmax
            if final and h_next < h:
                h_next = h
            break
        if final:
            t = t_end
        else:
            t = t + direction * h_try
        for q in range(n):
            y[q] = y1[q]
        h = h_next
        nsteps += 1
        rhs_core(t, y, f0, nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0, cheb_seg, thr, wr, wv, wk, ext)
        st, sc, body = _accepted(t, y, f0, nsteps, nsc, nd, model, m_min, check_impact, record, out_t, out_y,
                                 out_f, wr)
        if st != ST_DONE:
            return st, nsteps, t, h, sc, body


@njit(cache=True)
def integrate_batch(a, b, e, c, order, t0, ys, h0, t_end, nd, model,
                    tol, hmin, hmax, max_attempts, stop_if_violated, err_ctrl, max_steps):
    """Propagate many single-spacecraft states ``ys`` (m, nd) from ``t0`` to ``t_end`` in place.

    Each row has its own step control (as separate runs would). Returns the status per row
    (``ST_*``); thrust rows of ``model`` must refer to spacecraft 0.
    """
    m = ys.shape[0]
    status = np.empty(m, dtype=np.int64)
    dummy_t = np.empty(1)
    dummy = np.empty((1, nd))
    m_min = np.full(1, -np.inf)
    for i in range(m):
        y = ys[i].copy()
        st, _, _, _, _, _ = integrate(a, b, e, c, order, t0, y, h0, t_end, 1, nd, model,
                                      tol, hmin, hmax, max_attempts, stop_if_violated, err_ctrl,
                                      max_steps, m_min, False, False, dummy_t, dummy, dummy)
        ys[i, :] = y
        status[i] = st
    return status


#: GMAT's AdamsBashforthMoulton weights (AdamsBashforthMoulton.cpp): predictor on f_{n-3..n},
#: corrector on f_{n-2..n} and f(predicted); Milne's error factor 19/270
_AB4 = (-9.0 / 24.0, 37.0 / 24.0, -59.0 / 24.0, 55.0 / 24.0)
_AM4 = (1.0 / 24.0, -5.0 / 24.0, 19.0 / 24.0, 9.0 / 24.0)
_ABM_EE = 19.0 / 270.0


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def integrate_abm(a, b, e, c, t, y, h, t_end, nsc, nd, model, tol, hmin, hmax, max_attempts, stop_if_violated,
                  err_ctrl, max_steps, m_min, check_impact, record, out_t, out_y, out_f, lower, target):
    """GMAT's AdamsBashforthMoulton (``PredictorCorrector::Step``): a 4th-order Adams predictor and
    corrector (PECE) on four equally spaced derivatives, started (and restarted after every step
    change) with steps of the RungeKutta89 tableau ``a, b, e, c`` of the same size.

    The error estimate is ``19/270 |corrected - predicted|`` in the force model's norm; above
    ``tol`` (Accuracy) the step is retried with ``h (target/err)^(1/4)``; below ``lower``
    (LowerError) the step grows to that size, at most doubled; either change restarts the history.
    The last step to ``t_end`` is a RungeKutta89 step. Returns what :func:`integrate` returns.
    """
    n = y.shape[0]
    k = np.empty((b.shape[0], n))
    ytmp = np.empty(n)
    y1 = np.empty(n)
    err = np.empty(n)
    f0 = np.empty(n)
    hist = np.empty((4, n))
    yp = np.empty(n)
    fp = np.empty(n)
    mu_c = model[0]
    pm_mu = model[2]
    pm_tab = model[3]
    cheb = model[5]
    cheb_t0 = model[6]
    cheb_seg = model[7]
    thr = model[8]
    wr = model[9]
    wv = model[10]
    wk = model[11]
    ext = model[12]
    direction = 1.0 if t_end >= t else -1.0
    h = min(max(abs(h), hmin), hmax)
    rhs_core(t, y, f0, nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0, cheb_seg, thr, wr, wv, wk, ext)
    if record:
        out_t[0] = t
        for q in range(n):
            out_y[0, q] = y[q]
            out_f[0, q] = f0[q]
    for q in range(n):
        hist[3, q] = f0[q]
    nhist = 1
    nsteps = 0
    attempts = 0
    while True:
        remaining = (t_end - t) * direction
        if remaining <= 0.0:
            return ST_DONE, nsteps, t, h, -1, -2
        if nsteps >= max_steps:
            return ST_CHUNK, nsteps, t, h, -1, -2
        final = h >= remaining or remaining - h < 1e-9 * max(1.0, abs(t))
        h_try = remaining if final else abs((t + direction * h) - t)
        if final or nhist < 4:  # a RungeKutta89 step: the start-up or the last one
            rk_step(a, b, e, c, t, y, direction * h_try, f0, nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0,
                    cheb_seg, thr, wr, wv, wk, ext, k, ytmp, y1, err)
            en = _error_norm(err, y, y1, nsc, nd, err_ctrl) if err_ctrl != ERR_NONE else 0.0
            if en > tol:
                if h_try <= hmin and stop_if_violated:
                    return ST_ACCURACY, nsteps, t, h, -1, -2
                if h_try > hmin:
                    h = max(hmin, _SIGMA * h_try * (tol / en) ** (1.0 / 8.0))
                    nhist = 1
                    attempts += 1
                    if attempts >= max_attempts:
                        return ST_ATTEMPTS, nsteps, t, h, -1, -2
                    continue
        else:  # predict, evaluate, correct
            for q in range(n):
                acc = 0.0
                for i in range(4):
                    acc += _AB4[i] * hist[i, q]
                yp[q] = y[q] + direction * h_try * acc
            rhs_core(t + direction * h_try, yp, fp, nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0, cheb_seg,
                     thr, wr, wv, wk, ext)
            for q in range(n):
                acc = _AM4[3] * fp[q]
                for i in range(3):
                    acc += _AM4[i] * hist[i + 1, q]
                y1[q] = y[q] + direction * h_try * acc
                err[q] = _ABM_EE * (y1[q] - yp[q])
            en = _error_norm(err, y, y1, nsc, nd, err_ctrl) if err_ctrl != ERR_NONE else 0.0
            if en > tol:
                if h_try <= hmin:
                    if stop_if_violated:
                        return ST_ACCURACY, nsteps, t, h, -1, -2
                else:
                    h = min(max(hmin, h_try * (target / en) ** 0.25), hmax)
                    nhist = 1
                    attempts += 1
                    if attempts >= max_attempts:
                        return ST_ATTEMPTS, nsteps, t, h, -1, -2
                    continue
        # accepted
        attempts = 0
        t = t_end if final else t + direction * h_try
        for q in range(n):
            y[q] = y1[q]
        nsteps += 1
        rhs_core(t, y, f0, nsc, nd, mu_c, pm_mu, pm_tab, cheb, cheb_t0, cheb_seg, thr, wr, wv, wk, ext)
        if nhist == 4 and 0.0 < en < lower:  # too accurate: grow (at most double) and restart
            h = min(min(h_try * (target / en) ** 0.25, 2.0 * h_try), hmax)
            nhist = 1
        else:
            for i in range(3):
                for q in range(n):
                    hist[i, q] = hist[i + 1, q]
            nhist = min(nhist + 1, 4)
        for q in range(n):
            hist[3, q] = f0[q]
        st, sc, body = _accepted(t, y, f0, nsteps, nsc, nd, model, m_min, check_impact, record, out_t, out_y,
                                 out_f, wr)
        if st != ST_DONE:
            return st, nsteps, t, h, sc, body
