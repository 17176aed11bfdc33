"""Scan the pre-flyby burn direction (VNB azimuth/elevation, 2.3 days from deployment + 1 day)
for outbound legs that, coasting, come back to the Moon: record the flyby altitude, the Earth
C3 after the flyby, the farthest distance and the closest later lunar approach (distance,
relative speed, day). Prints the best candidates for a ballistic-like return."""
from __future__ import annotations
import sys, time
import numpy as np
from model import Model, utc, greg, DAY, unit
from missionseq.propagation import PropagationError

m = Model()
T_DEP = utc("16 Nov 2022 12:30:00.000")
X_DEP = np.array([-57700, 7165, -24548, -3.029, -0.729, -0.904])

def leg(a1, b1, dur=2.3, t_end=170.0):
    x1 = m.coast(T_DEP, X_DEP, T_DEP + DAY)
    x2 = m.coast(T_DEP + DAY, x1, T_DEP + (1 + dur) * DAY, m.thrust(unit(a1, b1), "VNB"))
    t, s, res, _ = m.run(T_DEP + (1 + dur) * DAY, x2, T_DEP + t_end * DAY, record=True)
    t = np.asarray(res.samples_t); s = np.asarray(res.samples_states)[:, 0, :]
    mo = m.moon(t)
    d = np.linalg.norm(s[:, :3] - mo[:, :3], axis=1)
    return t, s, mo, d

if __name__ == "__main__":
    tic = time.time()
    rows = []
    for a1 in np.radians(np.arange(-40, 41, 8)):
        for b1 in np.radians(np.arange(-40, 41, 8)):
            try:
                t, s, mo, d = leg(a1, b1)
            except PropagationError:
                rows.append((a1, b1, np.nan)); continue
            k = np.argmax((t - T_DEP) / DAY > 3.3)
            i_f = k + int(np.argmin(d[k:k + 400]))
            after = (t - t[i_f]) / DAY > 15
            r = np.linalg.norm(s[:, :3], axis=1)
            if after.any():
                j = np.flatnonzero(after)[np.argmin(d[after])]
                vrel = np.linalg.norm(s[j, 3:] - mo[j, 3:])
            else:
                j, vrel = i_f, np.nan
            rows.append((np.degrees(a1), np.degrees(b1), d[i_f] - 1738.2, (t[i_f]-T_DEP)/DAY, r.max(),
                         d[j], vrel, (t[j]-T_DEP)/DAY))
    rows = [r for r in rows if len(r) > 3]
    rows.sort(key=lambda r: r[5])
    for r in rows[:20]:
        print("az %5.0f el %5.0f flyby alt %9.0f day %.2f rmax %9.0f  return dmin %9.0f vrel %.3f day %.1f" % r)
    print("time", time.time() - tic)
