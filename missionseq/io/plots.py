"""XYPlot and OrbitView drawn to image files with matplotlib (an analyst's quick look).

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas directly: no
``pyplot``, no global state, no display needed, safe from worker threads. The format follows
the file name's extension (``.png`` unless it names another format matplotlib writes, such as
``.pdf`` or ``.svg``).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle

__all__ = ["draw_xy_plot", "draw_orbit_view", "PLANES"]

#: Projection planes of an OrbitView: name -> (horizontal axis index, vertical axis index).
PLANES = {"XY": (0, 1), "XZ": (0, 2), "YZ": (1, 2)}

_DPI = 110


def _save(fig: Figure, path: Path | str) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fmt = out.suffix.lstrip(".").lower() or "png"
    fig.savefig(out, format=fmt, dpi=_DPI)
    return out


def draw_xy_plot(path: Path | str, *, title: str, x_label: str, x: np.ndarray,
                 series: Mapping[str, np.ndarray], y_label: str = "",
                 solver_passes: Sequence[tuple[np.ndarray, Mapping[str, np.ndarray]]] = (),
                 show_grid: bool = True) -> Path:
    """Draw a GMAT ``XYPlot``: each ``YVariables`` entry against ``XVariable``.

    Parameters
    ----------
    path : Path or str
        Image file to write.
    title : str
        Figure title (the plot's name).
    x_label : str
        The ``XVariable`` (e.g. ``'Sat.ElapsedDays'``).
    x : ndarray, shape (n,)
        X values. NaN entries break the lines (use them between propagation segments).
    series : mapping of str to ndarray, shape (n,)
        One line per ``YVariables`` entry, labelled by its name.
    y_label : str
        Y axis label (default: none; the legend names the series).
    solver_passes : sequence of (x, series)
        Trajectories of solver iterations (``SolverIterations = All``), drawn thin and pale
        behind the final data.
    show_grid : bool
        ``ShowGrid``.

    Returns
    -------
    Path
        The file written.
    """
    xv = np.asarray(x, dtype=float).ravel()
    fig = Figure(figsize=(9.0, 5.5), layout="constrained")
    ax = fig.add_subplot()
    for i, (px, pseries) in enumerate(solver_passes):
        for name, y in pseries.items():
            ax.plot(np.asarray(px, float), np.asarray(y, float), color="0.75", lw=0.6,
                    zorder=1, label="solver passes" if i == 0 and name == next(iter(pseries))
                    else None)
    for name, y in series.items():
        yv = np.asarray(y, dtype=float).ravel()
        if yv.shape != xv.shape:
            raise ValueError(f"series {name!r} has {yv.size} values for {xv.size} x values")
        ax.plot(xv, yv, lw=1.3, label=name, zorder=2,
                marker="." if xv.size < 50 else None)
    ax.set_title(title)
    ax.set_xlabel(x_label)
    if y_label:
        ax.set_ylabel(y_label)
    if series or solver_passes:
        ax.legend(loc="best", fontsize="small")
    ax.grid(show_grid, alpha=0.4)
    return _save(fig, path)


def _limits(points: list[np.ndarray]) -> tuple[np.ndarray, float]:
    """Centre and half-span (km) covering all points, for equal-aspect views."""
    allp = np.concatenate([p.reshape(-1, 3) for p in points]) if points else np.zeros((1, 3))
    allp = allp[np.all(np.isfinite(allp), axis=1)]
    if allp.size == 0:
        return np.zeros(3), 1.0
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    half = float(np.max(hi - lo)) / 2 * 1.08
    return (lo + hi) / 2, half if half > 0 else 1.0


def draw_orbit_view(path: Path | str, *, title: str, trajectories: Mapping[str, np.ndarray],
                    bodies: Mapping[str, tuple[np.ndarray, float]] | None = None,
                    frame_name: str = "EarthMJ2000Eq",
                    planes: Sequence[str] = ("XY", "XZ", "YZ"), view_3d: bool = True) -> Path:
    """Draw a GMAT ``OrbitView`` as plane projections (and a small 3-D view).

    Parameters
    ----------
    path : Path or str
        Image file to write.
    title : str
        Figure title (the view's name).
    trajectories : mapping of str to ndarray, shape (k, 3)
        Positions in km in the view's coordinate system, one array per spacecraft (``Add``
        list). NaN rows break the line.
    bodies : mapping of str to (position (3,), radius), optional
        Celestial bodies to draw as discs of their radius (km), e.g.
        ``{'Earth': (np.zeros(3), 6378.1363)}``.
    frame_name : str
        The view's ``CoordinateSystem``, used in the axis labels.
    planes : sequence of str
        Projections to draw, any of ``'XY'``, ``'XZ'``, ``'YZ'``.
    view_3d : bool
        Add a 3-D axes with equal scales.

    Returns
    -------
    Path
        The file written.

    Notes
    -----
    Each trajectory starts with a circle and ends with a cross. All panels share one scale
    (km), so the projections can be compared.
    """
    bodies = dict(bodies or {})
    for p in planes:
        if p not in PLANES:
            raise ValueError(f"unknown plane {p!r}; use {sorted(PLANES)}")
    trajs = {n: np.asarray(t, dtype=float).reshape(-1, 3) for n, t in trajectories.items()}
    body_pts = [np.asarray(pos, float).reshape(1, 3) + s * float(r)
                for pos, r in bodies.values() for s in (-1.0, 1.0)]
    centre, half = _limits(list(trajs.values()) + body_pts)
    n_panels = len(planes) + (1 if view_3d else 0)
    ncols = 2 if n_panels > 1 else 1
    nrows = (n_panels + ncols - 1) // ncols
    fig = Figure(figsize=(5.2 * ncols, 4.8 * nrows), layout="constrained")
    fig.suptitle(f"{title} ({frame_name})")
    colors = [f"C{i}" for i in range(10)]
    axes_names = "XYZ"
    for k, plane in enumerate(planes):
        i, j = PLANES[plane]
        ax = fig.add_subplot(nrows, ncols, k + 1)
        for bname, (pos, radius) in bodies.items():
            pos = np.asarray(pos, float)
            ax.add_patch(Circle((pos[i], pos[j]), float(radius), color="0.55", alpha=0.6,
                                zorder=1))
            ax.annotate(bname, (pos[i], pos[j]), fontsize="x-small", ha="center",
                        va="center", zorder=4)
        for c, (name, t) in enumerate(trajs.items()):
            col = colors[c % len(colors)]
            ax.plot(t[:, i], t[:, j], color=col, lw=1.0, label=name, zorder=2)
            good = t[np.all(np.isfinite(t), axis=1)]
            if len(good):
                ax.plot(good[0, i], good[0, j], "o", color=col, ms=4, zorder=3)
                ax.plot(good[-1, i], good[-1, j], "x", color=col, ms=6, zorder=3)
        ax.set_xlim(centre[i] - half, centre[i] + half)
        ax.set_ylim(centre[j] - half, centre[j] + half)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(f"{axes_names[i]} (km)")
        ax.set_ylabel(f"{axes_names[j]} (km)")
        ax.set_title(f"{plane} plane", fontsize="medium")
        ax.grid(True, alpha=0.3)
        ax.ticklabel_format(style="sci", scilimits=(-3, 4))
        if k == 0 and trajs:
            ax.legend(loc="upper right", fontsize="x-small")
    if view_3d:
        ax3 = fig.add_subplot(nrows, ncols, len(planes) + 1, projection="3d")
        u, v = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
        for pos, radius in bodies.values():
            pos = np.asarray(pos, float)
            r = float(radius)
            ax3.plot_surface(pos[0] + r * np.cos(u) * np.sin(v), pos[1] + r * np.sin(u) * np.sin(v),
                             pos[2] + r * np.cos(v), color="0.6", alpha=0.5, linewidth=0)
        for c, (name, t) in enumerate(trajs.items()):
            ax3.plot(t[:, 0], t[:, 1], t[:, 2], color=colors[c % len(colors)], lw=0.9)
        ax3.set_xlim(centre[0] - half, centre[0] + half)
        ax3.set_ylim(centre[1] - half, centre[1] + half)
        ax3.set_zlim(centre[2] - half, centre[2] + half)
        ax3.set_box_aspect((1, 1, 1))
        ax3.set_xlabel("X (km)")
        ax3.set_ylabel("Y (km)")
        ax3.set_zlabel("Z (km)")
        ax3.set_title("3-D", fontsize="medium")
    return _save(fig, path)
