"""Plots of a transfer.mission run (the engine has no Sun-Earth rotating output yet, so the
EarthMJ2000Eq trajectory reports are rotated here).

Usage: python plot_transfer.py RUN_DIR OUT_DIR         (a transfer.mission run)
       python plot_transfer.py --dro RUN_DIR OUT_DIR   (a dro_backward.mission run: dro_90_days.png)

Reads RUN_DIR/forward_trajectory.txt and RUN_DIR/backward_trajectory.txt (ReportFile rows:
TDBModJulian, X, Y, Z, VX, VY, VZ in EarthMJ2000Eq) and writes
  transfer_sun_earth_rotating.png  (Earth-centred, x away from the Sun, z along the Earth's orbit normal)
  transfer_inertial.png            (EarthMJ2000Eq x-y)
  moon_distance.png                (distance to the Moon vs time)
"""
from __future__ import annotations
import sys
from pathlib import Path
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from model import Model

GMAT_MJD_J2000 = 21545.0


def read(path: Path) -> tuple[np.ndarray, np.ndarray]:
    rows = []
    for line in path.read_text().splitlines()[1:]:
        try:
            rows.append([float(v) for v in line.split()[:7]])
        except ValueError:
            continue
    a = np.array(rows)
    t = (a[:, 0] - GMAT_MJD_J2000) * 86400.0
    return t, a[:, 1:]


def sun_earth_rotating(m: Model, t: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Earth-centred Sun-Earth rotating coordinates (km) of positions r (k, 3)."""
    sun = m.sun(t)
    out = np.empty_like(r)
    for i in range(len(t)):
        xh = -sun[i, :3] / np.linalg.norm(sun[i, :3])
        h = np.cross(-sun[i, :3], -sun[i, 3:])
        zh = h / np.linalg.norm(h)
        yh = np.cross(zh, xh)
        out[i] = [r[i] @ xh, r[i] @ yh, r[i] @ zh]
    return out


def main(run_dir: str, out_dir: str) -> None:
    run, out = Path(run_dir), Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    m = Model()
    legs = {}
    for name in ("forward", "backward"):
        p = run / f"{name}_trajectory.txt"
        if p.exists():
            t, s = read(p)
            keep = (t > m.t_span[0]) & (t < m.t_span[1])
            legs[name] = (t[keep], s[keep])
    # the forward report continues past the match point (the verification run): split it there
    import json
    v = json.loads((run / "run.json").read_text())["variables"]
    t_match = (v["T0"] + v["TM"] - GMAT_MJD_J2000) * 86400.0
    t, s = legs["forward"]
    legs["forward"] = (t[t <= t_match + 1], s[t <= t_match + 1])
    legs["forward, continued past the match point"] = (t[t > t_match], s[t > t_match])
    fig, ax = plt.subplots(figsize=(7, 7))
    for name, (t, s) in legs.items():
        q = sun_earth_rotating(m, t, s[:, :3]) / 1e6
        ax.plot(q[:, 0], q[:, 1], lw=1 if "continued" not in name else 0.5,
                ls="-" if "continued" not in name else ":", label=f"{name}")
        ax.plot(q[-1, 0], q[-1, 1], "o", ms=4)
    tm = np.linspace(min(l[0][0] for l in legs.values()), max(l[0][-1] for l in legs.values()), 400)
    mq = sun_earth_rotating(m, tm, m.moon(tm)[:, :3]) / 1e6
    ax.plot(mq[:, 0], mq[:, 1], color="0.6", lw=0.6, label="Moon")
    ax.plot(0, 0, "bo", label="Earth")
    ax.plot(-1.5, 0, "k+", ms=10, label="SE-L1 (~1.5e6 km)")
    ax.annotate("to the Sun", xy=(-1.9, 0.05))
    ax.set_xlabel("x (10^6 km, away from the Sun)")
    ax.set_ylabel("y (10^6 km)")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    ax.set_title("Lunar CubeSat transfer, Sun-Earth rotating frame (Earth-centred)")
    fig.savefig(out / "transfer_sun_earth_rotating.png", dpi=120, bbox_inches="tight")
    fig, ax = plt.subplots(figsize=(7, 7))
    for name, (t, s) in legs.items():
        ax.plot(s[:, 0] / 1e6, s[:, 1] / 1e6, lw=1, ls="-" if "continued" not in name else ":", label=name)
    ax.set_aspect("equal"); ax.legend(); ax.set_xlabel("X (10^6 km)"); ax.set_ylabel("Y (10^6 km)")
    ax.set_title("EarthMJ2000Eq")
    fig.savefig(out / "transfer_inertial.png", dpi=120, bbox_inches="tight")
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, (t, s) in legs.items():
        d = np.linalg.norm(s[:, :3] - m.moon(t)[:, :3], axis=1)
        ax.semilogy((t - legs["forward"][0][0]) / 86400, d, lw=1, ls="-" if "continued" not in name else ":",
                    label=name)
    ax.set_xlabel("days from deployment"); ax.set_ylabel("distance to the Moon (km)"); ax.legend()
    fig.savefig(out / "moon_distance.png", dpi=120, bbox_inches="tight")


def plot_dro(run_dir: str, out_dir: str) -> None:
    """Distance to the Moon over the first 90 days of dro_backward.mission's DRO coast
    (RUN_DIR/dro_trajectory.txt), and the DRO in the Earth-Moon rotating frame."""
    m = Model()
    t, s = read(Path(run_dir) / "dro_trajectory.txt")
    first = np.flatnonzero(np.diff(t) < 0)
    n = first[0] + 1 if first.size else len(t)
    t, s = t[:n], s[:n]
    moon = m.moon(t)
    rel = s[:, :3] - moon[:, :3]
    d = np.linalg.norm(rel, axis=1)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    a1.plot((t - t[0]) / 86400, d / 1e3)
    a1.set_xlabel("days after the DRO reference epoch"); a1.set_ylabel("distance to the Moon (10^3 km)")
    a1.set_title(f"DRO, full model: {d.min():,.0f} - {d.max():,.0f} km over 90 days")
    q = np.empty((n, 2))
    for i in range(n):
        xh = moon[i, :3] / np.linalg.norm(moon[i, :3])
        zh = np.cross(moon[i, :3], moon[i, 3:]); zh /= np.linalg.norm(zh)
        yh = np.cross(zh, xh)
        q[i] = [rel[i] @ xh, rel[i] @ yh]
    a2.plot(q[:, 0] / 1e3, q[:, 1] / 1e3, lw=0.7)
    a2.plot(0, 0, "ko", ms=3); a2.set_aspect("equal")
    a2.set_xlabel("x (10^3 km, Earth-Moon direction)"); a2.set_ylabel("y (10^3 km)")
    a2.set_title("Moon-centred Earth-Moon rotating frame")
    fig.savefig(Path(out_dir) / "dro_90_days.png", dpi=120, bbox_inches="tight")


if __name__ == "__main__":
    if sys.argv[1] == "--dro":
        plot_dro(sys.argv[2], sys.argv[3])
    else:
        main(sys.argv[1], sys.argv[2])
