"""The result of a covariance analysis (unscented transform, linear covariance, Monte Carlo)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from missionseq.covariance.samples import SampleRecord
from missionseq.covariance.statistics import Interval, bootstrap_intervals, normal_intervals
from missionseq.covariance.validation import EIGEN_TOL, inspect_covariance


@dataclass
class CovarianceResult:
    """Output statistics of a black box under an input distribution.

    Attributes
    ----------
    method : str
        ``"UT"``, ``"LC"`` or ``"MC"``.
    mean : ndarray, shape (m,)
        Output mean (LC: the nominal output ``f(mean)``).
    cov : ndarray, shape (m, m)
        Output covariance.
    sigma : ndarray, shape (m,)
        ``sqrt(diag cov)``; ``nan`` where a variance is negative (see ``indefinite``).
    inputs : ndarray, shape (n, L)
        The points given to ``f`` (sigma points, finite-difference points, samples).
    outputs : ndarray, shape (n, m)
        What ``f`` returned for each (``nan`` rows where it returned nothing).
    ok : ndarray of bool, shape (n,)
        Which points succeeded; only these enter the statistics.
    calls : int
        Black-box evaluations made for this result (including resumed ones).
    failed : int
        Points that failed (raised, did not converge, non-finite output).
    indefinite : bool
        The output covariance has a negative eigenvalue beyond round-off (relative ``1e-10`` on
        its correlation matrix) or a negative variance.
    min_eigenvalue : float
        Smallest eigenvalue of ``cov``.
    success : bool
        Whether the statistics are defined (UT/LC need every point; MC at least two samples).
    message : str
        What was done and excluded, in one sentence.
    warnings : list of str
        Things a reader must know (negative weights, indefinite covariance, failures).
    weights : tuple (Wm, Wc) or None
        UT weights.
    jacobian : ndarray (m, L) or None
        LC sensitivity matrix ``S`` (eq. 3); ``cov = S P S^T``.
    steps : ndarray (L,) or None
        LC finite-difference steps.
    seed : int or None
        MC root seed; sample ``k`` uses ``SeedSequence(seed, spawn_key=(k,))``.
    ddof : int or None
        MC covariance normalisation (``n - ddof``).
    ci95 : dict or None
        MC normal-theory 95 % intervals: ``{"sigma": Interval (m,), "delta": Interval}``.
    ci95_bootstrap : dict or None
        MC percentile-bootstrap 95 % intervals, same keys.
    records : list of SampleRecord
        Everything recorded per point (status, iterations, wall time).
    config : dict
        The method's parameters (for reports).
    """

    method: str
    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    sigma: NDArray[np.float64]
    inputs: NDArray[np.float64]
    outputs: NDArray[np.float64]
    ok: NDArray[np.bool_]
    calls: int
    failed: int
    indefinite: bool
    min_eigenvalue: float
    success: bool
    message: str
    warnings: list[str] = field(default_factory=list)
    weights: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    jacobian: NDArray[np.float64] | None = None
    steps: NDArray[np.float64] | None = None
    seed: int | None = None
    ddof: int | None = None
    ci95: dict[str, Interval] | None = None
    ci95_bootstrap: dict[str, Interval] | None = None
    records: list[SampleRecord] = field(default_factory=list, repr=False)
    config: dict[str, Any] = field(default_factory=dict)

    @property
    def delta(self) -> float:
        """``|delta| = sqrt(trace cov)`` (``nan`` if the trace is negative)."""
        return self.delta_of(range(self.cov.shape[0]))

    def delta_of(self, components: Sequence[int]) -> float:
        """``sqrt`` of the trace of the sub-covariance of some output components."""
        c = list(components)
        tr = float(np.trace(self.cov[np.ix_(c, c)]))
        return float(np.sqrt(tr)) if tr >= 0 else float("nan")

    def intervals_of(self, components: Sequence[int], *, bootstrap: bool = False) -> dict[str, Interval] | None:
        """MC 95 % intervals for a group of output components (``None`` for UT/LC)."""
        if self.method != "MC" or not self.success:
            return None
        Y = self.outputs[self.ok][:, list(components)]
        if bootstrap:
            return bootstrap_intervals(Y, ddof=int(self.ddof or 0), seed=int(self.seed or 0))
        return normal_intervals(Y)

    @property
    def wall_s(self) -> float:
        """Total black-box time over all points (s), summed over workers."""
        return float(sum(r.wall_s for r in self.records))


def outputs_array(records: Sequence[SampleRecord]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Stack record outputs into ``(n, m)`` (``nan`` rows where missing) and the success mask."""
    m = next((r.outputs.size for r in records if r.outputs is not None and r.success), None)
    if m is None:
        m = next((r.outputs.size for r in records if r.outputs is not None), 0)
    Y = np.full((len(records), m), np.nan)
    ok = np.zeros(len(records), dtype=bool)
    for k, r in enumerate(records):
        if r.outputs is not None and r.outputs.size == m:
            Y[k] = r.outputs
            ok[k] = r.success
        # a successful record with a different output size is a failure of the black box's contract
    return Y, ok


def covariance_facts(cov: NDArray[np.float64]) -> tuple[NDArray[np.float64], bool, float]:
    """``(sigma, indefinite, min_eigenvalue)`` of an output covariance."""
    if cov.size == 0 or not np.all(np.isfinite(cov)):
        return np.full(cov.shape[0], np.nan), False, float("nan")
    d = np.diag(cov)
    sigma = np.where(d >= 0, np.sqrt(np.abs(d)), np.nan)
    chk = inspect_covariance(cov)
    indefinite = bool(np.any(d < 0) or chk.min_correlation_eigenvalue < -EIGEN_TOL)
    return sigma, indefinite, chk.min_eigenvalue


def failure_summary(records: Sequence[SampleRecord], ok: NDArray[np.bool_], limit: int = 3) -> str:
    """E.g. ``"3 failed (excluded): #4 raised ValueError: ..; #9 max iterations; ..."``."""
    bad = [r for r, good in zip(records, ok) if not good]
    if not bad:
        return ""
    shown = "; ".join(f"#{r.index} {r.status}" for r in bad[:limit])
    more = f"; and {len(bad) - limit} more" if len(bad) > limit else ""
    return f"{len(bad)} failed: {shown}{more}"
