"""XYPlot and OrbitView images: written, real PNGs of sane size, content where it should be."""
from __future__ import annotations

import numpy as np
import pytest
from matplotlib.image import imread

from missionseq.io.plots import draw_orbit_view, draw_xy_plot

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _circle(r, n=400):
    t = np.linspace(0, 2 * np.pi, n)
    return np.c_[r * np.cos(t), r * np.sin(t), 0.1 * r * np.sin(t)]


def _ink_fraction(path):
    img = imread(path)[..., :3]
    return float(np.mean(np.any(img < 0.9, axis=-1)))


def test_xy_plot_png(tmp_path):
    x = np.linspace(0, 1, 500)
    out = draw_xy_plot(tmp_path / "plots" / "XYPlot1.png", title="XYPlot1",
                       x_label="Sat.ElapsedDays", x=x,
                       series={"Sat.RMAG": 7000 + 10 * np.sin(20 * x), "Sat.VMAG": 7 + x},
                       solver_passes=[(x, {"Sat.RMAG": 6990 + 0 * x})])
    data = out.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert 10_000 < len(data) < 2_000_000
    img = imread(out)
    assert img.shape[0] > 400 and img.shape[1] > 700        # 9 x 5.5 in at 110 dpi
    assert 0.01 < _ink_fraction(out) < 0.6                  # something drawn, not a black box


def test_xy_plot_rejects_mismatched_series(tmp_path):
    with pytest.raises(ValueError):
        draw_xy_plot(tmp_path / "p.png", title="t", x_label="x", x=np.arange(3),
                     series={"y": np.arange(4)})


def test_orbit_view_png_and_pdf(tmp_path):
    trajs = {"LEO": _circle(7000.0), "GEO": _circle(42164.0)}
    bodies = {"Earth": (np.zeros(3), 6378.1363)}
    out = draw_orbit_view(tmp_path / "OrbitView1.png", title="OrbitView1",
                          trajectories=trajs, bodies=bodies, frame_name="EarthMJ2000Eq")
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert 20_000 < out.stat().st_size < 3_000_000
    img = imread(out)
    assert img.shape[0] > 800 and img.shape[1] > 800        # 2 x 2 panels
    pdf = draw_orbit_view(tmp_path / "ov.pdf", title="ov", trajectories=trajs, bodies=None,
                          planes=("XY",), view_3d=False)
    assert pdf.read_bytes()[:5] == b"%PDF-"


def test_orbit_view_draws_the_body_where_it_is(tmp_path):
    # One XY panel, no 3-D: the Earth disc is at the centre of the square view.
    out = draw_orbit_view(tmp_path / "ov.png", title="ov", trajectories={"S": _circle(9000.0)},
                          bodies={"Earth": (np.zeros(3), 6378.1363)}, planes=("XY",),
                          view_3d=False)
    img = imread(out)[..., :3]
    h, w = img.shape[:2]
    grey = np.all(np.abs(img - img.mean(axis=-1, keepdims=True)) < 0.03, axis=-1) & \
        (img.mean(axis=-1) < 0.85) & (img.mean(axis=-1) > 0.4)
    ys, xs = np.nonzero(grey)
    assert len(xs) > 1000
    cy, cx = ys.mean() / h, xs.mean() / w
    assert 0.35 < cx < 0.65 and 0.35 < cy < 0.65


def test_orbit_view_rejects_unknown_plane(tmp_path):
    with pytest.raises(ValueError):
        draw_orbit_view(tmp_path / "ov.png", title="ov", trajectories={}, planes=("XW",))
