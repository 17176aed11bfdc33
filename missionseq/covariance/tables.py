"""Text tables of covariance results, in the form of the paper's Tables 2 and 3."""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from missionseq.covariance.results import CovarianceResult


def _fmt(v: float, digits: int) -> str:
    return "nan" if not np.isfinite(v) else f"{v:.{digits}f}"


def summary_table(
    results: Mapping[str, CovarianceResult] | Sequence[CovarianceResult],
    *,
    components: Sequence[int] | None = None,
    names: Sequence[str] | None = None,
    scale: float = 1.0,
    unit: str = "",
    digits: int | None = 2,
    intervals: bool = True,
    title: str | None = None,
) -> str:
    """One row per method: the 1-sigma of each chosen output component and ``|delta|``.

    Parameters
    ----------
    results : mapping label -> result, or a sequence (labelled by ``result.method``)
    components : sequence of int, optional
        Output components to show (e.g. ``[0, 1, 2]`` for the first burn); ``|delta|`` is the
        square root of the trace of that block. Default: all.
    names : sequence of str, optional
        Column names of the components (default ``u[i]``).
    scale : float
        Multiply every sigma by this (e.g. ``1000`` for km/s -> m/s).
    unit : str
        Shown in the title line.
    digits : int or None
        Decimals; None: enough for three significant digits of the smallest non-zero sigma
        shown (at least 3, at most 12), so small dispersions do not print as 0.000.
    intervals : bool
        Add a line under each Monte Carlo row with its 95 % intervals (normal theory).
    title : str, optional

    Returns
    -------
    str
        A plain-text table; failures, indefinite covariances and MC sample counts are noted.
    """
    items = list(results.items()) if isinstance(results, Mapping) else [(r.method, r) for r in results]
    if not items:
        return ""
    m = items[0][1].cov.shape[0]
    comps = list(range(m)) if components is None else list(components)
    cols = list(names) if names is not None else [f"u[{i}]" for i in comps]
    heads = ["Method"] + [f"d({c})" for c in cols] + ["|d|", "calls", "failed"]
    if digits is None:
        shown = [abs(float(r.sigma[i]) * scale) for _, r in items for i in comps]
        shown = [v for v in shown if np.isfinite(v) and v > 0.0]
        digits = 3 if not shown else int(min(12, max(3, 2 - np.floor(np.log10(min(shown))))))
    rows: list[list[str]] = []
    notes: list[str] = []
    for label, r in items:
        sig = [float(r.sigma[i]) * scale for i in comps]
        rows.append([label] + [_fmt(s, digits) for s in sig] + [_fmt(r.delta_of(comps) * scale, digits), str(r.calls), str(r.failed)])
        if intervals and r.method == "MC" and r.success:
            ci = r.intervals_of(comps)
            assert ci is not None
            lo, hi = ci["sigma"].lo * scale, ci["sigma"].hi * scale
            rows.append(["  95% CI"] + [f"{_fmt(a, digits)}-{_fmt(b, digits)}" for a, b in zip(lo, hi)]
                        + [f"{_fmt(float(ci['delta'].lo) * scale, digits)}-{_fmt(float(ci['delta'].hi) * scale, digits)}", "", ""])
        if r.indefinite:
            notes.append(f"{label}: covariance indefinite (smallest eigenvalue {r.min_eigenvalue:.3g}); nan = negative variance")
        if r.failed or not r.success:
            notes.append(f"{label}: {r.message}")
        if r.method == "MC":
            notes.append(f"{label}: N = {int(r.ok.sum())} samples, ddof = {r.ddof}, seed = {r.seed}")
    widths = [max(len(h), *(len(row[k]) for row in rows)) for k, h in enumerate(heads)]
    fmt_row = lambda row: "  ".join(c.ljust(w) if k == 0 else c.rjust(w) for k, (c, w) in enumerate(zip(row, widths)))  # noqa: E731
    lines = []
    if title or unit:
        lines.append((title or "") + (f" ({unit})" if unit else ""))
    lines += [fmt_row(heads), "  ".join("-" * w for w in widths)] + [fmt_row(r) for r in rows]
    lines += [f"note: {n}" for n in notes]
    return "\n".join(lines)
