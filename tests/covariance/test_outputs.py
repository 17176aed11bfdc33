"""Plots, the summary table and the progress bar."""
import io

import numpy as np
import pytest

from missionseq.covariance import ProgressBar, linear_covariance, monte_carlo, summary_table, unscented_transform
from missionseq.covariance.plots import ellipse_xy, plot_input_points, plot_mc_convergence, plot_output_clouds
from missionseq.covariance.toys import PolarToCartesian

X0 = np.array([1.0, 0.6])
P0 = np.array([[0.02, 0.005], [0.005, 0.09]])


@pytest.fixture(scope="module")
def results():
    f = PolarToCartesian()
    return {
        "MC": monte_carlo(f, X0, P0, samples=300, seed=1),
        "LC": linear_covariance(f, X0, P0),
        "UT": unscented_transform(f, X0, P0, kappa=1.0),
    }


def test_ellipse_is_the_one_sigma_contour():
    C = np.array([[4.0, 1.0], [1.0, 2.0]])
    e = ellipse_xy(C)
    q = np.einsum("ni,ij,nj->n", e, np.linalg.inv(C), e)
    np.testing.assert_allclose(q, 1.0, rtol=1e-12)


def test_plots_write_png(tmp_path, results):
    six = np.diag([0.4, 0.2, 20, 6e-10, 2e-10, 2e-9])
    ut6 = unscented_transform(lambda x: x[:2], np.zeros(6), six)
    paths = [
        plot_input_points(tmp_path / "in.png", np.zeros(6), six, ut6.inputs, names=["x", "y", "z", "vx", "vy", "vz"]),
        plot_output_clouds(tmp_path / "out.png", results, names=["x", "y"]),
        plot_mc_convergence(tmp_path / "conv.png", results["MC"], references={"LC": results["LC"], "UT": results["UT"]}),
    ]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_summary_table_rows_and_values(results):
    text = summary_table(results, names=["x", "y"], unit="m", scale=1.0, digits=3)
    lines = text.splitlines()
    rows = {ln.split()[0]: ln.split() for ln in lines if ln.split() and ln.split()[0] in results}
    assert set(rows) == {"MC", "LC", "UT"}
    for k, r in results.items():
        assert rows[k][1] == f"{r.sigma[0]:.3f}" and rows[k][3] == f"{r.delta:.3f}"
    assert "95% CI" in text and "N = 300 samples" in text


def test_progress_bar_text_and_tty_default():
    s = io.StringIO()
    bar = ProgressBar("MC", stream=s)
    assert not bar.enabled  # not a TTY
    bar(0, 100, 0)
    s2 = io.StringIO()
    bar2 = ProgressBar("MC", stream=s2, enabled=True, min_interval=0.0)
    bar2.line(20, 100, 0, now=0.0)  # resumed at 20
    text = bar2.line(60, 100, 2, now=4.0)
    assert "60/100" in text and "10.00/s" in text and "ETA 00:04" in text and "failed 2" in text and "resumed 20" in text
    bar2(100, 100, 2)
    assert s2.getvalue().endswith("\n") and "100/100" in s2.getvalue()
    quiet = ProgressBar("MC", stream=s2, enabled=True, quiet=True)
    assert not quiet.enabled


def test_summary_table_auto_digits_keep_small_dispersions_visible():
    from missionseq.covariance import linear_covariance
    from missionseq.covariance.tables import summary_table

    # sigma of each output = 1e-5 * 0.1 km/s = 1e-3 m/s: three significant digits, not 0.000
    r = linear_covariance(lambda x: 1e-5 * x[:3], np.zeros(6), np.eye(6) * 1e-2)
    row = [ln for ln in summary_table({"LC": r}, scale=1e3, digits=None).splitlines() if ln.startswith("LC")][0]
    assert row.split()[1:4] == ["0.00100"] * 3
    row3 = [ln for ln in summary_table({"LC": r}, scale=1e3, digits=3).splitlines() if ln.startswith("LC")][0]
    assert row3.split()[1] == "0.001"
