"""Least-squares connection in the script's own parametrisation (planner.py), started from the
best candidates of scan_fb.py. For each: the DRO reference state is put 10 days before the
candidate arrival (ArrShift0 = 10), the long burn is the candidate's, split at TM = TE - 1.
Writes connect2_<k>.json with the parameters, the reference DRO state and the gap.

Usage: PYTHONPATH=<engine> python connect2.py scan_fb_1.json [first] [count] [nfev]
"""
from __future__ import annotations
import json, sys, time
import numpy as np
from scipy.optimize import least_squares
from model import Model, DAY, greg
from dro import dro_state, dro, MU_EARTH, MU_MOON
from planner import Planner, T_DEP, NAMES, R_S, V_S, scaled_gap

LB = np.array([1.0, -1.5, -1.5, 8, 5, -50, -1.5, -50, -1.5, 0.05])
UB = np.array([4.0, 1.5, 1.5, 80, 70, 50, 1.5, 50, 1.5, 30])
XS = np.array([0.01, 1e-3, 1e-3, 0.5, 0.5, 0.05, 0.05, 0.05, 0.05, 0.1])
PER_DAYS = dro()[1] / np.sqrt((MU_EARTH + MU_MOON) / 384400.0**3) / 86400


def solve(m, cand, nfev):
    dd, ph = cand["arr"]
    t_ref = T_DEP + (dd - 10) * DAY
    ph_ref = (ph - 10 / PER_DAYS) % 1.0
    x_ref = dro_state(m, t_ref, ph_ref)
    tm = cand["match_day"]
    pl = Planner(m, t_ref, x_ref, tm)
    p0 = np.array([2.3, cand["pre"][0], cand["pre"][1], cand["ts"], cand["dur"], cand["az"], cand["el"],
                   cand["az"], cand["el"], 10.0])
    p0 = np.clip(p0, LB + 1e-9, UB - 1e-9)

    def f(p):
        return scaled_gap(pl, p)

    # keep TS < TM < TE with a soft penalty through ordering: re-parametrise? keep simple: bounds + check
    sol = least_squares(f, p0, bounds=(LB, UB), x_scale=XS, diff_step=1e-8, max_nfev=nfev, method="trf", xtol=1e-14, ftol=1e-14, gtol=1e-14)
    r = f(sol.x)
    print("   start gap", np.linalg.norm(f(p0)[:3]) * R_S, "km", flush=True)
    return sol.x, r, t_ref, x_ref, tm


if __name__ == "__main__":
    cands = json.load(open(sys.argv[1]))
    first = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    count = int(sys.argv[3]) if len(sys.argv) > 3 else 4
    nfev = int(sys.argv[4]) if len(sys.argv) > 4 else 150
    m = Model()
    for k in range(first, first + count):
        tic = time.time()
        x, r, t_ref, x_ref, tm = solve(m, cands[k], nfev)
        dr, dv = np.linalg.norm(r[:3]) * R_S, np.linalg.norm(r[3:]) * V_S * 1e3
        print(k, "gap %.3f km %.5f m/s" % (dr, dv), "t %.0f s" % (time.time() - tic),
              dict(zip(NAMES, np.round(x, 5))), flush=True)
        json.dump(dict(p=x.tolist(), names=NAMES, dr_km=dr, dv_mps=dv, t_ref_utc=greg(t_ref), t_ref=t_ref,
                       x_ref=x_ref.tolist(), TM=tm, cand=cands[k]), open(f"connect2_{k}.json", "w"), indent=1)
