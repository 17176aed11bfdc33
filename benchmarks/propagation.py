"""Propagation benchmark: the reference problem of design/PERFORMANCE.md.

Earth-centred ICRF, Earth point mass + Moon and Sun point masses (indirect terms) from DE421,
epoch 2019-01-01 00:00:00 TDB, 30 days, r0 = [200000, 250000, 50000] km, v0 = [-0.6, 0.5, 0.1]
km/s; variant with 1 mN on 14 kg along the velocity (mass constant). GMAT's default GMs.

Compared in one process (medians of repeated runs; compilation excluded, warm-up first):
* engine: missionseq's compiled integrator (``Propagator`` / ``Run.advance``),
* scipy: ``solve_ivp`` DOP853 at rtol 1e-12 with jplephem lookups in a Python right-hand side,
* heyoka: Taylor integrator; the Moon and Sun enter as the same Chebyshev segments as heyoka
  expressions in time whose coefficients are runtime parameters, updated at each segment
  boundary (one compiled integrator, restarted per 4-day segment).
Errors: final position against a converged reference (scipy DOP853 rtol 2.3e-14, its smallest, with jplephem; within 0.5 mm of heyoka at tol 1e-15 and of the engine at 1e-14).

Run: ``python benchmarks/propagation.py [--json] [--repeat N]``; ``--sweep`` times the engine's
integrators and heyoka over their tolerances and prints the time ratio at equal accuracy.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from missionseq.ephem import DE421Ephemeris
from missionseq.ephem.constants import body_constants
from missionseq.propagation import (ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec,
                                    ThrustSpec)

JD0 = 2458484.5
T0 = (JD0 - 2451545.0) * 86400.0
DAYS = 30.0
T1 = T0 + DAYS * 86400.0
Y0 = np.array([200000.0, 250000.0, 50000.0, -0.6, 0.5, 0.1])
MU_E, MU_M, MU_S = (body_constants(b).mu for b in ("Earth", "Luna", "Sun"))
THRUST_N, MASS = 1e-3, 14.0


def jpl_rhs_factory(thrust: bool):
    from jplephem.ephem import Ephemeris
    import de421

    eph = Ephemeris(de421)
    k = 1.0 / (1.0 + eph.EMRAT)

    def f(t, y):
        jd_frac = (t - T0) / 86400.0
        m = eph.position("moon", JD0, jd_frac).ravel()
        emb = eph.position("earthmoon", JD0, jd_frac).ravel()
        s = eph.position("sun", JD0, jd_frac).ravel() - (emb - k * m)
        r, v = y[:3], y[3:]
        a = -MU_E * r / np.linalg.norm(r) ** 3
        for mu, b in ((MU_M, m), (MU_S, s)):
            d = b - r
            a += mu * (d / np.linalg.norm(d) ** 3 - b / np.linalg.norm(b) ** 3)
        if thrust:
            a += THRUST_N * 1e-3 / MASS * v / np.linalg.norm(v)
        return np.r_[v, a]

    return f


def scipy_run(thrust: bool, rtol: float) -> np.ndarray:
    sol = solve_ivp(jpl_rhs_factory(thrust), (T0, T1), Y0, method="DOP853", rtol=rtol, atol=1e-12 * rtol / 1e-12)
    return sol.y[:3, -1]


def engine(integrator: str, accuracy: float, max_step: float = 1e6, error_control: str = "RSSState"):
    """The engine's propagator. MaxStep is opened up (GMAT's default 2700 s would force ~960
    steps on this 30-day arc); the step is then governed by Accuracy, as in the anchors."""
    spec = PropagatorSpec(IntegratorSpec(integrator, accuracy=accuracy, max_step=max_step),
                          ForceModelSpec("Earth", ("Luna", "Sun"), error_control=error_control))
    return Propagator(spec, DE421Ephemeris(), (T0, T1))


def engine_run(prop: Propagator, thrust: bool) -> np.ndarray:
    thr = [[ThrustSpec((1.0, 0.0, 0.0), "VNB", thrust_n=THRUST_N, isp_s=1000.0)]] if thrust else None
    return prop.start(T0, Y0, [MASS], thrust=thr).advance(T1, record=False).states[0, :3]


def heyoka_setup(table, thrust: bool, tol: float):
    import heyoka as hy

    x, y, z, vx, vy, vz = hy.make_vars("x", "y", "z", "vx", "vy", "vz")
    nc = table.coef.shape[3]
    u = 2.0 * (hy.time - hy.par[0]) / table.seg_len - 1.0
    T = [hy.expression(1.0), u]
    for _ in range(2, nc):
        T.append(2.0 * u * T[-1] - T[-2])
    body = []
    for b in range(2):
        comp = []
        for i in range(3):
            comp.append(hy.sum([hy.par[1 + (b * 3 + i) * nc + kk] * T[kk] for kk in range(nc)]))
        body.append(comp)
    r3 = (x**2 + y**2 + z**2) ** 1.5
    acc = [-MU_E * q / r3 for q in (x, y, z)]
    for mu, (bx, by, bz) in zip((MU_M, MU_S), body):
        d3 = ((bx - x) ** 2 + (by - y) ** 2 + (bz - z) ** 2) ** 1.5
        b3 = (bx**2 + by**2 + bz**2) ** 1.5
        acc = [acc[0] + mu * ((bx - x) / d3 - bx / b3), acc[1] + mu * ((by - y) / d3 - by / b3),
               acc[2] + mu * ((bz - z) / d3 - bz / b3)]
    if thrust:
        vn = hy.sqrt(vx**2 + vy**2 + vz**2)
        f = THRUST_N * 1e-3 / MASS
        acc = [acc[0] + f * vx / vn, acc[1] + f * vy / vn, acc[2] + f * vz / vn]
    sys_ = [(x, vx), (y, vy), (z, vz), (vx, acc[0]), (vy, acc[1]), (vz, acc[2])]
    ta = hy.taylor_adaptive(sys_, list(Y0), time=T0, tol=tol, pars=np.zeros(1 + 6 * nc))
    return ta


def heyoka_run(ta, table) -> np.ndarray:
    nc = table.coef.shape[3]
    ta.time = T0
    ta.state[:] = Y0
    k0 = int((T0 - table.t0) // table.seg_len)
    k = k0
    while ta.time < T1:
        seg_start = table.t0 + k * table.seg_len
        ta.pars[0] = seg_start
        ta.pars[1:] = table.coef[:, k, :, :].reshape(-1)
        ta.propagate_until(min(seg_start + table.seg_len, T1))
        k += 1
    return ta.state[:3].copy()


def timed(fn, repeat: int) -> tuple[float, np.ndarray]:
    out = fn()  # warm-up (compilation excluded)
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


ENGINE_SWEEP = [(integ, acc) for integ in ("PrinceDormand78", "PrinceDormand853", "RungeKutta89")
                for acc in (1e-13, 1e-12, 1e-11, 1e-10, 1e-9, 1e-8)]
HEYOKA_SWEEP = (1e-15, 1e-13, 1e-12, 1e-11, 1e-10, 1e-9, 1e-8)
#: scipy's smallest accepted rtol (100 eps): the independent reference of every error
REF_RTOL = 2.3e-14
#: consecutive runs of one configuration per round of the sweep
BLOCK = 10


def sweep(repeat: int, as_json: bool) -> None:
    """Time against error for the engine's integrators and heyoka (ballistic case), and the
    engine/heyoka time ratio at equal accuracy: for each heyoka tolerance, the fastest engine
    configuration whose error is at most heyoka's (or the reference floor)."""
    ref = scipy_run(False, REF_RTOL)
    # every configuration is timed in every round (a warm block of BLOCK consecutive runs, its
    # median), rounds repeated: load from other jobs falls on all configurations alike, and each
    # is measured with warm caches as in a long propagation (medians over the rounds)
    runs = []
    table = None
    for integ, acc in ENGINE_SWEEP:
        prop = engine(integ, acc)
        table = prop.table
        runs.append(({"method": f"engine {integ}", "setting": acc}, lambda p=prop: engine_run(p, False)))
    for tol in HEYOKA_SWEEP:
        ta = heyoka_setup(table, False, tol)
        runs.append(({"method": "heyoka", "setting": tol}, lambda ta=ta: heyoka_run(ta, table)))
    finals = [fn() for _, fn in runs]  # warm-up (compilation excluded)
    times: list[list[float]] = [[] for _ in runs]
    for _ in range(max(1, repeat // BLOCK)):
        for i, (_, fn) in enumerate(runs):
            block = []
            for _ in range(BLOCK):
                t = time.perf_counter()
                fn()
                block.append(time.perf_counter() - t)
            times[i].append(statistics.median(block))
    rows, hy_rows = [], []
    for (info, _), r, ts in zip(runs, finals, times):
        row = {**info, "time_s": statistics.median(ts), "err_m": float(np.linalg.norm(r - ref) * 1e3), "r": r}
        (hy_rows if info["method"] == "heyoka" else rows).append(row)
    for row in rows:
        row.pop("r")
    ref_gap = float(np.linalg.norm(hy_rows[0]["r"] - ref) * 1e3)
    # errors below twice the reference's own distance from the converged Taylor solution are
    # not resolved
    floor = max(2.0 * ref_gap, 1e-4)
    ratios = []
    for h in hy_rows[1:]:
        if h["err_m"] > 1.0:
            continue
        need = max(h["err_m"], floor)
        ok = [e for e in rows if e["err_m"] <= need]
        best = min(ok, key=lambda e: e["time_s"]) if ok else None
        ratios.append({"heyoka_tol": h["setting"], "heyoka_s": h["time_s"], "heyoka_err_m": h["err_m"],
                       "engine": None if best is None else f"{best['method'][7:]} {best['setting']:g}",
                       "engine_s": None if best is None else best["time_s"],
                       "engine_err_m": None if best is None else best["err_m"],
                       "ratio": None if best is None else best["time_s"] / h["time_s"]})
    for h in hy_rows:
        h.pop("r")
    if as_json:
        print(json.dumps({"engine": rows, "heyoka": hy_rows, "reference_gap_m": ref_gap, "floor_m": floor,
                          "equal_accuracy": ratios}))
        return
    print(f"reference (scipy DOP853 rtol {REF_RTOL:g}) vs heyoka tol 1e-15: {ref_gap * 1e3:.2f} mm apart")
    for e in rows + hy_rows:
        print(f"{e['method']:26s} {e['setting']:8.0e}  {e['time_s'] * 1e3:7.3f} ms  {e['err_m']:10.4f} m")
    print("equal accuracy (fastest engine configuration with error <= heyoka's, floor "
          f"{floor * 1e3:.2f} mm):")
    for q in ratios:
        if q["engine"] is None:
            print(f"  heyoka tol {q['heyoka_tol']:g} ({q['heyoka_err_m']:.4f} m, {q['heyoka_s'] * 1e3:.3f} ms): no engine "
                  "configuration as accurate")
            continue
        print(f"  heyoka tol {q['heyoka_tol']:g}: {q['heyoka_s'] * 1e3:.3f} ms ({q['heyoka_err_m']:.4f} m)   engine "
              f"{q['engine']}: {q['engine_s'] * 1e3:.3f} ms ({q['engine_err_m']:.4f} m)   ratio {q['ratio']:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", action="store_true",
                    help="time against error for the engine's integrators and heyoka; ratio at equal accuracy")
    ap.add_argument("--json", action="store_true", help="print one JSON line (ballistic case)")
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--integrator", default="PrinceDormand78")
    ap.add_argument("--accuracy", type=float, default=1e-11)
    ap.add_argument("--error-control", default="RSSState", help="GMAT ErrorControl (default RSSState)")
    ap.add_argument("--heyoka-tol", type=float, default=1e-12)
    args = ap.parse_args()
    if args.sweep:
        sweep(args.repeat, args.json)
        return
    results = {}
    prop = engine(args.integrator, args.accuracy, error_control=args.error_control)
    for thrust in (False, True):
        ref = scipy_run(thrust, REF_RTOL)
        t_eng, r_eng = timed(lambda: engine_run(prop, thrust), args.repeat)
        t_sp, r_sp = timed(lambda: scipy_run(thrust, 1e-12), max(1, args.repeat // 10))
        try:
            ta = heyoka_setup(prop.table, thrust, args.heyoka_tol)
            t_hy, r_hy = timed(lambda: heyoka_run(ta, prop.table), args.repeat)
            hy_err = float(np.linalg.norm(r_hy - ref) * 1e3)
        except ImportError:
            t_hy, hy_err = float("nan"), float("nan")
        results["thrust" if thrust else "ballistic"] = {
            "engine_s": t_eng, "scipy_s": t_sp, "heyoka_s": t_hy,
            "engine_err_m": float(np.linalg.norm(r_eng - ref) * 1e3),
            "scipy_err_m": float(np.linalg.norm(r_sp - ref) * 1e3), "heyoka_err_m": hy_err}
    # batching: 13 sigma-point-like states through one compiled call vs 13 runs
    rng = np.random.default_rng(0)
    states = Y0 + rng.normal(size=(13, 6)) * np.r_[np.ones(3), 1e-5 * np.ones(3)]
    t_batch, _ = timed(lambda: prop.propagate_many(T0, states, T1), max(1, args.repeat // 4))
    t_loop, _ = timed(lambda: [prop.start(T0, s).advance(T1, record=False) for s in states],
                      max(1, args.repeat // 4))
    results["batch13"] = {"batch_s": t_batch, "loop_s": t_loop}
    if args.json:
        b = results["ballistic"]
        print(json.dumps({k: b[k] for k in ("engine_s", "scipy_s", "heyoka_s", "engine_err_m")}))
        return
    print(f"engine: {args.integrator} ErrorControl {args.error_control} Accuracy {args.accuracy:g} MaxStep 1e6 s; "
          "scipy DOP853 rtol 1e-12; "
          f"heyoka tol {args.heyoka_tol:g}; reference scipy DOP853 rtol {REF_RTOL:g} + jplephem; medians, "
          "compilation excluded")
    for case in ("ballistic", "thrust"):
        r = results[case]
        print(f"{case:9s} engine {r['engine_s'] * 1e3:8.3f} ms ({r['engine_err_m']:.3f} m)  "
              f"scipy {r['scipy_s'] * 1e3:8.1f} ms ({r['scipy_err_m']:.3f} m)  "
              f"heyoka {r['heyoka_s'] * 1e3:8.3f} ms ({r['heyoka_err_m']:.3f} m)  "
              f"scipy/engine {r['scipy_s'] / r['engine_s']:6.0f}x  engine/heyoka {r['engine_s'] / r['heyoka_s']:.2f}")
    b = results["batch13"]
    print(f"13 states: propagate_many {b['batch_s'] * 1e3:.2f} ms, 13 x advance {b['loop_s'] * 1e3:.2f} ms "
          f"({b['loop_s'] / b['batch_s']:.2f}x)")


if __name__ == "__main__":
    main()
