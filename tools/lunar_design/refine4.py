"""Refine a connect2_<k>.json solution by least squares with the Sun-Earth L1 burn split into NSEG equal segments of their own direction
(the 2-segment planner with each half split in two), from a refine/connect2 JSON.
Usage: PYTHONPATH=<engine> python refine4.py IN.json OUT.json [nfev] [nseg]"""
from __future__ import annotations
import json, sys, time
import numpy as np
from scipy.optimize import least_squares
from model import Model
from planner import Planner, R_S, V_S, scaled_gap


if __name__ == "__main__":
    d = json.load(open(sys.argv[1]))
    nfev = int(sys.argv[3]) if len(sys.argv) > 3 else 500
    nseg = int(sys.argv[4]) if len(sys.argv) > 4 else 4
    m = Model()
    tm = d["TM"]
    pl = Planner(m, d["t_ref"], np.array(d["x_ref"]), tm, nseg=nseg)
    p = d["p"]
    if len(p) == 10:
        h = nseg // 2
        dirs = [p[5], p[6]] * h + [p[7], p[8]] * (nseg - h)
        p = p[:5] + dirs + [p[9]]
    p0 = np.array(p)
    lb = np.array([1.0, -3.3, -1.5, 8, 5] + [-50, -1.5] * nseg + [0.05])
    ub = np.array([4.0, 3.3, 1.5, 80, 70] + [50, 1.5] * nseg + [30])
    xs = np.array([0.01, 1e-3, 1e-3, 0.5, 0.5] + [0.05, 0.05] * nseg + [0.1])

    def f(q):
        return scaled_gap(pl, q)

    tic = time.time()
    print("start", np.linalg.norm(f(p0)[:3]) * R_S, flush=True)
    sol = least_squares(f, np.clip(p0, lb + 1e-9, ub - 1e-9), bounds=(lb, ub), x_scale=xs, diff_step=1e-8,
                        max_nfev=nfev, method="trf", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    r = f(sol.x)
    dr, dv = np.linalg.norm(r[:3]) * R_S, np.linalg.norm(r[3:]) * V_S * 1e3
    print("nseg %d gap %.4f km %.6f m/s nfev %d t %.0f s" % (nseg, dr, dv, sol.nfev, time.time() - tic),
          np.round(sol.x, 5).tolist(), flush=True)
    d.update(p=sol.x.tolist(), dr_km=dr, dv_mps=dv, nseg=nseg)
    json.dump(d, open(sys.argv[2], "w"), indent=1)
