"""Find a connected transfer: forward leg (deployment -> pre-flyby burn -> flyby -> first half of
the long burn -> match epoch) against the backward leg (DRO at arrival -> 7-day braking burn
backward -> coast backward -> second half of the long burn backward -> match epoch).
A multi-start on the residual, then scipy least_squares on the 6-D match (scaled).

Run:  PYTHONPATH=<engine> python connect.py [--starts N] > connect.log
Writes the best solution to design.json.
"""
from __future__ import annotations
import json, sys, time
import numpy as np
from scipy.optimize import least_squares
from model import Model, utc, greg, DAY, unit
from dro import dro_state
from missionseq.propagation import PropagationError

m = Model()
T_DEP = utc("16 Nov 2022 12:30:00.000")
X_DEP = np.array([-57700, 7165, -24548, -3.029, -0.729, -0.904])
PRE_START, PRE_DUR = 1.0, 2.3   # days after deployment, days
DRO_DUR = 7.0
R_SCALE, V_SCALE = 1.0e4, 1.0e-2
NAMES = ["a1", "b1", "ts", "dfw", "dbw", "dcoast", "af", "bf", "ab", "bb", "phase"]

def unpack(p):
    a1, b1, ts, dfw, dbw, dco, af, bf, ab, bb, ph = p
    tm = ts + dfw
    te = tm + dbw
    ta = te + dco + DRO_DUR
    return dict(a1=a1, b1=b1, ts=ts, tm=tm, te=te, ta=ta, af=af, bf=bf, ab=ab, bb=bb, ph=ph)

def fwd_state(p, record=False):
    q = unpack(p)
    x = m.coast(T_DEP, X_DEP, T_DEP + PRE_START * DAY)
    x = m.coast(T_DEP + PRE_START * DAY, x, T_DEP + (PRE_START + PRE_DUR) * DAY, m.thrust(unit(q["a1"], q["b1"]), "VNB"))
    x = m.coast(T_DEP + (PRE_START + PRE_DUR) * DAY, x, T_DEP + q["ts"] * DAY)
    x = m.coast(T_DEP + q["ts"] * DAY, x, T_DEP + q["tm"] * DAY, m.thrust(unit(q["af"], q["bf"]), "VNB"))
    return x

def bwd_state(p):
    q = unpack(p)
    ta = T_DEP + q["ta"] * DAY
    x = dro_state(m, ta, q["ph"])
    x = m.coast(ta, x, ta - DRO_DUR * DAY, m.thrust((-1, 0, 0), "VNB", "Luna"))
    x = m.coast(ta - DRO_DUR * DAY, x, T_DEP + q["te"] * DAY)
    x = m.coast(T_DEP + q["te"] * DAY, x, T_DEP + q["tm"] * DAY, m.thrust(unit(q["ab"], q["bb"]), "VNB"))
    return x

def resid(p):
    try:
        d = fwd_state(p) - bwd_state(p)
    except (PropagationError, ValueError):
        return np.full(6, 1e3)
    return np.concatenate([d[:3] / R_SCALE, d[3:] / V_SCALE])

LB = np.array([-0.3, -0.3, 8.0, 3.0, 3.0, 2.0, -2*np.pi, -1.4, -2*np.pi, -1.4, -1.0])
UB = np.array([0.3, 0.3, 60.0, 60.0, 60.0, 90.0, 2*np.pi, 1.4, 2*np.pi, 1.4, 2.0])

if __name__ == "__main__":
    rng = np.random.default_rng(int(sys.argv[1]) if len(sys.argv) > 1 else 0)
    nstart = int(sys.argv[2]) if len(sys.argv) > 2 else 150
    tic = time.time()
    cands = []
    for k in range(nstart):
        ts = rng.uniform(15, 40); dfw = rng.uniform(10, 25); dbw = rng.uniform(10, 25)
        dco = rng.uniform(10, 50)
        af = rng.choice([np.pi, 0.0, np.pi / 2, -np.pi / 2]) + rng.normal(0, 0.3)
        ab = rng.choice([np.pi, 0.0, np.pi / 2, -np.pi / 2]) + rng.normal(0, 0.3)
        p = np.array([0, 0, ts, dfw, dbw, dco, af, rng.normal(0, 0.3), ab, rng.normal(0, 0.3), rng.uniform(0, 1)])
        r = resid(p)
        cands.append((float(np.linalg.norm(r)), p))
    cands.sort(key=lambda c: c[0])
    print("multistart", time.time() - tic, [round(c[0], 1) for c in cands[:8]], flush=True)
    best = None
    for c0, p0 in cands[:6]:
        sol = least_squares(resid, p0, bounds=(LB, UB), x_scale=np.array([0.01, 0.01, 1, 1, 1, 1, 0.1, 0.1, 0.1, 0.1, 0.02]),
                            diff_step=1e-7, max_nfev=400, xtol=1e-12, ftol=1e-12, gtol=1e-12)
        r = resid(sol.x)
        dr, dv = np.linalg.norm(r[:3]) * R_SCALE, np.linalg.norm(r[3:]) * V_SCALE * 1e3
        print("start %.1f -> dr %.2f km dv %.4f m/s nfev %d t %.0f" % (c0, dr, dv, sol.nfev, time.time() - tic),
              dict(zip(NAMES, np.round(sol.x, 5))), flush=True)
        if best is None or np.linalg.norm(r) < best[0]:
            best = (float(np.linalg.norm(r)), sol.x.tolist(), dr, dv)
            json.dump(dict(p=best[1], names=NAMES, dr_km=dr, dv_mps=dv, **{k: float(v) for k, v in unpack(sol.x).items()}),
                      open("design_%s.json" % (sys.argv[1] if len(sys.argv) > 1 else "0"), "w"), indent=1)
