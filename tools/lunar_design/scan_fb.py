"""Random search for the connection topology: forward legs (pre-flyby direction, one long burn:
start, duration, VNB-Earth direction) are compared, on a common time grid after the long burn,
with a cache of backward legs from the DRO (arrival day x phase, 7-day braking burn backward).
Metric: min over epochs of hypot(|dr| / 5e4 km, |dv| / 0.05 km/s). Writes scan_fb.json."""
from __future__ import annotations
import json, sys, time
import numpy as np
from model import Model, DAY, unit
from scan_legs import backward, m, T_DEP, X_DEP
from missionseq.propagation import PropagationError

GRID = np.arange(15.0, 175.0, 0.25)

def on_grid(t, s):
    d = (t - T_DEP) / DAY
    o = np.argsort(d)
    d, s = d[o], s[o]
    out = np.array([np.interp(GRID, d, s[:, k], left=np.nan, right=np.nan) for k in range(6)]).T
    return out

if __name__ == "__main__":
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 600
    tic = time.time()
    keys, B = [], []
    for dd in np.arange(80, 171, 3.0):
        for ph in np.arange(0, 1, 1 / 12):
            try:
                tb, sb = backward(T_DEP + dd * DAY, ph, t_back=T_DEP + 15 * DAY)
            except PropagationError:
                continue
            g = on_grid(tb, sb)
            g[GRID > dd - 7.0] = np.nan
            keys.append((float(dd), float(ph))); B.append(g)
    B = np.array(B)  # (nleg, ngrid, 6)
    print("backward legs", len(keys), time.time() - tic, flush=True)
    rng = np.random.default_rng(seed)
    res = []
    for i in range(n):
        a1, b1 = rng.uniform(-0.8, 0.8), rng.uniform(-0.8, 0.35)
        ts, dur = rng.uniform(10, 60), rng.uniform(15, 50)
        az, el = rng.uniform(0, 2 * np.pi), rng.uniform(-0.6, 0.6)
        try:
            x = m.coast(T_DEP, X_DEP, T_DEP + DAY)
            x = m.coast(T_DEP + DAY, x, T_DEP + 3.3 * DAY, m.thrust(unit(a1, b1), "VNB"))
            x = m.coast(T_DEP + 3.3 * DAY, x, T_DEP + ts * DAY)
            x = m.coast(T_DEP + ts * DAY, x, T_DEP + (ts + dur) * DAY, m.thrust(unit(az, el), "VNB"))
            _, _, r, _ = m.run(T_DEP + (ts + dur) * DAY, x, T_DEP + 172 * DAY, record=True)
        except PropagationError:
            continue
        g = on_grid(np.asarray(r.samples_t), np.asarray(r.samples_states)[:, 0, :])
        dr = np.linalg.norm(B[:, :, :3] - g[None, :, :3], axis=2)
        dv = np.linalg.norm(B[:, :, 3:] - g[None, :, 3:], axis=2)
        met = np.hypot(dr / 5e4, dv / 0.05)
        met[np.isnan(met)] = np.inf
        # keep the match away from the Moon (> 150,000 km) as the study advises
        j, k = np.unravel_index(np.argmin(met), met.shape)
        res.append(dict(met=float(met[j, k]), pre=[a1, b1], ts=ts, dur=dur, az=az, el=el, arr=keys[j],
                        match_day=float(GRID[k]), dr=float(dr[j, k]), dv=float(dv[j, k] * 1e3)))
        if i % 50 == 0:
            res.sort(key=lambda r: r["met"])
            print(i, time.time() - tic, res[0], flush=True)
            json.dump(res[:40], open(f"scan_fb_{seed}.json", "w"), indent=1)
    res.sort(key=lambda r: r["met"])
    json.dump(res[:40], open(f"scan_fb_{seed}.json", "w"), indent=1)
    for r in res[:10]:
        print(r)
