"""Estimators of tracking data with light time: iterated batch least squares and an extended
Kalman filter with state-noise compensation (SNC).

Both estimate ``p = [x (6), station biases, oscillator bias, drift]`` (see
:class:`missionseq.od.tracking.Layout`) and return it with its covariance at a chosen epoch.

Batch (Gauss-Newton, as :func:`missionseq.od.batch.batch_least_squares`)::

    H_i = [ H̃_i Φ(t̂_i, t0) | ∂z_i/∂p ],  Λ = P̄⁻¹ + Σ H_iᵀ H_i / σ_i²,  Λ δ = P̄⁻¹(p̄ − p) + Σ H_iᵀ y_i / σ_i²

EKF (Tapley, Schutz & Born §4.7-4.9): the reference is the current estimate; between measurement
epochs the state is propagated with its STM and ``P ← Φ P Φᵀ + Q``, with the SNC process noise of a
white acceleration of spectral density ``diag(q)`` (``q = AccelNoiseSigma²``, km²/s³)::

    Q(Δt) = [[Δt³/3 q̃, Δt²/2 q̃], [Δt²/2 q̃, Δt q̃]]     (q̃ = diag(q) in inertial axes)

and each epoch's measurements update it (Joseph form)::

    K = P Hᵀ (H P Hᵀ + R)⁻¹,  x ← x + K y,  P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ

Consider parameters ``c`` (a priori 0, covariance ``P_cc``; Tapley, Schutz & Born §6.3) are not
estimated. The batch solves for ``p`` as if ``c = 0`` and reports the consider covariance::

    P_x = Λ⁻¹ (data noise only),  S = −P_x H_pᵀ W H_c,  P_c = P_x + S P_cc Sᵀ

The filter is a Schmidt-Kalman (consider) filter: ``c`` is kept in the covariance (its cross
covariance with ``p`` carried by ``Φ`` and the updates) and the gain's ``c`` rows are zero, so the
Joseph update above (valid for any gain) gives the covariance of the consider filter's error.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from missionseq.od.batch import formal_covariance
from missionseq.od.errors import ODError
from missionseq.od.lighttime import C_KM_S
from missionseq.od.tracking import Layout, Rows, evaluate, model, settled, wrap_residuals

__all__ = ["Estimate", "consider_covariance", "batch_estimate", "ekf_estimate", "snc_process_noise", "map_estimate", "transmit_step",
           "PREDICT_STEP"]

#: ``x (6,) -> trajectory`` where a trajectory maps epochs (k,) to states (k, 6) and STMs Φ(t, t0) (k, 6, 6)
TrajectoryFactory = Callable[[NDArray[np.float64]], Callable]
#: ``(t_a, x_a, t_b) -> (x_b, Φ(t_b, t_a))``
Stepper = Callable[[float, NDArray[np.float64], float], tuple[NDArray[np.float64], NDArray[np.float64]]]


@dataclass
class Estimate:
    """An estimate ``params`` (state then extra parameters) at ``epoch`` and its covariance."""

    method: str
    epoch: float
    params: NDArray[np.float64]
    covariance: NDArray[np.float64]
    names: list[str]
    converged: bool
    iterations: int
    #: per row: residual (observed − computed, after the estimate; EKF: the pre-update innovation)
    residuals: NDArray[np.float64]
    #: per row: σ the residual is compared with (batch: noise σ; EKF: the innovation's σ)
    residual_sigma: NDArray[np.float64]
    rows: Rows
    history: list[float] = field(default_factory=list)
    #: EKF only: filter epochs, the estimate (n) and covariance (n, n) after each update
    filter_epochs: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    filter_params: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 0)))
    filter_covariances: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 0, 0)))
    #: consider parameters (not estimated): names, a priori covariance ``P_cc`` and the covariance of
    #: ``p`` from the data noise alone (batch: ``Λ⁻¹``; ``covariance`` is then the consider one)
    consider_names: list[str] = field(default_factory=list)
    consider_apriori: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 0)))
    noise_covariance: NDArray[np.float64] | None = None

    @property
    def state(self) -> NDArray[np.float64]:
        return self.params[:6]

    @property
    def state_covariance(self) -> NDArray[np.float64]:
        return self.covariance[:6, :6]

    @property
    def weighted_rms(self) -> float:
        return float(np.sqrt(np.mean((self.residuals / self.residual_sigma) ** 2))) if len(self.rows) else float("nan")


def _prior_information(layout: Layout, P0: NDArray[np.float64] | None) -> NDArray[np.float64]:
    n = 6 + layout.n_extra
    out = np.zeros((n, n))
    if P0 is not None:
        try:
            out[:6, :6] = np.linalg.inv(np.asarray(P0, dtype=float)[:6, :6])
        except np.linalg.LinAlgError as exc:
            raise ODError("the a priori covariance is singular; it cannot be used as information") from exc
    sig = layout.apriori_sigma()
    for n_, s in enumerate(sig):
        if np.isfinite(s) and s > 0:
            out[6 + n_, 6 + n_] = 1.0 / s**2
    return out


def consider_covariance(P: NDArray[np.float64], Hw: NDArray[np.float64], Hcw: NDArray[np.float64],
                        Pcc: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The batch consider covariance ``P_c = P + S P_cc Sᵀ`` and the sensitivity
    ``S = −P H_pᵀ W H_c`` (Tapley, Schutz & Born §6.3), from the data-noise covariance ``P = Λ⁻¹``
    of the solved-for parameters and the whitened partials ``Hw = W^½ H_p``, ``Hcw = W^½ H_c``."""
    S = -P @ (Hw.T @ Hcw)
    Pc = P + S @ np.asarray(Pcc, dtype=float) @ S.T
    return 0.5 * (Pc + Pc.T), S


def batch_estimate(layout: Layout, rows: Rows, trajectory_of: TrajectoryFactory, x0: NDArray[np.float64], *,
                   P0: NDArray[np.float64] | None = None, max_iterations: int = 15, relative_tolerance: float = 1e-4,
                   tolerance: float = 1e-3) -> Estimate:
    """Iterated batch least squares from ``x0`` (the a priori state too) at ``layout.t_ref``.

    Stops when ``sqrt(δᵀΛδ) < tolerance`` (the step is that fraction of the formal 1-σ) or the
    weighted RMS changed by less than ``relative_tolerance`` (GMAT's ``RelativeTol``); otherwise
    after ``max_iterations`` (not converged)."""
    if len(rows) == 0:
        raise ODError("no measurements to estimate from")
    names = layout.names()
    n = len(names)
    p = np.concatenate([np.asarray(x0, dtype=float).reshape(6), np.zeros(layout.n_extra)])
    pbar = p.copy()
    prior = _prior_information(layout, P0)
    B = layout.extra_partials(rows)
    w = 1.0 / rows.sigma
    t_hat, history, converged, it = None, [], False, 0

    def linearise(p, t_hat):
        z, Hx, stm, t_hat, _ = evaluate(layout, rows, trajectory_of(p[:6]), t_hat)
        y = wrap_residuals(layout, rows, rows.value - z - B @ p[6:])
        Hw = np.concatenate([np.einsum("ki,kij->kj", Hx, stm), B], axis=1) * w[:, None]
        return y, Hw, t_hat

    y, Hw, t_hat = linearise(p, t_hat)
    history.append(float(np.sqrt(np.mean((y * w) ** 2))))
    for it in range(1, max_iterations + 1):
        lam = Hw.T @ Hw + prior
        delta = formal_covariance(lam, names) @ (prior @ (pbar - p) + Hw.T @ (y * w))
        p = p + delta
        y, Hw, t_hat = linearise(p, t_hat)
        history.append(float(np.sqrt(np.mean((y * w) ** 2))))
        if (np.sqrt(max(float(delta @ lam @ delta), 0.0)) < tolerance
                or abs(history[-1] - history[-2]) <= relative_tolerance * history[-2]):
            converged = True
            break
    P = formal_covariance(Hw.T @ Hw + prior, names)  # at the final estimate
    out = Estimate("batch", layout.t_ref, p, P, names, converged, it, y, rows.sigma.copy(), rows, history)
    if layout.n_consider:
        Pcc = layout.consider_covariance()
        out.covariance, _ = consider_covariance(P, Hw, layout.extra_partials(rows, consider=True) * w[:, None], Pcc)
        out.noise_covariance, out.consider_names, out.consider_apriori = P, layout.consider_names(), Pcc
    return out


def snc_process_noise(dt: float, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Tapley's SNC ``Q(Δt)`` (6x6) of a white acceleration of spectral density ``q`` (3x3, km²/s³,
    inertial axes). ``|Δt|`` is used: noise is added going backwards too."""
    a = abs(dt)
    out = np.empty((6, 6))
    out[:3, :3] = a**3 / 3.0 * q
    out[:3, 3:] = out[3:, :3] = a**2 / 2.0 * q
    out[3:, 3:] = a * q
    return out


def _groups(rows: Rows) -> list[NDArray[np.int64]]:
    """Row indices grouped by (receive epoch, link), in time order."""
    order = np.lexsort((rows.link, rows.t))
    out, start = [], 0
    for k in range(1, len(order) + 1):
        if k == len(order) or rows.t[order[k]] != rows.t[order[start]] or rows.link[order[k]] != rows.link[order[start]]:
            out.append(order[start:k])
            start = k
    return out


def transmit_step(layout: Layout, sub: Rows, step: Stepper, t: float, x: NDArray[np.float64],
                  tau: float | None) -> tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                                              NDArray[np.float64]]:
    """One filter epoch: the rows ``sub`` of one link at one receive epoch, seen from the state ``x``
    at ``t``. Returns the solved transmit epoch ``t̂`` (started from the receive epoch less ``tau``,
    the link's last light time, or the geometric one), the state and ``Φ(t̂, t)`` there, the computed
    values and ``∂z/∂x(t̂)``."""
    t_r = float(sub.t[0])
    if tau is not None:
        t_hat = t_r - tau
    else:
        s_rv, _ = layout.links[int(sub.link[0])].station.inertial(np.array([t_r]))
        t_hat = t_r - float(np.linalg.norm(x[:3] - s_rv[0, :3])) / C_KM_S
    m = len(sub)
    for _ in range(4):
        xs, Phi = step(t, x, t_hat)
        z, Hx, t2 = model(layout, sub, np.repeat(xs[None], m, 0), np.full(m, t_hat))
        if settled(t2[:1], np.array([t_hat])):
            return t_hat, xs, Phi, z, Hx
        t_hat = float(t2[0])
    raise ODError(f"the light-time solution did not settle at {t_r:.3f} s")


def ekf_estimate(layout: Layout, rows: Rows, step: Stepper, x0: NDArray[np.float64], P0: NDArray[np.float64], *,
                 q: NDArray[np.float64] | None = None, map_epoch: float | None = None) -> Estimate:
    """Extended Kalman filter from ``x0`` with covariance ``P0`` (6x6, of the solved-for parameters,
    or of those and the considered ones) at ``layout.t_ref`` through every row in time order
    (Schmidt-Kalman with consider parameters: ``covariance`` is then the solved-for block); the final estimate is mapped to ``map_epoch`` (default the
    last filter epoch) with the STM (no process noise on that map)."""
    if len(rows) == 0:
        raise ODError("no measurements to estimate from")
    names = layout.names()
    n = len(names)
    nc = layout.n_consider
    N = n + nc  # Schmidt-Kalman: the considered parameters ride along in the covariance only
    P = np.zeros((N, N))
    P0 = np.asarray(P0, dtype=float)
    if P0.shape == (N, N):
        P[:] = P0
    else:
        if P0.shape == (n, n):
            P[:n, :n] = P0
        else:
            P[:6, :6] = P0[:6, :6]
            sig = layout.apriori_sigma()
            if not np.all(np.isfinite(sig)):
                bad = [names[6 + i] for i in np.flatnonzero(~np.isfinite(sig))]
                raise ODError(f"the Kalman filter needs a finite a priori sigma for {', '.join(bad)} (BiasSigma)")
            P[6:n, 6:n] = np.diag(sig**2)
        P[n:, n:] = layout.consider_covariance()
    q = np.zeros((3, 3)) if q is None else np.asarray(q, dtype=float)
    t, x = layout.t_ref, np.asarray(x0, dtype=float).reshape(6).copy()
    p_extra = np.zeros(layout.n_extra)
    B_all = layout.extra_partials(rows)
    C_all = layout.extra_partials(rows, consider=True)
    residual = np.zeros(len(rows))
    res_sigma = np.zeros(len(rows))
    ep, hist_p, hist_P = [], [], []
    tau_last: dict[int, float] = {}
    Phi_full = np.eye(N)
    for g in _groups(rows):
        sub = rows.take(g)
        link = int(sub.link[0])
        t_r = float(sub.t[0])
        t_hat, xs, Phi, z, Hx = transmit_step(layout, sub, step, t, x, tau_last.get(link))
        Phi_full[:6, :6] = Phi
        P = Phi_full @ P @ Phi_full.T
        P[:6, :6] += snc_process_noise(t_hat - t, q)
        B = B_all[g]
        H = np.concatenate([Hx, B, C_all[g]], axis=1)
        y = wrap_residuals(layout, sub, sub.value - z - B @ p_extra)
        R = np.diag(sub.sigma**2)
        S = H @ P @ H.T + R
        K = np.linalg.solve(S, H @ P).T
        K[n:] = 0.0  # considered parameters are not updated
        dx = K[:n] @ y
        x = xs + dx[:6]
        p_extra = p_extra + dx[6:]
        IKH = np.eye(N) - K @ H
        P = IKH @ P @ IKH.T + K @ R @ K.T
        P = 0.5 * (P + P.T)
        residual[g] = y
        res_sigma[g] = np.sqrt(np.diag(S))
        t = t_hat
        tau_last[link] = t_r - t_hat
        ep.append(t)
        hist_p.append(np.concatenate([x, p_extra]))
        hist_P.append(P[:n, :n].copy())
    full_P = P
    P = P[:n, :n]
    est = Estimate("ekf", t, np.concatenate([x, p_extra]), P, names, True, 1, residual, res_sigma, rows,
                   filter_epochs=np.array(ep), filter_params=np.array(hist_p), filter_covariances=np.array(hist_P))
    if nc:
        est.consider_names, est.consider_apriori = layout.consider_names(), full_P[n:, n:].copy()
    if map_epoch is not None and map_epoch != t:
        est = map_estimate(est, step, map_epoch)
    return est


#: longest interval (s) one SNC term covers when a prediction adds process noise
PREDICT_STEP = 600.0


def map_estimate(est: Estimate, step: Stepper, epoch: float, q: NDArray[np.float64] | None = None) -> Estimate:
    """The estimate and its covariance carried to ``epoch`` along the estimated trajectory
    (``Φ P Φᵀ``, extra parameters constant). With ``q`` (a filter's SNC spectral density) the
    prediction adds its process noise, in intervals of at most :data:`PREDICT_STEP`; without it
    none (a batch estimate, or a filter's estimate mapped back)."""
    n = len(est.params)
    F = np.eye(n)
    if q is None or not np.any(q):
        marks = [est.epoch, float(epoch)]
    else:
        k = max(1, int(np.ceil(abs(epoch - est.epoch) / PREDICT_STEP)))
        marks = list(np.linspace(est.epoch, float(epoch), k + 1))
    x, P = est.params[:6].copy(), est.covariance.copy()
    Pn = None if est.noise_covariance is None else est.noise_covariance.copy()
    for ta, tb in zip(marks[:-1], marks[1:]):
        x, Phi = step(ta, x, tb)
        F[:6, :6] = Phi
        P = F @ P @ F.T
        Pn = None if Pn is None else F @ Pn @ F.T
        if q is not None and np.any(q):
            P[:6, :6] += snc_process_noise(tb - ta, q)
            if Pn is not None:
                Pn[:6, :6] += snc_process_noise(tb - ta, q)
    out = Estimate(**{**est.__dict__})
    out.epoch = float(epoch)
    out.params = np.concatenate([x, est.params[6:]])
    out.covariance = 0.5 * (P + P.T)
    out.noise_covariance = None if Pn is None else 0.5 * (Pn + Pn.T)
    return out
