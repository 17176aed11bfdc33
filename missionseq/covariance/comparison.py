"""Which method matches Monte Carlo better, and is the difference significant?

The question of the paper's study (UT matches MC about 10 % better than LC) made a statistic:
for a group of output components (a burn's ΔV vector) with dispersion ``|delta| = sqrt(trace C)``,

* each method ``k`` (UT, LC, ...) has the error ``e_k = |delta_k - delta_MC|`` against the Monte
  Carlo estimate; ``delta_k`` is deterministic (a sigma-point set or a stencil), ``delta_MC``
  carries the sampling error of ``N`` samples;
* for two methods ``a`` and ``b`` the difference ``D = e_b - e_a`` is positive when ``a`` is the
  closer one. Its 95 % interval comes from the percentile bootstrap over the Monte Carlo samples:
  every resample gives ``delta*_MC`` and, paired, ``D* = |delta_b - delta*_MC| - |delta_a -
  delta*_MC|``. The difference is **significant** when that interval excludes zero.

The same for each component's sigma (``e_k = |sigma_k - sigma_MC|``), reported per method.
Nothing here knows about spacecraft; :mod:`missionseq.interp.analysis_glue` calls it for an
``Analyze`` block that names a Monte Carlo and at least one other method.
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from missionseq.covariance.results import CovarianceResult
from missionseq.covariance.statistics import BOOTSTRAP_RESAMPLES, bootstrap_sigmas, percentile_interval

#: Resamples of the comparison bootstrap (more than the per-sigma intervals: the difference of two
#: errors is a small number whose interval ends are percentiles far in the tails of nothing).
COMPARISON_RESAMPLES = max(2000, BOOTSTRAP_RESAMPLES)

#: A group whose Monte Carlo dispersion is below this fraction of its mean's size is constant (the
#: spread is rounding: an output the black box holds fixed); no method is compared on it.
CONSTANT_RELATIVE_SPREAD = 1e-9


def _pair(lo: float, hi: float) -> list[float]:
    return [float(lo), float(hi)]


def compare_with_monte_carlo(
    results: Mapping[str, CovarianceResult],
    groups: Sequence[tuple[str, Sequence[int]]],
    *,
    level: float = 0.95,
    resamples: int = COMPARISON_RESAMPLES,
) -> list[dict]:
    """Errors of every non-MC method against each successful Monte Carlo result, per group.

    Parameters
    ----------
    results : mapping name -> result (as run: UT, LC and MC results of one block)
    groups : sequence of (title, output components)
    level : confidence level of the intervals
    resamples : bootstrap resamples

    Returns
    -------
    list of dict, one per (Monte Carlo result, group), JSON-ready::

        {"monte_carlo": name, "group": title, "components": [...], "samples": N,
         "mc_delta": float, "mc_delta_ci": [lo, hi],
         "methods": {name: {"method", "delta", "error", "abs_error", "relative_error",
                            "error_ci": [lo, hi],          # of delta_k - delta_MC
                            "sigma_abs_error": [...], "sigma_abs_error_ci": [[lo, hi], ...]}},
         "pairs": [{"closer", "farther", "difference", "relative_difference",
                    "ci": [lo, hi], "significant": bool}]}

        Methods that are undefined (failed points, negative variances) are listed with
        ``delta = nan`` and left out of the pairs. A group that is constant in the Monte Carlo
        samples (``mc_delta`` at most :data:`CONSTANT_RELATIVE_SPREAD` of its mean's size:
        rounding) has ``"constant": True`` and no pairs: there is nothing to be closer to. Pairs are formed between methods of different
        kinds (UT against LC), each once, ``closer`` the one with the smaller error.
    """
    out: list[dict] = []
    others = {k: r for k, r in results.items() if r.method != "MC"}
    for mc_name, mc in results.items():
        if mc.method != "MC" or not mc.success or not others:
            continue
        Y = mc.outputs[mc.ok]
        n = Y.shape[0]
        sig_star = bootstrap_sigmas(Y, ddof=int(mc.ddof or 0), seed=int(mc.seed or 0), resamples=resamples)
        for title, comps in groups:
            c = list(comps)
            d_mc = mc.delta_of(c)
            d_star = np.sqrt(np.sum(sig_star[:, c] ** 2, axis=1))
            s_mc = mc.sigma[c]
            methods: dict[str, dict] = {}
            errs_star: dict[str, np.ndarray] = {}
            for name, r in others.items():
                d_k = r.delta_of(c) if r.success else float("nan")
                s_k = r.sigma[c] if r.success else np.full(len(c), np.nan)
                entry = {"method": r.method, "delta": d_k, "error": d_k - d_mc, "abs_error": abs(d_k - d_mc),
                         "relative_error": (d_k - d_mc) / d_mc if d_mc > 0 else float("nan")}
                if np.isfinite(d_k):
                    ci = percentile_interval(d_k - d_star, level)
                    entry["error_ci"] = _pair(ci.lo, ci.hi)
                    errs_star[name] = np.abs(d_k - d_star)
                else:
                    entry["error_ci"] = [float("nan")] * 2
                s_ci = percentile_interval(np.abs(s_k[None, :] - sig_star[:, c]), level)
                entry["sigma_abs_error"] = np.abs(s_k - s_mc).tolist()
                entry["sigma_abs_error_ci"] = [_pair(a, b) for a, b in zip(s_ci.lo, s_ci.hi)]
                methods[name] = entry
            pairs = []
            constant = bool(d_mc <= CONSTANT_RELATIVE_SPREAD * float(np.linalg.norm(mc.mean[c])))
            names = [] if constant else [k for k in others if k in errs_star]
            for i, a in enumerate(names):
                for b in names[i + 1:]:
                    if others[a].method == others[b].method:
                        continue
                    if methods[a]["abs_error"] > methods[b]["abs_error"]:
                        a_, b_ = b, a
                    else:
                        a_, b_ = a, b
                    diff = methods[b_]["abs_error"] - methods[a_]["abs_error"]
                    ci = percentile_interval(errs_star[b_] - errs_star[a_], level)
                    lo, hi = float(ci.lo), float(ci.hi)
                    pairs.append({"closer": a_, "farther": b_, "difference": diff,
                                  "relative_difference": diff / d_mc if d_mc > 0 else float("nan"),
                                  "ci": [lo, hi], "significant": bool(lo > 0.0 or hi < 0.0)})
            dci = percentile_interval(d_star, level)
            out.append({"monte_carlo": mc_name, "group": title, "components": c, "samples": int(n),
                        "level": level, "resamples": int(resamples), "mc_delta": d_mc,
                        "mc_delta_ci": _pair(dci.lo, dci.hi), "constant": constant, "methods": methods,
                        "pairs": pairs})
    return out


def verdict(pair: dict, mc_delta: float, *, level: float = 0.95, scale: float = 1.0, unit: str = "") -> str:
    """One plain sentence: which method is closer to Monte Carlo, by how much, significant or not."""
    u = f" {unit}" if unit else ""
    d, (lo, hi) = pair["difference"] * scale, (v * scale for v in pair["ci"])
    if d == 0.0 and lo == 0.0 and hi == 0.0:
        return f"{pair['closer']} and {pair['farther']} are equally close to MC (|delta| {mc_delta * scale:.4g}{u})"
    sig = "significant" if pair["significant"] else "not significant"
    return (f"{pair['closer']} is closer to MC than {pair['farther']} by {d:.3g}{u} "
            f"({100 * pair['relative_difference']:.2g} % of MC's |delta| {mc_delta * scale:.4g}{u}); "
            f"{100 * level:g} % interval {lo:+.3g} to {hi:+.3g}: {sig}")


def comparison_table(comparisons: Sequence[dict], *, scales: Mapping[str, tuple[float, str]] | None = None,
                     title: str | None = None) -> str:
    """Plain text: per group, each method's |delta| and error against MC, then the verdicts."""
    lines = [title] if title else []
    for c in comparisons:
        scale, unit = (scales or {}).get(c["group"], (1.0, ""))
        u = f" ({unit})" if unit else ""
        lo, hi = (v * scale for v in c["mc_delta_ci"])
        lines.append(f"{c['group']}{u}: {c['monte_carlo']} |delta| {c['mc_delta'] * scale:.5g} "
                     f"({100 * c['level']:g} % {lo:.5g}-{hi:.5g}, N = {c['samples']})")
        if c.get("constant"):
            lines.append("  constant in every sample (the spread is rounding): no method compared")
            continue
        w = max(len(k) for k in c["methods"])
        for name, e in c["methods"].items():
            if not np.isfinite(e["delta"]):
                lines.append(f"  {name.ljust(w)}  undefined")
                continue
            elo, ehi = (v * scale for v in e["error_ci"])
            lines.append(f"  {name.ljust(w)}  |delta| {e['delta'] * scale:.5g}  minus MC {e['error'] * scale:+.5g} "
                         f"({100 * e['relative_error']:+.1f} %; {100 * c['level']:g} % {elo:+.5g} to {ehi:+.5g})")
        for p in c["pairs"]:
            lines.append("  " + verdict(p, c["mc_delta"], level=c["level"], scale=scale, unit=unit))
    return "\n".join(lines)


__all__ = ["COMPARISON_RESAMPLES", "CONSTANT_RELATIVE_SPREAD", "compare_with_monte_carlo", "comparison_table", "verdict"]
