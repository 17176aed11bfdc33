"""The compiled one-epoch Hermite interpolant (event location) equals the numpy one to the bit,
and both interpolate a known polynomial trajectory exactly."""
from __future__ import annotations

import numpy as np
import pytest

from missionseq.kernels.dense import hermite_into
from missionseq.propagation.dense import hermite_states


@pytest.mark.parametrize("nsc, nd", [(1, 7), (2, 7), (1, 43)])
def test_compiled_point_equals_numpy_bit_for_bit(nsc, nd):
    rng = np.random.default_rng(11 + nd + nsc)
    for _ in range(2000):
        y0 = rng.normal(size=nsc * nd) * 10.0 ** rng.uniform(-3, 6, size=nsc * nd)
        y1 = y0 + rng.normal(size=nsc * nd)
        f0, f1 = rng.normal(size=nsc * nd) * 1e-3, rng.normal(size=nsc * nd) * 1e-3
        t0 = rng.uniform(-1e9, 1e9)
        t1 = t0 + rng.uniform(-1e5, 1e5)
        tq = t0 + rng.uniform(0.0, 1.0) * (t1 - t0)
        ref = hermite_states(t0, y0, f0, t1, y1, f1, np.array([tq]), nsc, nd)[0]
        out = np.full((nsc, nd), 7.0)
        hermite_into(t0, y0, f0, t1, y1, f1, tq, nsc, nd, out)
        assert out[:, :7].tobytes() == ref.tobytes()
        assert np.all(out[:, 7:] == 7.0)  # columns past the mass untouched


def test_quintic_trajectory_is_reproduced():
    """r(t) = a quintic: position, velocity and acceleration at the ends fix it, so the
    interpolant is exact (outside truth: the polynomial itself)."""
    c = np.array([[1.0, -2.0, 0.5, 0.25, -0.1, 0.03], [0.0, 1.0, 2.0, -1.0, 0.2, -0.05],
                  [3.0, 0.0, -0.5, 0.1, 0.0, 0.01]])
    r = lambda t: np.array([np.polyval(ci[::-1], t) for ci in c])  # noqa: E731
    v = lambda t: np.array([np.polyval(np.polyder(ci[::-1]), t) for ci in c])  # noqa: E731
    a = lambda t: np.array([np.polyval(np.polyder(ci[::-1], 2), t) for ci in c])  # noqa: E731
    t0, t1 = 0.5, 2.0
    y0, y1 = np.r_[r(t0), v(t0), 10.0], np.r_[r(t1), v(t1), 9.0]
    f0, f1 = np.r_[v(t0), a(t0), -1.0], np.r_[v(t1), a(t1), -1.0]
    for tq in (0.5, 0.9, 1.37, 2.0):
        out = np.empty((1, 7))
        hermite_into(t0, y0, f0, t1, y1, f1, tq, 1, 7, out)
        assert out[0, :3] == pytest.approx(r(tq), rel=1e-13, abs=1e-13)
        assert out[0, 3:6] == pytest.approx(v(tq), rel=1e-12, abs=1e-12)
        assert out[0, 6] == pytest.approx(10.0 - (tq - t0) / (t1 - t0))
