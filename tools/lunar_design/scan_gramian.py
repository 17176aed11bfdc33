"""Topology scan with a controllability metric: which (pre-flyby direction, DRO arrival epoch and
phase, long-burn window) can a 1 mN burn bridge?

Forward legs: deployment -> 2.3-day pre-flyby burn (VNB-Earth azimuth/elevation grid) -> flyby ->
ballistic coast, sampled daily with the state transition matrix Phi(t, t_n1) from 3 days after
the flyby. Backward legs: DRO state (arrival day x phase) -> 7-day braking burn integrated
backward -> backward coast, sampled on the same days. For a burn window [ts, te] the minimum-L2
control that moves the ballistic forward state at te onto the backward leg is
u(t) = B^T Phi(te, t)^T W^-1 dx, W = int_ts^te Phi(te, t) B B^T Phi(te, t)^T dt (linearised about the
forward coast); its RMS over the window divided by the 1 mN acceleration is the metric rho
(rho < 1: the burn can plausibly bridge the gap). Writes results/scan_gramian.json.
Usage: python scan_gramian.py [AZ0,AZ1,dAZ EL0,EL1,dEL (deg) OUT.json]
"""
from __future__ import annotations
import json, time
import numpy as np
from model import Model, DAY, unit, MASS_KG, THRUST_N
from dro import dro_state
from missionseq.propagation import PropagationError
from planner import T_DEP, X_DEP

L, TU = 1.0e5, DAY                     # scaling: 1e5 km, 1 day
S = np.diag([1 / L] * 3 + [TU / L] * 3)
SI = np.linalg.inv(S)
AMAX = THRUST_N / MASS_KG / 1e3 * TU**2 / L   # 1 mN on 14 kg, scaled
DAYS = np.arange(8.0, 141.0, 1.0)


def forward_leg(m, az, el, dur=2.3):
    x = m.coast(T_DEP, X_DEP, T_DEP + DAY)
    x = m.coast(T_DEP + DAY, x, T_DEP + (1 + dur) * DAY, m.thrust(unit(az, el), "VNB"))
    x = m.coast(T_DEP + (1 + dur) * DAY, x, T_DEP + DAYS[0] * DAY)
    r = m.prop.start(T_DEP + DAYS[0] * DAY, x, np.array([MASS_KG]), stm=True)
    X, P = [x.copy()], [np.eye(6)]
    for d in DAYS[1:]:
        r.advance(T_DEP + d * DAY)
        X.append(r.states[0].copy()); P.append(S @ r.stm[0] @ SI)
    return np.array(X), np.array(P)


def backward_leg(m, dd, ph):
    ta = T_DEP + dd * DAY
    x = dro_state(m, ta, ph)
    xb = m.coast(ta, x, ta - 7 * DAY, m.thrust((-1, 0, 0), "VNB", "Luna"))
    out = np.full((len(DAYS), 6), np.nan)
    r = m.prop.start(ta - 7 * DAY, xb, np.array([MASS_KG]))
    for k in range(len(DAYS) - 1, -1, -1):
        if DAYS[k] <= dd - 7 - 3:
            r.advance(T_DEP + DAYS[k] * DAY)
            out[k] = r.states[0]
    return out


def main():
    import sys
    AZ = [float(v) for v in sys.argv[1].split(",")] if len(sys.argv) > 1 else [-30, 30, 10]
    EL = [float(v) for v in sys.argv[2].split(",")] if len(sys.argv) > 2 else [-30, 30, 10]
    outname = sys.argv[3] if len(sys.argv) > 3 else "results/scan_gramian.json"
    m = Model()
    tic = time.time()
    back, keys = [], []
    for dd in np.arange(95.0, 181.0, 2.5):
        for ph in np.arange(0, 1, 1 / 12):
            try:
                back.append(backward_leg(m, dd, ph)); keys.append((float(dd), float(ph)))
            except PropagationError:
                pass
    back = np.array(back)
    print("backward legs", len(keys), "%.0f s" % (time.time() - tic), flush=True)
    Bm = np.zeros((6, 3)); Bm[3:] = np.eye(3)
    res = []
    for az in np.radians(np.arange(AZ[0], AZ[1] + 1e-9, AZ[2])):
        for el in np.radians(np.arange(EL[0], EL[1] + 1e-9, EL[2])):
            try:
                X, P = forward_leg(m, az, el)
            except PropagationError:
                continue
            rmax = np.linalg.norm(X[:, :3], axis=1)
            Pinv = np.linalg.inv(P)
            integ = Pinv @ Bm @ Bm.T @ np.transpose(Pinv, (0, 2, 1))
            G = np.concatenate([np.zeros((1, 6, 6)), np.cumsum(0.5 * (integ[1:] + integ[:-1]), axis=0)])
            for i in range(12, len(DAYS), 3):          # ts from day 20
                for j in range(i + 20, min(i + 61, len(DAYS)), 3):
                    W = P[j] @ (G[j] - G[i]) @ P[j].T
                    dx = (back[:, j] - X[j][None]) @ S.T      # (nb, 6) scaled
                    ok = np.isfinite(dx).all(axis=1)
                    if not ok.any():
                        continue
                    try:
                        Wi = np.linalg.inv(W)
                    except np.linalg.LinAlgError:
                        continue
                    E = np.einsum("bi,ij,bj->b", np.where(ok[:, None], dx, 0), Wi, np.where(ok[:, None], dx, 0))
                    rho = np.sqrt(E / (DAYS[j] - DAYS[i])) / AMAX
                    rho[~ok] = np.inf
                    b = int(np.argmin(rho))
                    res.append(dict(rho=float(rho[b]), az=float(az), el=float(el), ts=float(DAYS[i]),
                                    te=float(DAYS[j]), arr=keys[b], rmax=float(rmax.max()),
                                    dr=float(np.linalg.norm(dx[b, :3]) * L),
                                    dv=float(np.linalg.norm(dx[b, 3:]) * L / TU * 1e3)))
            best = min((r for r in res if r["az"] == az and r["el"] == el), key=lambda r: r["rho"], default=None)
            if best and best["rho"] < 1.2: print("az %4.0f el %4.0f rmax %8.0f best" % (np.degrees(az), np.degrees(el), rmax.max()), best,
                  "%.0f s" % (time.time() - tic), flush=True)
    res.sort(key=lambda r: r["rho"])
    json.dump(res[:200], open(outname, "w"), indent=1)
    for r in res[:15]:
        print(r)


if __name__ == "__main__":
    main()
