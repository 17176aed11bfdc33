"""Scan: forward leg (deployment, pre-flyby burn, flyby, coast) vs backward legs from the DRO
(7-day braking burn, backward coast) over arrival epochs and DRO phases; rank by the distance
in (position, velocity) the long burn has to close."""
from __future__ import annotations
import sys, time
import numpy as np
from model import Model, utc, greg, DAY, unit
from dro import dro_state
from missionseq.propagation import PropagationError

m = Model()
T_DEP = utc("16 Nov 2022 12:30:00.000")
X_DEP = np.array([-57700, 7165, -24548, -3.029, -0.729, -0.904])

def forward(d1=2.3, a1=0.0, b1=0.0, t1_start=1.0, t_end=140.0):
    x1 = m.coast(T_DEP, X_DEP, T_DEP + t1_start * DAY)
    x2 = m.coast(T_DEP + t1_start * DAY, x1, T_DEP + (t1_start + d1) * DAY, m.thrust(unit(a1, b1), "VNB"))
    t, s = m.samples(T_DEP + (t1_start + d1) * DAY, x2, T_DEP + t_end * DAY)
    return t, s

def backward(ta, phase, dro_days=7.0, t_back=T_DEP + 20 * DAY):
    x = dro_state(m, ta, phase)
    xb = m.coast(ta, x, ta - dro_days * DAY, m.thrust((-1, 0, 0), "VNB", "Luna"))
    t, s, res, _ = m.run(ta - dro_days * DAY, xb, t_back, record=True)
    return np.asarray(res.samples_t), np.asarray(res.samples_states)[:, 0, :]

if __name__ == "__main__":
    tic = time.time()
    tf, sf = forward()
    rf = np.linalg.norm(sf[:, :3], axis=1)
    print("forward max r", rf.max(), greg(tf[rf.argmax()]), time.time() - tic)
    best = []
    for dd in np.arange(90, 160, 4.0):
        ta = T_DEP + dd * DAY
        for ph in np.arange(0, 1, 0.125):
            try:
                tb, sb = backward(ta, ph)
            except PropagationError as e:
                continue
            tb, sb = tb[::-1], sb[::-1]
            tt = np.linspace(max(tb[0], tf[0]) + DAY, min(tb[-1], tf[-1]) - 10*DAY, 200)
            if len(tt) == 0 or tt[0] >= tt[-1]:
                continue
            pf = np.array([np.interp(tt, tf, sf[:, k]) for k in range(6)]).T
            pb = np.array([np.interp(tt, tb, sb[:, k]) for k in range(6)]).T
            dr = np.linalg.norm(pf[:, :3] - pb[:, :3], axis=1)
            dv = np.linalg.norm(pf[:, 3:] - pb[:, 3:], axis=1)
            met = np.maximum(dr / 1.6e5, dv / 0.2)
            i = met.argmin()
            rbmax = np.linalg.norm(sb[:, :3], axis=1).max()
            best.append((met[i], dd, ph, (tt[i] - T_DEP) / DAY, dr[i], dv[i] * 1e3, rbmax))
    best.sort()
    for b in best[:15]:
        print("met %.2f arr day %.0f phase %.3f match day %.1f dr %.0f km dv %.0f m/s  back rmax %.0f" % b)
    print("time", time.time() - tic)
