"""Plots of covariance analyses (matplotlib, Agg backend, written to files; never displayed).

* :func:`plot_input_points` - input sigma points or samples against the input covariance
  ellipses, one panel per plane (like the paper's Figure 7: three position planes over three
  velocity planes for a 6-state input);
* :func:`plot_output_clouds` - the Monte Carlo output cloud with each method's 1-sigma ellipse;
* :func:`plot_mc_convergence` - the running Monte Carlo sigma with its 95 % band, and the other
  methods' values as reference lines.
"""
from __future__ import annotations

import textwrap

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionseq.covariance.results import CovarianceResult
from missionseq.covariance.statistics import running_sigma

_COLORS = {"MC": "0.35", "UT": "tab:red", "LC": "tab:blue"}
_STYLES = ("-", "--", ":", "-.", (0, (5, 1)), (0, (1, 1)), (0, (3, 1, 1, 1, 1, 1)))


def _line_styles(items, first: int = 0) -> dict:
    """(color, linestyle) per result label: the method's color, one line style per resource of
    the same method (two UT settings, an LC step sweep stay distinguishable)."""
    count: dict[str, int] = {}
    out = {}
    for label, r in items:
        k = count.get(r.method, 0)
        count[r.method] = k + 1
        out[label] = (_COLORS.get(r.method, None), _STYLES[(first + k) % len(_STYLES)])
    return out


def _figure(nrows: int, ncols: int, size: tuple[float, float]):  # type: ignore[no-untyped-def]
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def _decorate(ax, k: int, xlabel: str, ylabel: str) -> None:  # type: ignore[no-untyped-def]
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.3)
    if k == 0:
        ax.legend(fontsize=7, loc="best")


def _save(fig, path: str | Path, title: str | None) -> Path:  # type: ignore[no-untyped-def]
    if title:
        # wrap long titles to the figure's width (about 11 characters per inch at this size)
        width = max(20, int(fig.get_figwidth() * 11))
        fig.suptitle(textwrap.fill(title, width), fontsize=10)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    return out


def ellipse_xy(cov2: NDArray[np.float64], nsigma: float = 1.0, n: int = 181) -> NDArray[np.float64]:
    """Points ``(n, 2)`` on the ``nsigma`` ellipse of a 2x2 covariance, centred on zero (an
    indefinite block is drawn with its positive part only)."""
    w, V = np.linalg.eigh(0.5 * (cov2 + cov2.T))
    t = np.linspace(0.0, 2.0 * np.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)])
    return (V @ (np.sqrt(np.maximum(w, 0.0))[:, None] * circle) * nsigma).T


def _default_planes(L: int) -> list[tuple[int, int]]:
    if L == 6:
        return [(0, 1), (0, 2), (1, 2), (3, 4), (3, 5), (4, 5)]
    return [(i, j) for i in range(L) for j in range(i + 1, L)][:9]


def _names(L: int, names: Sequence[str] | None) -> list[str]:
    return list(names) if names is not None else [f"x[{i}]" for i in range(L)]


def plot_input_points(
    path: str | Path,
    mean: ArrayLike,
    cov: ArrayLike,
    points: ArrayLike,
    *,
    samples: ArrayLike | None = None,
    planes: Sequence[tuple[int, int]] | None = None,
    names: Sequence[str] | None = None,
    scales: ArrayLike | float = 1.0,
    units: Sequence[str] | None = None,
    title: str | None = None,
    ncols: int = 3,
) -> Path:
    """Input points relative to the mean against the 1-sigma and 3-sigma ellipses (Figure 7).

    Parameters
    ----------
    path : output PNG (or any matplotlib format by suffix)
    mean : (L,), cov : (L, L)
        Input distribution.
    points : (n, L)
        Sigma points (drawn as squares).
    samples : (N, L), optional
        Monte Carlo inputs (drawn as dots).
    planes : sequence of (i, j), optional
        Component pairs; default for ``L = 6`` the three position then the three velocity planes.
    names, units : labels of the components; ``scales`` multiplies values (e.g. 1e6 km/s -> mm/s).
    """
    m = np.asarray(mean, dtype=float)
    P = np.asarray(cov, dtype=float)
    L = m.size
    pl = list(planes) if planes is not None else _default_planes(L)
    sc = np.broadcast_to(np.asarray(scales, dtype=float), (L,))
    nm = _names(L, names)
    un = list(units) if units is not None else [""] * L
    nrows = int(np.ceil(len(pl) / ncols))
    fig, axes = _figure(nrows, ncols, (4.0 * ncols, 3.6 * nrows))
    pts = (np.asarray(points, dtype=float) - m) * sc
    smp = None if samples is None else (np.asarray(samples, dtype=float) - m) * sc
    for k, ax in enumerate(axes.flat):
        if k >= len(pl):
            ax.set_visible(False)
            continue
        i, j = pl[k]
        c2 = P[np.ix_([i, j], [i, j])] * np.outer(sc[[i, j]], sc[[i, j]])
        for ns, ls in ((1.0, "-"), (3.0, "--")):
            e = ellipse_xy(c2, ns)
            ax.plot(e[:, 0], e[:, 1], ls, color="tab:blue", lw=1.2, label=f"{ns:g}-sigma")
        if smp is not None:
            ax.plot(smp[:, i], smp[:, j], ".", color="0.4", ms=3, label="samples")
        ax.plot(pts[:, i], pts[:, j], "s", mfc="none", mec="tab:red", ms=7, label="sigma points")
        _decorate(ax, k, f"d{nm[i]}" + (f" [{un[i]}]" if un[i] else ""), f"d{nm[j]}" + (f" [{un[j]}]" if un[j] else ""))
    return _save(fig, path, title)


def plot_output_clouds(
    path: str | Path,
    results: Mapping[str, CovarianceResult],
    *,
    pairs: Sequence[tuple[int, int]] | None = None,
    names: Sequence[str] | None = None,
    scale: float = 1.0,
    unit: str = "",
    title: str | None = None,
    ncols: int = 3,
) -> Path:
    """Each Monte Carlo result's output cloud, and every result's 1-sigma ellipse, per pair of
    output components, centred on each method's own mean (deviations from the MC mean if there
    is one, else from the first result's mean)."""
    items = list(results.items())
    m = items[0][1].cov.shape[0]
    pr = list(pairs) if pairs is not None else [(i, j) for i in range(m) for j in range(i + 1, m)][:9]
    nm = [f"u[{i}]" for i in range(m)] if names is None else list(names)
    ref_res = next((r for _, r in items if r.method == "MC" and r.success), items[0][1])
    ref = ref_res.mean
    nrows = int(np.ceil(len(pr) / ncols))
    fig, axes = _figure(nrows, min(ncols, len(pr)), (4.0 * min(ncols, len(pr)), 3.6 * nrows))
    styles = _line_styles(items)
    for k, ax in enumerate(axes.flat):
        if k >= len(pr):
            ax.set_visible(False)
            continue
        i, j = pr[k]
        for label, r in items:
            if r.method == "MC":
                Y = (r.outputs[r.ok] - ref) * scale
                ax.plot(Y[:, i], Y[:, j], ".", color="0.6", ms=2, alpha=0.6, label=f"{label} samples")
        for label, r in items:
            if not r.success:
                continue
            c2 = r.cov[np.ix_([i, j], [i, j])] * scale**2
            e = ellipse_xy(c2) + (r.mean[[i, j]] - ref[[i, j]]) * scale
            color, ls = styles[label]
            ax.plot(e[:, 0], e[:, 1], color=color, ls=ls, lw=1.5, label=f"{label} 1-sigma")
        u = f" [{unit}]" if unit else ""
        _decorate(ax, k, f"d{nm[i]}{u}", f"d{nm[j]}{u}")
    return _save(fig, path, title)


def plot_mc_convergence(
    path: str | Path,
    mc: CovarianceResult,
    *,
    references: Mapping[str, CovarianceResult] | None = None,
    components: Sequence[int] | None = None,
    names: Sequence[str] | None = None,
    scale: float = 1.0,
    unit: str = "",
    title: str | None = None,
    ncols: int = 4,
) -> Path:
    """Running Monte Carlo sigma of each component (and ``|delta|`` of the chosen components)
    against the number of samples, with the 95 % normal-theory band; other methods' values as
    horizontal lines."""
    Yall = mc.outputs[mc.ok]
    m = Yall.shape[1]
    comps = list(range(m)) if components is None else list(components)
    nm = [f"u[{i}]" for i in comps] if names is None else list(names)
    Y = Yall[:, comps]
    n, sig, band, delta, dband = running_sigma(Y, ddof=int(mc.ddof or 0))
    panels = len(comps) + 1
    nc = min(ncols, panels)
    nrows = int(np.ceil(panels / nc))
    fig, axes = _figure(nrows, nc, (3.6 * nc, 3.0 * nrows))
    refs = list((references or {}).items())
    styles = _line_styles(refs, first=1)  # dashed first: the MC line is solid
    for k, ax in enumerate(axes.flat):
        if k >= panels:
            ax.set_visible(False)
            continue
        if k < len(comps):
            y, lo, hi, lab = sig[:, k], band.lo[:, k], band.hi[:, k], f"sigma {nm[k]}"
            ref_vals = [(l, float(r.sigma[comps[k]])) for l, r in refs]
        else:
            y, lo, hi, lab = delta, dband.lo, dband.hi, "|delta|"
            ref_vals = [(l, r.delta_of(comps)) for l, r in refs]
        ax.fill_between(n, lo * scale, hi * scale, color="0.85", label="95 % CI")
        ax.plot(n, y * scale, color="k", lw=1.0, label=mc.method)
        for label, v in ref_vals:
            if np.isfinite(v):
                color, ls = styles[label]
                ax.axhline(v * scale, color=color, lw=1.0, ls=ls, label=label)
        ax.set_xscale("log")
        # the first few intervals are enormous: scale the axis to the band from n = 10 on
        tail = hi[n >= min(10, int(n[-1]))] * scale
        vals = [v * scale for _, v in ref_vals if np.isfinite(v)] + [float(np.max(y * scale))]
        top = max(float(np.max(tail)) if tail.size else 0.0, *vals)
        if np.isfinite(top) and top > 0:
            ax.set_ylim(0.0, 1.1 * top)
        _decorate(ax, k, "samples", lab + (f" [{unit}]" if unit else ""))
    return _save(fig, path, title)
