"""Tracking schedules, the batch least-squares information matrix, the formal covariance, and a
batch least-squares estimator.

Estimated parameters: the spacecraft's Cartesian state ``x0`` (6) at the estimation epoch ``t0``,
followed by one constant bias per solved-for ``(station, measurement type)``. For measurement
``i`` at ``t_i``::

    H_i = [ H̃_i Φ(t_i, t0) | ∂z_i/∂b ]        (∂z_i/∂b = 1 for its own bias, 0 otherwise)
    Λ   = P̄⁻¹ + Σ H_iᵀ W_i H_i,  W_i = 1/σ_i²  (P̄⁻¹ = 0 for parameters without a priori)
    P   = Λ⁻¹                                  (formal covariance at t0)
    P(t) = Φ(t, t0) P_xx Φ(t, t0)ᵀ             (state block mapped to another epoch)

The package knows nothing of scripts or propagators: trajectories (states and STMs at the tracking
epochs) are given as arrays, or for the estimator as a callable ``x0 -> (states, stms)``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionseq.od.errors import ODError
from missionseq.od.measurements import MEASUREMENT_TYPES, elevation_deg, measure
from missionseq.od.stations import GroundStation

__all__ = ["Strand", "TrackingGeometry", "Observations", "schedule", "design", "information_matrix",
           "formal_covariance", "map_covariance", "simulate", "batch_least_squares", "EstimateResult",
           "apriori_information",
           "sample_times"]

#: information matrices whose scaled smallest/largest eigenvalue ratio is below this are singular
SINGULAR_RCOND = 1e-13


@dataclass(frozen=True)
class Strand:
    """One station tracking the spacecraft with some measurement types.

    ``sigma[j]`` is the noise (1-σ) of ``kinds[j]`` in its unit (km, km/s, deg); ``bias[j]`` the
    true bias added by :func:`simulate`; ``solve_bias[j]`` whether a constant bias of that type is
    estimated, with a priori σ ``bias_sigma[j]`` (``inf``: no a priori).
    """

    station: GroundStation
    kinds: tuple[str, ...]
    sigma: tuple[float, ...]
    bias: tuple[float, ...] = ()
    solve_bias: tuple[bool, ...] = ()
    bias_sigma: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.kinds)
        for k in self.kinds:
            if k not in MEASUREMENT_TYPES:
                raise ODError(f"station {self.station.name}: unknown measurement type {k!r}")
        if len(self.sigma) != n or any(not s > 0 for s in self.sigma):
            raise ODError(f"station {self.station.name}: every measurement type needs a noise sigma > 0")
        object.__setattr__(self, "bias", tuple(self.bias) or (0.0,) * n)
        object.__setattr__(self, "solve_bias", tuple(self.solve_bias) or (False,) * n)
        object.__setattr__(self, "bias_sigma", tuple(self.bias_sigma) or (np.inf,) * n)


def sample_times(t_start: float, t_end: float, step: float) -> NDArray[np.float64]:
    """``t_start, t_start + step, ...`` up to and including ``t_end`` (within 1e-6 s)."""
    if not step > 0:
        raise ODError(f"the measurement time step must be > 0 s, not {step:g}")
    if t_end < t_start:
        raise ODError("the tracking span ends before it starts")
    n = int(np.floor((t_end - t_start) / step + 1e-9)) + 1
    return t_start + step * np.arange(n)


@dataclass
class TrackingGeometry:
    """Station states at the tracking epochs (they do not depend on the estimate)."""

    times: NDArray[np.float64]
    strands: tuple[Strand, ...]
    station_rv: list[NDArray[np.float64]]
    station_enu: list[NDArray[np.float64]]

    @classmethod
    def build(cls, strands: Sequence[Strand], times: ArrayLike) -> "TrackingGeometry":
        t = np.atleast_1d(np.asarray(times, dtype=float))
        rv, enu = [], []
        for s in strands:
            a, b = s.station.inertial(t)
            rv.append(a)
            enu.append(b)
        return cls(t, tuple(strands), rv, enu)

    def bias_columns(self) -> list[tuple[int, int]]:
        """``(strand, kind)`` of each solved-for bias, in parameter order (after the 6 states)."""
        return [(i, j) for i, s in enumerate(self.strands) for j, b in enumerate(s.solve_bias) if b]

    def parameter_names(self) -> list[str]:
        """Names of the estimated parameters: the state, then each bias (``'<station> <type> bias'``)."""
        return ["X", "Y", "Z", "VX", "VY", "VZ"] + [f"{self.strands[i].station.name} {self.strands[i].kinds[j]} bias"
                                                    for i, j in self.bias_columns()]

    def observed(self, obs: "Observations") -> "TrackingGeometry":
        """The same geometry without the solved-for biases of types a station never measured in
        ``obs`` (such a bias is decoupled from everything else and cannot be estimated)."""
        strands = []
        for i, s in enumerate(self.strands):
            seen = tuple(b and bool(np.any((obs.strand == i) & (obs.kind == j))) for j, b in enumerate(s.solve_bias))
            strands.append(Strand(s.station, s.kinds, s.sigma, s.bias, seen, s.bias_sigma))
        return TrackingGeometry(self.times, tuple(strands), self.station_rv, self.station_enu)


@dataclass
class Observations:
    """Measurements: row ``i`` is of type ``kinds[kind[i]]`` of ``strand[i]`` at ``times[grid[i]]``."""

    grid: NDArray[np.int64]
    strand: NDArray[np.int64]
    kind: NDArray[np.int64]
    sigma: NDArray[np.float64]
    value: NDArray[np.float64]
    #: per strand: list of passes (start epoch, end epoch, number of epochs)
    passes: list[list[tuple[float, float, int]]] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.grid)

    def counts(self, geometry: TrackingGeometry) -> dict[str, dict[str, int]]:
        """Number of measurements per station and type."""
        out: dict[str, dict[str, int]] = {}
        for i, s in enumerate(geometry.strands):
            row = out.setdefault(s.station.name, {})
            for j, k in enumerate(s.kinds):
                row[k] = row.get(k, 0) + int(np.count_nonzero((self.strand == i) & (self.kind == j)))
        return out


def _passes(t: NDArray[np.float64], visible: NDArray[np.bool_]) -> list[tuple[float, float, int]]:
    out = []
    idx = np.flatnonzero(visible)
    if idx.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[0], breaks + 1])
    ends = np.concatenate([breaks, [idx.size - 1]])
    for a, b in zip(starts, ends):
        out.append((float(t[idx[a]]), float(t[idx[b]]), int(b - a + 1)))
    return out


def schedule(geometry: TrackingGeometry, sc_rv: NDArray[np.float64]) -> Observations:
    """The measurements taken along the trajectory ``sc_rv`` (K, 6) at ``geometry.times``: every
    epoch at which the spacecraft is at or above a station's elevation mask gives one measurement
    of each of that station's types. Values are the noise-free computed ones (bias included)."""
    sc_rv = np.asarray(sc_rv, dtype=float).reshape(-1, 6)
    grid, strand, kind, sigma, value, passes = [], [], [], [], [], []
    for i, s in enumerate(geometry.strands):
        el = elevation_deg(sc_rv, geometry.station_rv[i], geometry.station_enu[i])
        visible = el >= s.station.min_elevation_deg
        passes.append(_passes(geometry.times, visible))
        idx = np.flatnonzero(visible)
        for j, k in enumerate(s.kinds):
            z, _ = measure(k, sc_rv[idx], geometry.station_rv[i][idx], geometry.station_enu[i][idx])
            grid.append(idx)
            strand.append(np.full(idx.size, i))
            kind.append(np.full(idx.size, j))
            sigma.append(np.full(idx.size, s.sigma[j]))
            value.append(z + s.bias[j])
    cat = (lambda xs, dt: np.concatenate(xs).astype(dt) if xs else np.empty(0, dt))
    obs = Observations(cat(grid, np.int64), cat(strand, np.int64), cat(kind, np.int64), cat(sigma, float),
                       cat(value, float), passes)
    order = np.lexsort((obs.kind, obs.strand, obs.grid))
    return Observations(obs.grid[order], obs.strand[order], obs.kind[order], obs.sigma[order], obs.value[order],
                        passes)


def design(geometry: TrackingGeometry, obs: Observations, sc_rv: NDArray[np.float64],
           stm: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Computed measurements (m,) (without biases) and the design matrix ``H`` (m, 6 + n_bias):
    ``H̃ Φ(t_i, t0)`` for the state, 1 in the column of the row's solved-for bias."""
    sc_rv = np.asarray(sc_rv, dtype=float).reshape(-1, 6)
    stm = np.asarray(stm, dtype=float).reshape(-1, 6, 6)
    cols = {c: 6 + n for n, c in enumerate(geometry.bias_columns())}
    m = len(obs)
    z = np.empty(m)
    H = np.zeros((m, 6 + len(cols)))
    for i, s in enumerate(geometry.strands):
        for j, k in enumerate(s.kinds):
            rows = np.flatnonzero((obs.strand == i) & (obs.kind == j))
            if rows.size == 0:
                continue
            g = obs.grid[rows]
            zk, Hk = measure(k, sc_rv[g], geometry.station_rv[i][g], geometry.station_enu[i][g])
            z[rows] = zk
            H[rows, :6] = np.einsum("ki,kij->kj", Hk, stm[g])
            if (i, j) in cols:
                H[rows, cols[(i, j)]] = 1.0
    return z, H


def apriori_information(geometry: TrackingGeometry, P0: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """``P̄⁻¹`` of the parameter vector: the state block from ``P0`` (6x6, None: no a priori), the
    bias diagonal from each bias's a priori σ (``inf``: none)."""
    nb = len(geometry.bias_columns())
    out = np.zeros((6 + nb, 6 + nb))
    if P0 is not None:
        P0 = np.asarray(P0, dtype=float)
        try:
            out[:6, :6] = np.linalg.inv(P0)
        except np.linalg.LinAlgError as exc:
            raise ODError("the a priori covariance is singular; it cannot be used as information") from exc
    for n, (i, j) in enumerate(geometry.bias_columns()):
        sb = geometry.strands[i].bias_sigma[j]
        if np.isfinite(sb) and sb > 0:
            out[6 + n, 6 + n] = 1.0 / sb**2
    return out


def information_matrix(H: NDArray[np.float64], sigma: NDArray[np.float64],
                       prior: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """``Λ = P̄⁻¹ + Hᵀ W H`` with ``W = diag(1/σ²)``."""
    Hw = H / np.asarray(sigma, dtype=float)[:, None]
    lam = Hw.T @ Hw
    if prior is not None:
        lam = lam + prior
    return 0.5 * (lam + lam.T)


def formal_covariance(lam: NDArray[np.float64], names: Sequence[str] | None = None) -> NDArray[np.float64]:
    """``P = Λ⁻¹``, refused (:class:`ODError`) when the tracking does not determine every parameter.

    The test is on the unit-free scaled matrix ``D Λ D`` (``D = diag(Λ_ii^-1/2)``): its condition
    number must stay below ``1 / SINGULAR_RCOND``. ``names`` name the parameters in messages."""
    lam = np.asarray(lam, dtype=float)
    d = np.sqrt(np.diag(lam))
    if not np.all(d > 0):
        bad = [names[i] if names else str(i) for i in np.flatnonzero(~(d > 0))]
        raise ODError(f"the measurements carry no information on {', '.join(bad)}: the tracking does not "
                      "determine the orbit (add measurements, stations or an a priori covariance)")
    scaled = lam / np.outer(d, d)
    w = np.linalg.eigvalsh(scaled)
    if w[0] <= SINGULAR_RCOND * w[-1]:
        cond = f"scaled condition number {w[-1] / w[0]:.3g}" if w[0] > 0 else "rank deficient"
        raise ODError(f"the information matrix is singular ({cond}): the tracking does not determine the orbit "
                      "(add measurements, stations or an a priori covariance)")
    L = np.linalg.cholesky(scaled)
    inv = np.linalg.inv(L)
    P = (inv.T @ inv) / np.outer(d, d)
    return 0.5 * (P + P.T)


def map_covariance(P: NDArray[np.float64], stm: NDArray[np.float64]) -> NDArray[np.float64]:
    """``Φ P Φᵀ`` (6x6 or the state block of a larger ``P``)."""
    P = np.asarray(P, dtype=float)[:6, :6]
    out = stm @ P @ stm.T
    return 0.5 * (out + out.T)


def simulate(obs: Observations, rng: np.random.Generator) -> Observations:
    """A copy of ``obs`` with Gaussian noise of each row's σ added to its value."""
    noisy = obs.value + rng.standard_normal(len(obs)) * obs.sigma
    return Observations(obs.grid, obs.strand, obs.kind, obs.sigma, noisy, obs.passes)


@dataclass
class EstimateResult:
    """Outcome of :func:`batch_least_squares`: the estimated state at t0 and biases, the formal
    covariance of all parameters (``covariance``) and of the state (``state_covariance``)."""

    state: NDArray[np.float64]
    biases: NDArray[np.float64]
    covariance: NDArray[np.float64]
    iterations: int
    converged: bool
    weighted_rms: float
    history: list[float]

    @property
    def state_covariance(self) -> NDArray[np.float64]:
        return self.covariance[:6, :6]


def _residuals(geometry: TrackingGeometry, obs: Observations, z: NDArray[np.float64]) -> NDArray[np.float64]:
    y = obs.value - z
    for i, s in enumerate(geometry.strands):
        for j, k in enumerate(s.kinds):
            if k == "Azimuth":
                rows = (obs.strand == i) & (obs.kind == j)
                y[rows] = (y[rows] + 180.0) % 360.0 - 180.0
    return y


def batch_least_squares(trajectory: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
                        x0: ArrayLike, geometry: TrackingGeometry, obs: Observations, *,
                        apriori_state: ArrayLike | None = None, apriori_covariance: ArrayLike | None = None,
                        max_iterations: int = 15, tolerance: float = 1e-3,
                        relative_tolerance: float = 1e-4) -> EstimateResult:
    """Iterated (Gauss-Newton) batch least squares.

    ``trajectory(x)`` returns the states (K, 6) and STMs ``Φ(t_k, t0)`` (K, 6, 6) at
    ``geometry.times`` from the state ``x`` at ``t0``. Starting from ``x0`` (and zero biases), each
    iteration solves ``Λ δ = P̄⁻¹(x̄ − x) + Hᵀ W y`` (``y`` the residuals); it stops when the
    correction's Mahalanobis size ``sqrt(δᵀ Λ δ)`` falls below ``tolerance`` (converged: the step is
    that fraction of the formal 1-σ; the default 1e-3 sits above the integrator's noise), or when the
    weighted RMS of the residuals changed by less than ``relative_tolerance`` (GMAT's
    ``RelativeTol``) from the previous iterate, or after ``max_iterations`` (not converged). ``apriori_state`` defaults to ``x0``; without ``apriori_covariance`` the
    state has no a priori information (bias a prioris come from the strands).
    """
    nb = len(geometry.bias_columns())
    x = np.concatenate([np.asarray(x0, dtype=float).reshape(6), np.zeros(nb)])
    xbar = np.concatenate([np.asarray(x0 if apriori_state is None else apriori_state, dtype=float).reshape(6),
                           np.zeros(nb)])
    prior = apriori_information(geometry, None if apriori_covariance is None else np.asarray(apriori_covariance))
    history: list[float] = []
    converged = False
    lam = prior
    w = 1.0 / obs.sigma
    it = 0
    for it in range(1, max_iterations + 1):
        states, stm = trajectory(x[:6])
        z, H = design(geometry, obs, states, stm)
        y = _residuals(geometry, obs, z + H[:, 6:] @ x[6:])
        history.append(float(np.sqrt(np.mean((y * w) ** 2))))
        if len(history) > 1 and abs(history[-1] - history[-2]) <= relative_tolerance * history[-2]:
            converged = True  # the previous correction changed nothing that the data can see
            break
        lam = information_matrix(H, obs.sigma, prior)
        rhs = prior @ (xbar - x) + H.T @ (y * w * w)
        P = formal_covariance(lam)
        delta = P @ rhs
        x = x + delta
        if np.sqrt(max(float(delta @ lam @ delta), 0.0)) < tolerance:
            converged = True
            break
    return EstimateResult(x[:6].copy(), x[6:].copy(), formal_covariance(lam), it, converged,
                          history[-1] if history else float("nan"), history)
