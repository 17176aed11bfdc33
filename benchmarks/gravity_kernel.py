"""Cost of the compiled spherical-harmonic kernel against the point-mass term it extends.

    python benchmarks/gravity_kernel.py [--degree 8] [--json]

Baseline in the same run: the central-body point-mass acceleration (the degree-0 field), timed
the same way (a compiled loop of n calls). Prints ns per call for the acceleration alone and with
its partials (the STM's gravity-gradient matrix), and their ratios to the baseline.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
from numba import njit

from missionseq.dynamics.gravity_field import load_gravity_field
from missionseq.kernels.gravity import harmonic_accel


@njit(cache=False)
def _loop_harmonic(r, mu, R, C, S, deg, n, wp):
    a = np.zeros(3)
    G = np.zeros((3, 3))
    s = 0.0
    for _ in range(n):
        r[0] += 1e-9
        harmonic_accel(r, mu, R, C, S, deg, deg, a, G, wp)
        s += a[0]
    return s


@njit(cache=False)
def _loop_point_mass(r, mu, n):
    s = 0.0
    for _ in range(n):
        r[0] += 1e-9
        r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
        s += -mu * r[0] / (r2 * np.sqrt(r2))
    return s


def _per_call(fn, *args, n: int, repeat: int = 5) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args)
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--degree", type=int, default=8)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    g = load_gravity_field("JGM2", args.degree, args.degree)
    r = np.array([7000.0, -1200.0, 3000.0])
    n = 20000
    _loop_point_mass(r, g.mu, 10)
    _loop_harmonic(r, g.mu, g.radius, g.C, g.S, args.degree, 10, False)
    _loop_harmonic(r, g.mu, g.radius, g.C, g.S, args.degree, 10, True)
    base = _per_call(_loop_point_mass, r, g.mu, n, n=n)
    acc = _per_call(_loop_harmonic, r, g.mu, g.radius, g.C, g.S, args.degree, n, False, n=n)
    par = _per_call(_loop_harmonic, r, g.mu, g.radius, g.C, g.S, args.degree, n, True, n=n)
    out = {"degree": args.degree, "point_mass_ns": base * 1e9, "harmonic_ns": acc * 1e9,
           "harmonic_with_partials_ns": par * 1e9, "harmonic_over_point_mass": acc / base,
           "partials_over_point_mass": par / base}
    if args.json:
        print(json.dumps({k: round(v, 2) if isinstance(v, float) else v for k, v in out.items()}))
        return
    print(f"JGM-2 {args.degree}x{args.degree}: point mass {base * 1e9:.1f} ns, harmonic {acc * 1e9:.0f} ns "
          f"({acc / base:.0f}x), with partials {par * 1e9:.0f} ns ({par / base:.0f}x)")


if __name__ == "__main__":
    main()
