"""Cost of the differential corrector's Newton step (``missionseq.solvers.linalg.factorize``) on
multiple-shooting Jacobians: the sparse route (no dense matrix) for 2,106 and 6,006 variables,
square / underdetermined / overdetermined, and the dense route at the planner's 102 x 166.

Usage: ``OPENBLAS_NUM_THREADS=1 python benchmarks/newton_step.py [--dense-too]`` from the
repository root (``--dense-too`` also forces the dense SVD route on the 2,106-variable square case,
about 17 s). The numbers in docs/solvers.md come from this script.
"""
from __future__ import annotations

import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests" / "solvers")]

from missionseq.solvers.linalg import factorize  # noqa: E402
from test_newton_step import names, shooting_jacobian  # noqa: E402


def one(jac, tol, r, **kw):
    m, n = jac.shape
    op = factorize(jac, tol, names(n, "v"), names(m, "g"), residual=r, **kw)
    return op, -(op @ r)


def main() -> None:
    rng = np.random.default_rng(20)
    for segments in (350, 1000):
        for extra in (0, -3, 3):
            jac = shooting_jacobian(segments, extra, rng)
            m, n = jac.shape
            r, tol = rng.standard_normal(m), np.full(m, 1e-6)
            best = min(_timed(lambda: one(jac, tol, r)) for _ in range(3))
            tracemalloc.start()
            op, _ = one(jac, tol, r)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            c = op.conditioning
            print(f"{m} x {n}  nnz {jac.nnz}  {c['method']}  best {best:.3f} s  peak {peak / 1e6:.1f} MB "
                  f"(dense J {8 * m * n / 1e6:.0f} MB)  sigma ratio {c['ratio']:.3e}")
    jac = rng.standard_normal((102, 166))
    r, tol = rng.standard_normal(102), np.full(102, 1e-3)
    best = min(_timed(lambda: one(jac, tol, r)) for _ in range(5))
    print(f"dense route 102 x 166: {best * 1e3:.1f} ms")
    if "--dense-too" in sys.argv:
        jac = shooting_jacobian(350, 0, np.random.default_rng(20))
        m, _ = jac.shape
        r, tol = np.random.default_rng(1).standard_normal(m), np.full(m, 1e-6)
        t = time.perf_counter()
        dense_op, dense_step = one(jac, tol, r, dense_max_entries=float("inf"))
        elapsed = time.perf_counter() - t
        sparse_op, sparse_step = one(jac, tol, r)
        print(f"dense route forced on {jac.shape}: {elapsed:.1f} s, ratio {dense_op.conditioning['ratio']:.5e} "
              f"(sparse estimate {sparse_op.conditioning['ratio']:.5e}), step difference "
              f"{np.max(np.abs(dense_step - sparse_step)) / np.max(np.abs(dense_step)):.1e}")


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
