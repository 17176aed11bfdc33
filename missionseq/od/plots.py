"""Plots of orbit determination (matplotlib, Agg canvas, written to files; never displayed).

* :func:`draw_residuals` — measurement residuals over their σ against time, one panel per station,
  way and measurement type (``ShowAllResiduals = On``);
* :func:`draw_consistency` — an OD Monte Carlo: every run's estimation error against the formal
  ±3σ, per state component (the paper's Figure 6), and the ensemble NEES against its χ² bounds;
* :func:`draw_budget` — a bar chart of ΔV budgets against strategy (the OD trade).
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

__all__ = ["draw_residuals", "draw_consistency", "draw_budget"]

_DPI = 110


def _figure(nrows: int, ncols: int, size: tuple[float, float]):  # type: ignore[no-untyped-def]
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False)


def _save(fig, path: Path | str, title: str) -> Path:  # type: ignore[no-untyped-def]
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig.suptitle(title, fontsize=10)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(out, dpi=_DPI)
    return out


def draw_residuals(path: Path | str, layout, est, title: str) -> Path:  # type: ignore[no-untyped-def]
    """Residuals (observed − computed; a filter's innovations) of ``est`` over each row's σ against
    time, with the ±1σ and ±3σ bands, one panel per station, way and type (the RMS in its units in
    the panel's title)."""
    from missionseq.od.measurements import UNITS

    rows = est.rows
    panels = [(i, j) for i, l in enumerate(layout.links) for j in range(len(l.kinds))
              if np.any((rows.link == i) & (rows.kind == j))]
    fig, axes = _figure(max(1, len(panels)), 1, (8.0, 1.9 * max(1, len(panels)) + 0.6))
    t0 = float(rows.t.min()) if len(rows) else 0.0
    for ax, (i, j) in zip(axes[:, 0], panels):
        m = (rows.link == i) & (rows.kind == j)
        h = (rows.t[m] - t0) / 3600.0
        r, s = est.residuals[m], est.residual_sigma[m]
        z = r / s
        for k, shade in ((3.0, "0.88"), (1.0, "0.75")):
            ax.axhspan(-k, k, color=shade, lw=0, label=f"±{k:g}σ")
        ax.plot(h, z, ".", ms=2.5, color="tab:blue", label="residual / σ")
        ax.set_ylim(-max(4.0, 1.1 * np.max(np.abs(z))), max(4.0, 1.1 * np.max(np.abs(z))))
        l = layout.links[i]
        kind = l.kinds[j]
        ax.set_title(f"{l.station.name} {l.way} {kind}: {m.sum()} rows, RMS {np.sqrt(np.mean(r * r)):.4g} "
                     f"{UNITS[kind]} = {np.sqrt(np.mean(z * z)):.3f}σ, mean {np.mean(z):+.3f}σ "
                     f"(σ {np.median(s):.4g} {UNITS[kind]} median)", fontsize=8)
        ax.set_ylabel("residual / σ", fontsize=8)
        ax.grid(True, lw=0.3)
    if panels:
        axes[0, 0].legend(fontsize=7, loc="upper right", ncol=3)
        axes[-1, 0].set_xlabel("hours since the first measurement")
    return _save(fig, path, title)


def draw_consistency(path: Path | str, mc, title: str, units: Sequence[str]) -> Path:  # type: ignore[no-untyped-def]
    """Estimation errors of every run against the formal ±3σ (state components) and the NEES."""
    from matplotlib.gridspec import GridSpec
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 9.0), layout="constrained")
    gs = GridSpec(4, 2, figure=fig)
    h = (mc.epochs - mc.epochs[0]) / 3600.0
    for c in range(6):
        ax = fig.add_subplot(gs[c % 3, c // 3])
        scale = 1.0 if c < 3 else 1e6
        for run in mc.errors[: min(mc.runs, 100), :, c]:  # one epoch (a batch): points
            ax.plot(h, run * scale, color="0.6", lw=0.3, marker="." if h.size == 1 else None)
        ax.plot(h, 3 * mc.sigma[:, c] * scale, color="tab:red", lw=1.0, label="±3σ formal")
        ax.plot(h, -3 * mc.sigma[:, c] * scale, color="tab:red", lw=1.0)
        late = mc.sigma[mc.sigma.shape[0] // 10:, c] * scale  # the first passes' transient off the scale
        if late.size:
            ax.set_ylim(-4.5 * late.max(), 4.5 * late.max())
        ax.set_ylabel(f"{mc.names[c]} error, {'km' if c < 3 else 'mm/s'}", fontsize=8)
        ax.grid(True, lw=0.3)
        if c == 0:
            ax.legend(fontsize=7)
    ax = fig.add_subplot(gs[3, :])
    ax.plot(h, mc.nees, color="tab:blue", lw=0.8, marker="o" if h.size == 1 else None,
            label=f"NEES ({mc.runs} runs, {mc.dim} parameters)")
    for b in mc.bounds:
        ax.axhline(b, color="tab:red", lw=0.8, ls="--")
    ax.set_title(f"NEES inside its {100 * mc.level:g} % chi-square bounds at {100 * mc.fraction_inside:.1f} % of "
                 f"{mc.nees.size} epochs", fontsize=8)
    ax.set_xlabel("hours since the first filter epoch")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7)
    return _save(fig, path, title)


def draw_budget(path: Path | str, names: Sequence[str], budgets: Sequence[float], title: str,
                parts: dict[str, Sequence[float]] | None = None) -> Path:
    """Bars of the 99 % ΔV budget per strategy, with the per-burn σ beside them."""
    fig, axes = _figure(1, 1, (8.0, 4.2))
    ax = axes[0, 0]
    x = np.arange(len(names))
    ax.bar(x - 0.2 if parts else x, budgets, width=0.4 if parts else 0.6, color="0.35",
           label="99 % budget of Σ|δΔV|")
    if parts:
        w = 0.4 / max(1, len(parts))
        for k, (label, vals) in enumerate(parts.items()):
            ax.bar(x + 0.0 + w * (k + 0.5), vals, width=w, color=f"C{k}", label=f"{label} |δΔV| 1σ")
    for xi, b in zip(x, budgets):
        ax.annotate(f"{b:.3g}", (xi - 0.2 if parts else xi, b), ha="center", va="bottom", fontsize=8)
    import textwrap

    ax.set_xticks(x, [textwrap.fill(n, 18) for n in names], fontsize=8)
    ax.set_ylabel("ΔV, m/s")
    ax.set_yscale("log")
    ax.grid(True, axis="y", lw=0.3)
    ax.legend(fontsize=7)
    return _save(fig, path, title)
