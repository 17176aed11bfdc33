"""How much neglecting the light time changes an OD formal covariance (docs/estimation.md).

For every measurement the spacecraft state (and its STM) is taken at the downlink transmit epoch
t - |ρ|/c instead of the reception epoch t, the design matrix is rebuilt and the relative change of
each formal σ reported, for the GTO of missions/examples/od_covariance.mission (two-way range and
range-rate, 12 h) and a two-body orbit at lunar distance (one day).

Usage::

    python tools/od_light_time_effect.py
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from missionseq.od import (Strand, TrackingGeometry, design, formal_covariance,  # noqa: E402
                           information_matrix, measure, sample_times, schedule, station_from_location,
                           stm_trajectory)
from missionseq.propagation import ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec  # noqa: E402

C = 299792.458
prop = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89", accuracy=1e-13), ForceModelSpec("Earth")))
sites = {"GDS": (35.4267, 243.11, 1.0), "MAD": (40.4314, 355.7519, 0.83), "CAN": (-35.4014, 148.9817, 0.69)}


def run(x0, t0, span, kinds, sig):
    st = [Strand(station_from_location(n, "Spherical", "Ellipsoid", s, 6378.1363, 0.0033527, 10.0), kinds, sig)
          for n, s in sites.items()]
    times = sample_times(t0 - span, t0, 60.0)
    states, stm = stm_trajectory(prop, t0, x0, times)
    g = TrackingGeometry.build(st, times)
    obs = schedule(g, states)
    _, H = design(g, obs, states, stm)
    P = formal_covariance(information_matrix(H, obs.sigma))
    # light time: the spacecraft at t - tau (downlink), tau from each row's range; states/STMs there
    H2 = np.empty_like(H)
    for i, s in enumerate(g.strands):
        for j, k in enumerate(s.kinds):
            rows = np.flatnonzero((obs.strand == i) & (obs.kind == j))
            gi = obs.grid[rows]
            rng = np.linalg.norm(states[gi, :3] - g.station_rv[i][gi, :3], axis=1)
            tb = times[gi] - rng / C
            sb, phib = stm_trajectory(prop, t0, x0, tb)
            _, Hk = measure(k, sb, g.station_rv[i][gi], g.station_enu[i][gi])
            H2[rows] = np.einsum("ki,kij->kj", Hk, phib)
    P2 = formal_covariance(information_matrix(H2, obs.sigma))
    r = np.sqrt(np.diag(P2)) / np.sqrt(np.diag(P)) - 1
    tau = np.linalg.norm(states[obs.grid, :3], axis=1).max() / C
    print(f"{len(obs)} measurements, max light time {tau:.3f} s; relative change of each sigma: {np.abs(r).max():.2e}")


# the GTO of od_covariance.mission: perigee state, then 12 h later (the end of its arc)
a, e, inc, raan = 24582.0, 0.715238, math.radians(28.5), math.radians(45.0)
rp, vp = a * (1 - e), math.sqrt(398600.4415 * (1 + e) / (a * (1 - e)))
xs = np.array([rp * math.cos(raan), rp * math.sin(raan), 0, -vp * math.sin(raan) * math.cos(inc), vp * math.cos(raan) * math.cos(inc), vp * math.sin(inc)])
t0 = 789004869.184 - 12 * 3600.0 + 43200.0  # 01 Jan 2025 12:00 UTC (TDB s past J2000, to 1 ms)
x0 = stm_trajectory(prop, t0 - 43200.0, xs, [t0])[0][0]
print("GTO, two-way range + range-rate:"); run(x0, t0, 43200.0, ("Range", "RangeRate"), (0.01, 1e-6))
# a lunar-distance two-body orbit (a = 380,000 km, e = 0.5), one day of tracking
xl = np.array([300000.0, 100000.0, 50000.0, -0.3, 0.6, 0.2])
print("lunar distance, two-way range + range-rate:"); run(xl, 7.3e8, 86400.0, ("Range", "RangeRate"), (0.01, 1e-6))
