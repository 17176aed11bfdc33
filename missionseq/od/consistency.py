"""Orbit-determination Monte Carlo: estimation errors of an ensemble of simulated-data runs
against the filter's formal covariance, and the normalised estimation error squared (NEES)
against its χ² bounds, per filter epoch (Bar-Shalom, Li & Kirubarajan, *Estimation with
Applications to Tracking and Navigation*, §5.4.2).

For ``N`` runs of an ``n``-parameter estimate, at each epoch ``k``::

    ε_i,k = p̂_i,k − p_i,k (estimate − truth),    NEES_k = (1/N) Σ_i ε_i,kᵀ P_k⁻¹ ε_i,k

``N · NEES_k`` is χ²(N n) when the filter is consistent, so ``NEES_k`` lies inside
``[χ²_{N n}(0.025), χ²_{N n}(0.975)] / N`` at 95 % of the epochs.

Two ensembles:

* :func:`linear_filter_monte_carlo` — the Kalman filter linearised about a reference trajectory
  (the truth's mean): the gains and covariances are computed once (they do not depend on the
  data), each run draws its truth (initial state from the a priori, the biases from their a priori
  σ, the truth's own process noise) and noise, and runs the same recursion on its deviations.
  Exact for the linear model; thousands of runs cost little more than one.
* :func:`ekf_monte_carlo` — the real extended Kalman filter
  (:func:`missionseq.od.estimators.ekf_estimate`) on ``N`` simulated data sets, with the
  nonlinear measurement model and trajectory (truth without process noise).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from missionseq.od.errors import ODError
from missionseq.od.estimators import (Stepper, TrajectoryFactory, _groups, batch_estimate, ekf_estimate,
                                      map_estimate, snc_process_noise, transmit_step)
from missionseq.od.tracking import Layout, Rows

__all__ = ["Consistency", "nees_bounds", "linear_filter_monte_carlo", "ekf_monte_carlo", "batch_monte_carlo",
           "reference_pass"]


def nees_bounds(runs: int, dim: int, level: float = 0.95) -> tuple[float, float]:
    """Two-sided ``level`` bounds of the ensemble-average NEES of ``runs`` runs of ``dim`` states."""
    a = 0.5 * (1.0 - level)
    return float(stats.chi2.ppf(a, runs * dim) / runs), float(stats.chi2.ppf(1.0 - a, runs * dim) / runs)


@dataclass
class Consistency:
    """An OD Monte Carlo: per filter epoch the average NEES and its bounds, the estimation errors of
    every run and the formal σ."""

    method: str
    runs: int
    dim: int
    epochs: NDArray[np.float64]
    #: (K,) ensemble-average NEES per epoch
    nees: NDArray[np.float64]
    bounds: tuple[float, float]
    #: (runs, K, n) estimate − truth;  (K, n) formal σ
    errors: NDArray[np.float64]
    sigma: NDArray[np.float64]
    names: list[str]
    level: float = 0.95
    extra: dict = field(default_factory=dict)

    @property
    def inside(self) -> NDArray[np.bool_]:
        return (self.nees >= self.bounds[0]) & (self.nees <= self.bounds[1])

    @property
    def fraction_inside(self) -> float:
        return float(np.mean(self.inside)) if self.nees.size else float("nan")

    def consistent(self, required: float = 0.95) -> bool:
        """NEES inside its bounds at ``required`` of the epochs or more."""
        return bool(self.nees.size) and self.fraction_inside >= required

    def summary(self) -> dict:
        final = self.errors[:, -1, :]
        return {"method": self.method, "runs": self.runs, "dimension": self.dim, "epochs": int(self.nees.size),
                "level": self.level, "nees_bounds": list(self.bounds), "fraction_inside": self.fraction_inside,
                "consistent": self.consistent(), "nees_mean": float(np.mean(self.nees)),
                "nees_final": float(self.nees[-1]),
                "final_error_rms": dict(zip(self.names, np.sqrt(np.mean(final**2, axis=0)).tolist())),
                "final_sigma": dict(zip(self.names, self.sigma[-1].tolist())), **self.extra}


@dataclass
class Reference:
    """A filter's linearisation along one trajectory: per filter epoch (group of rows) its transmit
    epoch, state, ``Φ`` from the previous epoch and the partials of its rows."""

    groups: list[NDArray[np.int64]]
    epochs: NDArray[np.float64]
    states: NDArray[np.float64]
    phis: list[NDArray[np.float64]]
    H: list[NDArray[np.float64]]
    values: NDArray[np.float64]


def reference_pass(layout: Layout, rows: Rows, step: Stepper, x_ref: NDArray[np.float64]) -> Reference:
    """The trajectory of ``x_ref`` (at ``layout.t_ref``) through every filter epoch of ``rows``,
    without updates: transmit epochs, states, STMs, full partials ``[∂z/∂x | ∂z/∂p]`` and the
    computed values (without the extra parameters)."""
    groups = _groups(rows)
    B_all = layout.extra_partials(rows)
    t, x = layout.t_ref, np.asarray(x_ref, float).reshape(6).copy()
    tau: dict[int, float] = {}
    epochs, states, phis, Hs = [], [], [], []
    values = np.zeros(len(rows))
    for g in groups:
        sub = rows.take(g)
        t_hat, xs, Phi, z, Hx = transmit_step(layout, sub, step, t, x, tau.get(int(sub.link[0])))
        tau[int(sub.link[0])] = float(sub.t[0]) - t_hat
        epochs.append(t_hat)
        states.append(xs)
        phis.append(Phi)
        Hs.append(np.concatenate([Hx, B_all[g]], axis=1))
        values[g] = z
        t, x = t_hat, xs
    return Reference(groups, np.array(epochs), np.array(states), phis, Hs, values)


def _chol(P: NDArray[np.float64]) -> NDArray[np.float64]:
    w, V = np.linalg.eigh(0.5 * (P + P.T))
    if w[0] < -1e-12 * max(w[-1], 0.0):
        raise ODError("the a priori covariance of the Monte Carlo is not positive semi-definite")
    return V * np.sqrt(np.maximum(w, 0.0))


def _full_prior(layout: Layout, P0: NDArray[np.float64]) -> NDArray[np.float64]:
    n = 6 + layout.n_extra
    P0 = np.asarray(P0, float)
    if P0.shape == (n, n):
        return P0.copy()
    sig = layout.apriori_sigma()
    if not np.all(np.isfinite(sig)):
        names = layout.names()
        bad = [names[6 + i] for i in np.flatnonzero(~np.isfinite(sig))]
        raise ODError(f"the Monte Carlo draws every solved-for parameter from its a priori: {', '.join(bad)} "
                      "needs a finite BiasSigma")
    P = np.zeros((n, n))
    P[:6, :6] = P0[:6, :6]
    P[6:, 6:] = np.diag(sig**2)
    return P


def _nees(err: NDArray[np.float64], P: NDArray[np.float64]) -> NDArray[np.float64]:
    """``εᵀ P⁻¹ ε`` of each run (err (runs, n))."""
    return np.einsum("ri,ri->r", err, np.linalg.solve(P, err.T).T)


def linear_filter_monte_carlo(layout: Layout, rows: Rows, step: Stepper, x_ref: NDArray[np.float64],
                              P0: NDArray[np.float64], *, q: NDArray[np.float64] | None = None,
                              truth_q: NDArray[np.float64] | None = None, runs: int = 50, seed: int = 1,
                              level: float = 0.95, reference: Reference | None = None) -> Consistency:
    """``runs`` linearised Kalman filters about the trajectory of ``x_ref``, on the epochs and
    noise σ of ``rows``: truth deviations ``δp₀ ~ N(0, P0)`` (the extra parameters from their
    a priori σ), carried by ``Φ`` with the truth's process noise (SNC ``truth_q``, default the
    filter's ``q``), measured with Gaussian noise; the filter starts from the reference with
    ``P0`` and adds ``Q(q)``. Returns the NEES of every filter epoch."""
    if layout.n_consider:
        raise ODError("the linearised Monte Carlo does not model consider parameters: use MonteCarloMethod = "
                      "Extended")
    ref = reference if reference is not None else reference_pass(layout, rows, step, x_ref)
    P = _full_prior(layout, P0)
    n = P.shape[0]
    q = np.zeros((3, 3)) if q is None else np.asarray(q, float)
    truth_q = q if truth_q is None else np.asarray(truth_q, float)
    rng = np.random.default_rng(seed)
    truth = rng.standard_normal((runs, n)) @ _chol(P).T
    est = np.zeros((runs, n))
    F = np.eye(n)
    t = layout.t_ref
    K_ep = len(ref.groups)
    errors = np.empty((runs, K_ep, n))
    sig = np.empty((K_ep, n))
    nees = np.empty(K_ep)
    for k, g in enumerate(ref.groups):
        dt = ref.epochs[k] - t
        F[:6, :6] = ref.phis[k]
        P = F @ P @ F.T
        P[:6, :6] += snc_process_noise(dt, q)
        truth = truth @ F.T
        est = est @ F.T
        if np.any(truth_q):
            truth[:, :6] += rng.standard_normal((runs, 6)) @ _chol(snc_process_noise(dt, truth_q)).T
        H = ref.H[k]
        R = np.diag(rows.sigma[g] ** 2)
        y = truth @ H.T + rng.standard_normal((runs, len(g))) * rows.sigma[g]
        S = H @ P @ H.T + R
        Kg = np.linalg.solve(S, H @ P).T
        est = est + (y - est @ H.T) @ Kg.T
        IKH = np.eye(n) - Kg @ H
        P = IKH @ P @ IKH.T + Kg @ R @ Kg.T
        P = 0.5 * (P + P.T)
        errors[:, k] = est - truth
        sig[k] = np.sqrt(np.diag(P))
        nees[k] = float(np.mean(_nees(errors[:, k], P)))
        t = ref.epochs[k]
    return Consistency("linearised Kalman filter", runs, n, ref.epochs.copy(), nees, nees_bounds(runs, n, level),
                       errors, sig, layout.names(), level)


def _ensemble(layout, rows, step, x_true, P0, seed, reference):
    """The reference pass, the full a priori ``P̄``, the generator, ``∂z/∂p`` and ``P̄``'s factor."""
    ref = reference if reference is not None else reference_pass(layout, rows, step, x_true)
    P = _full_prior(layout, P0)
    return ref, P, np.random.default_rng(seed), layout.extra_partials(rows), _chol(P)


def _simulated(layout: Layout, rows: Rows, ref: Reference, B, L, rng) -> tuple[Rows, NDArray[np.float64]]:
    """One run's draw: the deviation ``d ~ N(0, P̄)`` (state and extra parameters) and its data;
    the considered parameters' true values are drawn from their a priori σ too (after ``d``)."""
    d = L @ rng.standard_normal(L.shape[0])
    value = ref.values + B @ d[6:]
    if layout.n_consider:
        c = np.sqrt(np.diag(layout.consider_covariance())) * rng.standard_normal(layout.n_consider)
        value = value + layout.extra_partials(rows, consider=True) @ c
    data = Rows(rows.t, rows.link, rows.kind, value + rng.standard_normal(len(rows)) * rows.sigma,
                rows.sigma, rows.line)
    return data, d


def batch_monte_carlo(layout: Layout, rows: Rows, trajectory_of: TrajectoryFactory, step: Stepper,
                      x_true: NDArray[np.float64], P0: NDArray[np.float64], *, runs: int = 50, seed: int = 1,
                      level: float = 0.95, reference: Reference | None = None,
                      compare_ekf: bool = False) -> Consistency:
    """``runs`` batch least-squares estimates (a priori ``P0`` and the extra parameters' σ) on data
    simulated as in :func:`ekf_monte_carlo`; one epoch, ``layout.t_ref``. With ``compare_ekf`` each
    run's data also go through the extended Kalman filter (no process noise), mapped back to
    ``t_ref``: ``extra`` gets the largest and mean ``dᵀ P_batch⁻¹ d`` of the two estimates."""
    ref, P, rng, B, L = _ensemble(layout, rows, step, x_true, P0, seed, reference)
    n = P.shape[0]
    errors = np.empty((runs, 1, n))
    nees = np.empty(runs)
    diffs = []
    sig = None
    truth0 = np.concatenate([np.asarray(x_true, float), np.zeros(n - 6)])
    for i in range(runs):
        data, d = _simulated(layout, rows, ref, B, L, rng)
        x0 = np.asarray(x_true, float) + d[:6]
        b = batch_estimate(layout, data, trajectory_of, x0, P0=P[:6, :6])
        truth = truth0 + np.concatenate([np.zeros(6), d[6:]])
        errors[i, 0] = b.params - truth
        nees[i] = float(errors[i, 0] @ np.linalg.solve(b.covariance, errors[i, 0]))
        sig = np.sqrt(np.diag(b.covariance))
        if compare_ekf:
            e = map_estimate(ekf_estimate(layout, data, step, x0, P), step, layout.t_ref)
            dd = e.params - b.params
            diffs.append(float(dd @ np.linalg.solve(b.covariance, dd)))
    extra = {"ekf_vs_batch_max": max(diffs), "ekf_vs_batch_mean": float(np.mean(diffs))} if diffs else {}
    return Consistency("batch least squares", runs, n, np.array([layout.t_ref]), np.array([nees.mean()]),
                       nees_bounds(runs, n, level), errors, sig[None, :], layout.names(), level, extra=extra)


def ekf_monte_carlo(layout: Layout, rows: Rows, step: Stepper, x_true: NDArray[np.float64], P0: NDArray[np.float64],
                    *, q: NDArray[np.float64] | None = None, runs: int = 50, seed: int = 1, level: float = 0.95,
                    reference: Reference | None = None) -> Consistency:
    """``runs`` extended Kalman filters on data simulated from the truth ``x_true`` (at
    ``layout.t_ref``; no process noise in the truth) at the epochs and noise σ of ``rows``: each
    run starts ``δx₀ ~ N(0, P0)`` off the truth, its true extra parameters drawn from their a priori
    σ. The truth at a run's filter epochs is the reference's, moved along its velocity by the
    (nanosecond-level) difference of the light-time solutions."""
    ref, P, rng, B, L = _ensemble(layout, rows, step, x_true, P0, seed, reference)
    n = P.shape[0]
    K_ep = len(ref.groups)
    errors = np.empty((runs, K_ep, n))
    sig = np.empty((K_ep, n))
    nees_runs = np.empty((runs, K_ep))
    t_spread = 0.0
    for i in range(runs):
        data, d = _simulated(layout, rows, ref, B, L, rng)
        extra_true = d[6:]
        e = ekf_estimate(layout, data, step, np.asarray(x_true, float) + d[:6], P, q=q)
        dt = e.filter_epochs - ref.epochs
        t_spread = max(t_spread, float(np.max(np.abs(dt))))
        truth_x = ref.states.copy()
        truth_x[:, :3] += ref.states[:, 3:] * dt[:, None]
        truth = np.concatenate([truth_x, np.repeat(extra_true[None], K_ep, 0)], axis=1)
        errors[i] = e.filter_params - truth
        for k in range(K_ep):
            nees_runs[i, k] = float(errors[i, k] @ np.linalg.solve(e.filter_covariances[k], errors[i, k]))
        if i == 0:
            sig[:] = np.sqrt(np.einsum("kii->ki", e.filter_covariances))
    return Consistency("extended Kalman filter", runs, n, ref.epochs.copy(), nees_runs.mean(axis=0),
                       nees_bounds(runs, n, level), errors, sig, layout.names(), level,
                       extra={"largest_epoch_difference_s": t_spread})
