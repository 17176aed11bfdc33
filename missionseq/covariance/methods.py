"""The three covariance analyses, as pure functions of a black box ``f`` and an input distribution.

* :func:`unscented_transform` - sigma points through ``f``, weighted moments (paper eqs. 6-12);
* :func:`linear_covariance` - finite-difference sensitivity ``S``, ``P_uu = S P S^T`` (eqs. 2-3);
* :func:`monte_carlo` - normal samples through ``f``, sample moments (eq. 13) with 95 % intervals.

``f(x)`` takes an input vector of shape ``(L,)`` and returns an output vector ``(m,)`` or a
:class:`~missionseq.covariance.samples.SampleOutcome`; failures are recorded, never fatal. Where
and how ``f`` runs (serial, processes, Dask; a results store to resume) is an :class:`Execution`.
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionseq.covariance.execution import Execution, run_samples
from missionseq.covariance.results import CovarianceResult, covariance_facts, failure_summary, outputs_array
from missionseq.covariance.samples import SampleRecord, fingerprint_of
from missionseq.covariance.sigma_points import JulierSigmaPoints, SigmaPointSet
from missionseq.covariance.statistics import bootstrap_intervals, normal_intervals, sample_moments
from missionseq.covariance.store import make_fingerprint
from missionseq.covariance.validation import CovarianceError, sqrt_factor, validate_covariance

Blackbox = Callable[[NDArray[np.float64]], Any]


def _evaluate(
    f: Blackbox,
    X: NDArray[np.float64],
    execution: Execution | None,
    label: str,
    config: dict[str, Any],
    arrays: dict[str, NDArray[np.float64]],
) -> list[SampleRecord]:
    ex = execution or Execution()
    run = None
    if ex.store is not None:
        cfg = {**config, "blackbox": fingerprint_of(f)}
        run = ex.store.open_run(label, make_fingerprint(cfg, arrays), cfg, mode=ex.store_mode)
    return run_samples(
        f, X, executor=ex.executor, workers=ex.workers, dask_address=ex.dask_address,
        store=run, progress=ex.progress, chunk_size=ex.chunk_size,
    )


def _mean_cov(mean: ArrayLike, cov: ArrayLike, cov_name: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    m = np.asarray(mean, dtype=float).reshape(-1)
    if not np.all(np.isfinite(m)):
        raise CovarianceError("input mean contains non-finite values")
    return m, validate_covariance(cov, cov_name, size=m.size)


def _build(method: str, X: NDArray[np.float64], records: list[SampleRecord], Y: NDArray[np.float64],
           ok: NDArray[np.bool_], mean_u: NDArray[np.float64], cov_u: NDArray[np.float64], *, success: bool,
           message: str, warnings: list[str], config: dict[str, Any], **extra: Any) -> CovarianceResult:
    sigma, indefinite, min_eig = covariance_facts(cov_u)
    if indefinite:
        warnings.append(f"output covariance is indefinite (smallest eigenvalue {min_eig:.6g})")
    return CovarianceResult(
        method=method, mean=mean_u, cov=cov_u, sigma=sigma, inputs=X, outputs=Y, ok=ok,
        calls=len(records), failed=int((~ok).sum()), indefinite=indefinite, min_eigenvalue=min_eig,
        success=success, message=message, warnings=warnings, records=records, config=config, **extra,
    )


def _undefined(m: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return np.full(m, np.nan), np.full((m, m), np.nan)


def unscented_transform(
    f: Blackbox,
    mean: ArrayLike,
    cov: ArrayLike,
    *,
    alpha: float = 1.0,
    beta: float = 0.0,
    kappa: float | None = None,
    points: SigmaPointSet | None = None,
    cov_name: str = "input covariance",
    execution: Execution | None = None,
    label: str = "UT",
) -> CovarianceResult:
    """Unscented transform of ``f`` (paper eqs. 6-12).

    Parameters
    ----------
    f : callable
        Black box ``f(x (L,)) -> (m,)`` or ``SampleOutcome``.
    mean : array_like, shape (L,)
    cov : array_like, shape (L, L)
        Must be symmetric PSD (:func:`validate_covariance`; repair it explicitly otherwise).
    alpha, beta, kappa : float
        Parameters of :class:`JulierSigmaPoints`; ``kappa`` defaults to ``3 - L`` (Julier's
        heuristic; ``-3`` for ``L = 6``, the paper's choice together with ``alpha = 1, beta = 0``).
    points : SigmaPointSet, optional
        Any other sigma-point set (then ``alpha, beta, kappa`` are ignored).
    cov_name : str
        Name of ``cov`` in error messages.
    execution : Execution, optional
        Executor, store, progress.
    label : str
        Run name in the results store.

    Returns
    -------
    CovarianceResult
        ``weights`` set; ``indefinite`` when the negative weights made ``cov`` indefinite. If any
        sigma point fails, ``success`` is False and the statistics are ``nan`` (the transform is
        undefined without every point).
    """
    m_x, P = _mean_cov(mean, cov, cov_name)
    L = m_x.size
    sp = points if points is not None else JulierSigmaPoints(alpha, beta, float(3 - L) if kappa is None else kappa)
    Wm, Wc = sp.weights(L)
    X = sp.points(m_x, P)
    config = {"method": "UT", "points": sp.describe()}
    records = _evaluate(f, X, execution, label, config, {"mean": m_x, "cov": P})
    Y, ok = outputs_array(records)
    warnings: list[str] = []
    if np.any(Wc < 0):
        warnings.append(f"negative covariance weight (W0c = {Wc[0]:.6g}): the output covariance can be indefinite")
    if ok.all():
        mean_u = Wm @ Y
        D = Y - mean_u
        cov_u = (D.T * Wc) @ D
        cov_u = 0.5 * (cov_u + cov_u.T)
        message = f"{sp.describe()}: {len(records)} sigma points"
    else:
        mean_u, cov_u = _undefined(Y.shape[1])
        message = f"unscented transform undefined: {failure_summary(records, ok)}"
        warnings.append(message)
    return _build("UT", X, records, Y, ok, mean_u, cov_u, success=bool(ok.all()), message=message,
                  warnings=warnings, config=config, weights=(Wm, Wc))


def linear_covariance(
    f: Blackbox,
    mean: ArrayLike,
    cov: ArrayLike,
    *,
    steps: ArrayLike | float | None = None,
    scheme: str = "forward",
    cov_name: str = "input covariance",
    execution: Execution | None = None,
    label: str = "LC",
) -> CovarianceResult:
    """Linear covariance: finite-difference sensitivity and ``P_uu = S P S^T`` (eqs. 2-3).

    Parameters
    ----------
    f : callable
    mean : array_like, shape (L,)
        Nominal input (the linearisation point).
    cov : array_like, shape (L, L)
    steps : float or array_like (L,), optional
        Finite-difference step per input component, in its units (the paper: 1 km for position,
        50 mm/s = 5e-5 km/s for velocity). Default: each component's 1-sigma (a statistical
        linearisation scale, robust to solver noise); 1.0 where a variance is zero.
    scheme : {"forward", "central"}
        ``forward`` (eq. 3, ``L + 1`` calls) or ``central`` (``2 L + 1`` calls, second-order).

    Returns
    -------
    CovarianceResult
        ``mean = f(mean)``, ``jacobian`` and ``steps`` set. If any point fails, ``success`` is
        False and the statistics are ``nan``.
    """
    m_x, P = _mean_cov(mean, cov, cov_name)
    L = m_x.size
    if scheme not in ("forward", "central"):
        raise CovarianceError(f"linear_covariance: scheme must be 'forward' or 'central', got {scheme!r}")
    if steps is None:
        s = np.sqrt(np.diag(P))
        h = np.where(s > 0, s, 1.0)
    else:
        h = np.broadcast_to(np.asarray(steps, dtype=float), (L,)).copy()
    if not np.all(np.isfinite(h)) or np.any(h == 0):
        raise CovarianceError(f"linear_covariance: steps must be finite and non-zero, got {h}")
    E = np.diag(h)
    X = np.vstack([m_x[None, :], m_x + E] + ([m_x - E] if scheme == "central" else []))
    config = {"method": "LC", "scheme": scheme, "steps": h.tolist()}
    records = _evaluate(f, X, execution, label, config, {"mean": m_x, "cov": P})
    Y, ok = outputs_array(records)
    warnings: list[str] = []
    if ok.all():
        u0 = Y[0]
        if scheme == "forward":
            J = ((Y[1 : L + 1] - u0) / h[:, None]).T
        else:
            J = ((Y[1 : L + 1] - Y[L + 1 :]) / (2.0 * h[:, None])).T
        cov_u = J @ P @ J.T
        cov_u = 0.5 * (cov_u + cov_u.T)
        mean_u = u0.copy()
        message = f"{scheme} differences, {len(records)} calls"
    else:
        J = None
        mean_u, cov_u = _undefined(Y.shape[1])
        message = f"linear covariance undefined: {failure_summary(records, ok)}"
        warnings.append(message)
    return _build("LC", X, records, Y, ok, mean_u, cov_u, success=bool(ok.all()), message=message,
                  warnings=warnings, config=config, jacobian=J, steps=h)


def sample_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of Monte Carlo sample ``index``: ``SeedSequence(seed).spawn(n)[index]``,
    built directly so it depends only on ``(seed, index)``."""
    return np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(index,)))


def monte_carlo_inputs(mean: NDArray[np.float64], cov: NDArray[np.float64], samples: int, seed: int) -> NDArray[np.float64]:
    """Normal samples ``x_k = mean + S z_k`` (``S`` lower Cholesky, ``z_k`` from
    :func:`sample_rng`), shape ``(samples, L)``; row ``k`` depends only on ``(seed, k)``."""
    S = sqrt_factor(cov)
    L = mean.size
    Z = np.empty((samples, L))
    for k in range(samples):
        Z[k] = sample_rng(seed, k).standard_normal(L)
    return mean[None, :] + Z @ S.T


def monte_carlo(
    f: Blackbox,
    mean: ArrayLike,
    cov: ArrayLike,
    *,
    samples: int,
    seed: int | None,
    ddof: int = 1,
    bootstrap: bool = True,
    cov_name: str = "input covariance",
    execution: Execution | None = None,
    label: str = "MC",
) -> CovarianceResult:
    """Monte Carlo: ``samples`` normal draws through ``f``; sample moments with 95 % intervals.

    Parameters
    ----------
    f : callable
    mean : array_like, shape (L,)
    cov : array_like, shape (L, L)
    samples : int
        Number of draws ``N`` (the paper: 10).
    seed : int or None
        Root seed; ``None`` draws fresh entropy (recorded in the result's ``seed``).
        Sample ``k`` uses ``SeedSequence(seed, spawn_key=(k,))`` whatever runs it, so a stored
        run can be resumed or extended to more samples with the same values.
    ddof : int
        Covariance divisor ``N - ddof``. Default 1 (unbiased); the paper's eq. 13 uses ``N``
        (``ddof=0``): 10 % smaller variances (5 % smaller sigma) at ``N = 10``, negligible at thousands.
    bootstrap : bool
        Also compute percentile-bootstrap intervals (``ci95_bootstrap``).

    Returns
    -------
    CovarianceResult
        ``ci95`` (normal theory) and ``ci95_bootstrap``; failed samples are excluded from every
        statistic and counted in ``failed`` (the ``message`` says so).
    """
    m_x, P = _mean_cov(mean, cov, cov_name)
    if samples < 1:
        raise CovarianceError(f"monte_carlo: samples must be at least 1, got {samples}")
    root = int(np.random.SeedSequence().entropy) if seed is None else int(seed)
    X = monte_carlo_inputs(m_x, P, int(samples), root)
    config = {"method": "MC", "seed": root, "sampling": "normal, lower Cholesky, SeedSequence spawn_key=(k,)"}
    records = _evaluate(f, X, execution, label, config, {"mean": m_x, "cov": P})
    Y, ok = outputs_array(records)
    n_ok = int(ok.sum())
    warnings: list[str] = []
    ci = ci_b = None
    fails = failure_summary(records, ok)
    if n_ok >= 2 and n_ok - ddof > 0:
        Yok = Y[ok]
        mean_u, cov_u = sample_moments(Yok, ddof)
        ci = normal_intervals(Yok)
        ci_b = bootstrap_intervals(Yok, ddof=ddof, seed=root) if bootstrap else None
        message = f"{n_ok} of {len(records)} samples used" + (f"; {fails} (excluded from the statistics)" if fails else "")
    else:
        mean_u, cov_u = _undefined(Y.shape[1])
        message = f"Monte Carlo undefined: {n_ok} usable samples of {len(records)}" + (f"; {fails}" if fails else "")
    if fails:
        warnings.append(message)
    return _build("MC", X, records, Y, ok, mean_u, cov_u, success=n_ok >= 2 and n_ok - ddof > 0, message=message,
                  warnings=warnings, config={**config, "samples": int(samples), "ddof": ddof}, seed=root, ddof=ddof,
                  ci95=ci, ci95_bootstrap=ci_b)
