"""ΔV dispersion and budget of an OD strategy from the output covariance of an ``Analyze`` block.

The block's outputs hold the re-planned burns as ΔV vectors: ``ImpulsiveBurn`` outputs
(``Burn.Element1..3``, km/s) or three-component Arrays (``PreVec(1..3)``, taken in m/s). For each
burn ``b`` with 3x3 output covariance ``C_b``::

    σ_b = |δΔV_b| = sqrt(trace C_b)                          (m/s)

and the **99 % ΔV budget** is the 99th percentile of the extra ΔV the dispersions cost,
``Σ_b |δΔV_b|``, with ``δΔV ~ N(0, C)`` jointly over all burns (their correlations kept), by a
seeded sample of :data:`BUDGET_SAMPLES` draws (the percentile's sampling error is about 0.5 %).
"""
from __future__ import annotations

import re

import numpy as np
from numpy.typing import NDArray

__all__ = ["burn_vectors", "dv_dispersion", "BUDGET_SAMPLES"]

#: draws of the joint Gaussian for the budget percentile
BUDGET_SAMPLES = 200_000

_ARRAY = re.compile(r"^(?P<name>.+)\((?P<k>\d+)(,1)?\)$")
_BURN = re.compile(r"^(?P<name>.+)\.Element(?P<k>[123])$")


def burn_vectors(names: list[str]) -> dict[str, tuple[list[int], float]]:
    """Burn name -> (component indices, scale to m/s) of every three-component ΔV vector output."""
    found: dict[str, dict[int, int]] = {}
    scale: dict[str, float] = {}
    for i, n in enumerate(names):
        m = _BURN.match(n) or _ARRAY.match(n)
        if m is None:
            continue
        found.setdefault(m["name"], {})[int(m["k"])] = i
        scale[m["name"]] = 1e3 if m.re is _BURN else 1.0
    return {k: ([v[1], v[2], v[3]], scale[k]) for k, v in found.items() if sorted(v) == [1, 2, 3]}


def dv_dispersion(names: list[str], cov: NDArray[np.float64], *, level: float = 0.99, seed: int = 0,
                  samples: int = BUDGET_SAMPLES) -> tuple[dict[str, float], float]:
    """Per burn ``|δΔV|`` (m/s) and the ``level`` budget of ``Σ |δΔV_b|`` (m/s)."""
    groups = burn_vectors(names)
    if not groups:
        return {}, float("nan")
    cov = np.asarray(cov, float)
    idx = [i for comps, _ in groups.values() for i in comps]
    s = np.concatenate([[sc] * 3 for _, sc in groups.values()])
    C = cov[np.ix_(idx, idx)] * np.outer(s, s)
    sigma = {name: float(np.sqrt(max(np.trace(C[3 * k:3 * k + 3, 3 * k:3 * k + 3]), 0.0)))
             for k, name in enumerate(groups)}
    w, V = np.linalg.eigh(0.5 * (C + C.T))
    L = V * np.sqrt(np.maximum(w, 0.0))  # an indefinite output covariance: its positive part
    draws = np.random.default_rng(seed).standard_normal((samples, len(idx))) @ L.T
    total = sum(np.linalg.norm(draws[:, 3 * k:3 * k + 3], axis=1) for k in range(len(groups)))
    return sigma, float(np.quantile(total, level))
