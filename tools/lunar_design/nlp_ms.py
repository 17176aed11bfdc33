"""Direct multiple shooting on IPOPT for the lunar CubeSat connection: finds a transfer of the
right class (flyby -> Sun-Earth L1 excursion -> DRO) by letting the long-burn thrust be a free
vector on short arcs (|u| <= 1 mN), first minimum energy, then (approximately) minimum fuel.
The result feeds ms2.py (full thrust, constant-direction segments: the script's parametrisation).

Unknowns: pre-flyby burn (PreDur d, PreAz, PreEl rad, VNB-Earth), ArrShift (d along the DRO
from the reference state), node states X_0..X_n at fixed epochs g_0..g_n (days from deployment;
X_0 after the flyby, X_n on the return), and a thrust vector u_i (units of 1 mN, MJ2000Eq axes)
on each arc inside the burn window. Constraints: continuity of every arc, the pre-flyby leg
meeting X_0, the backward leg from the DRO (7-day braking burn) meeting X_n, |u_i|^2 <= 1.

Usage: python nlp_ms.py CAND_JSON INDEX OUT.json [iters]   (CAND from scan_gramian)
       python nlp_ms.py --restart IN.json OUT.json [iters] [fuel]
Environment: W0, W1 (burn window, days; first run), UMAX (thrust bound, mN), WT=A,B,W (thrust
outside days A-B weighted W), PREW (weight of the pre-flyby duration in the energy objective).
"""
from __future__ import annotations
import json, sys, time
import numpy as np
import cyipopt
from model import Model, DAY
from planner import T_DEP, DRO_DUR, pre_leg, back_leg
from dro import dro_state
from missionseq.propagation import PropagationError
from missionseq.dynamics.thrust import ThrustSpec

LS, VS = 1.0e4, 1.0e-2      #: state scaling (km, km/s)
SC = np.array([LS] * 3 + [VS] * 3)
TN = 1.0e-3                 #: 1 mN


class NLP:
    def __init__(self, d, m: Model):
        self.d, self.m = d, m
        self.g = np.array(d["grid"], float)      # node epochs (days)
        self.n = len(self.g) - 1                  # arcs
        self.burn = [i for i in range(self.n) if d["w0"] - 1e-9 <= self.g[i] and self.g[i + 1] <= d["w1"] + 1e-9]
        self.nb = len(self.burn)
        self.nv = 4 + 6 * (self.n + 1) + 3 * self.nb
        self.nc = 6 * (self.n + 2) + self.nb
        self.fuel = d.get("fuel", False)
        self.eps = d.get("eps", 0.05)
        self._key = None

    def t(self, day):
        return T_DEP + day * DAY

    def unpack(self, v):
        p = v[:4]
        X = v[4:4 + 6 * (self.n + 1)].reshape(-1, 6) * SC
        U = v[4 + 6 * (self.n + 1):].reshape(-1, 3)
        return p, X, U

    def th(self, u):
        a = float(np.linalg.norm(u))
        if a < 1e-14:
            return None
        return [ThrustSpec(tuple(float(c) for c in u / a), axes="MJ2000Eq", thrust_n=a * TN, isp_s=1500.0,
                           decrement_mass=False)]

    def prop(self, t0, xs, t1, ths, stm=False):
        r = self.m.prop.start(t0, np.atleast_2d(xs), np.full(len(np.atleast_2d(xs)), 14.0), thrust=ths, stm=stm)
        r.advance(t1)
        return r.states.copy(), (r.stm.copy() if stm else None)

    def pre(self, p):
        return pre_leg(self.m, p[0], p[1], p[2], self.t(self.g[0]))

    def back(self, p):
        return back_leg(self.m, self.d["t_ref"], self.d["x_ref"], p[3], self.t(self.g[-1]))

    def evaluate(self, v):
        key = v.tobytes()
        if key == self._key:
            return
        self._key = key
        p, X, U = self.unpack(v)
        c = np.zeros(self.nc)
        J = np.zeros((self.nc, self.nv))
        try:
            # pre-flyby leg -> X0
            x0 = self.pre(p)
            c[0:6] = (x0 - X[0]) / SC
            for j, h in enumerate((1e-6, 1e-7, 1e-7)):
                q = p.copy(); q[j] += h
                J[0:6, j] = (self.pre(q) - x0) / SC / h
            J[0:6, 4:10] = -np.eye(6)
            bi = {a: k for k, a in enumerate(self.burn)}
            for i in range(self.n):
                r = slice(6 + 6 * i, 12 + 6 * i)
                t0, t1 = self.t(self.g[i]), self.t(self.g[i + 1])
                if i in bi:
                    u = U[bi[i]]
                    ths = [self.th(u)]
                    hs = 1e-5
                    xs = [X[i]] * 4
                    ths += [self.th(u + hs * e) for e in np.eye(3)]
                    st1, phi = self.prop(t0, np.array(xs[:1]), t1, ths[:1], stm=True)
                    sp, _ = self.prop(t0, np.array(xs[1:]), t1, ths[1:])
                    xe = st1[0]
                    cu = 4 + 6 * (self.n + 1) + 3 * bi[i]
                    J[r, cu:cu + 3] = ((sp - xe) / SC / hs).T
                else:
                    st1, phi = self.prop(t0, X[i][None], t1, None, stm=True)
                    xe = st1[0]
                c[r] = (xe - X[i + 1]) / SC
                J[r, 4 + 6 * i:10 + 6 * i] = (phi[0] * SC[None, :]) / SC[:, None]
                J[r, 10 + 6 * i:16 + 6 * i] = -np.eye(6)
            r = slice(6 * (self.n + 1), 6 * (self.n + 2))
            xb = self.back(p)
            c[r] = (xb - X[-1]) / SC
            q = p.copy(); q[3] += 1e-5
            J[r, 3] = (self.back(q) - xb) / SC / 1e-5
            J[r, 4 + 6 * self.n:10 + 6 * self.n] = -np.eye(6)
            for k in range(self.nb):
                c[6 * (self.n + 2) + k] = U[k] @ U[k]
                cu = 4 + 6 * (self.n + 1) + 3 * k
                J[6 * (self.n + 2) + k, cu:cu + 3] = 2 * U[k]
        except (PropagationError, ValueError):
            c[:] = np.nan
        self.c, self.J = c, J

    # ---- cyipopt callbacks
    def dts(self):
        return np.array([self.g[i + 1] - self.g[i] for i in self.burn])

    def wts(self):
        if "wt_in" not in self.d:
            return self.dts()
        a, b, w = self.d["wt_in"]
        mid = np.array([0.5 * (self.g[i] + self.g[i + 1]) for i in self.burn])
        return self.dts() * np.where((mid > a) & (mid < b), 1.0, w)

    def objective(self, v):
        U = self.unpack(v)[2]
        s = (U ** 2).sum(axis=1)
        return float(np.sum(self.wts() * (np.sqrt(s + self.eps ** 2) if self.fuel else s))) + (v[0] if self.fuel else self.d.get("pre_weight", 0.0) * v[0])

    def gradient(self, v):
        U = self.unpack(v)[2]
        gr = np.zeros(self.nv)
        s = (U ** 2).sum(axis=1)
        w = self.wts()[:, None] * (U / np.sqrt(s + self.eps ** 2)[:, None] if self.fuel else 2 * U)
        gr[4 + 6 * (self.n + 1):] = w.ravel()
        gr[0] = 1.0 if self.fuel else self.d.get("pre_weight", 0.0)
        return gr

    def constraints(self, v):
        self.evaluate(v)
        return self.c

    def jacobian(self, v):
        self.evaluate(v)
        return self.J.ravel()

    def bounds(self):
        lb = np.full(self.nv, -1e20); ub = np.full(self.nv, 1e20)
        # the DRO insertion burn starts after the last node: arrival - 7 d >= g_n
        a_min = self.g[-1] + DRO_DUR - (self.d["t_ref"] - T_DEP) / DAY
        lb[:4] = [1.0, -np.pi, -1.4, a_min]; ub[:4] = [4.0, np.pi, 1.4, 60.0]
        lb[4 + 6 * (self.n + 1):] = -1.0; ub[4 + 6 * (self.n + 1):] = 1.0
        cl = np.zeros(self.nc); cu = np.zeros(self.nc)
        cl[6 * (self.n + 2):] = 0.0; cu[6 * (self.n + 2):] = self.d.get("umax", 1.0) ** 2
        return lb, ub, cl, cu

    def solve(self, v0, iters=200, log=None):
        lb, ub, cl, cu = self.bounds()
        pr = cyipopt.Problem(n=self.nv, m=self.nc, problem_obj=self, lb=lb, ub=ub, cl=cl, cu=cu)
        pr.add_option("hessian_approximation", "limited-memory")
        pr.add_option("max_iter", iters)
        pr.add_option("tol", 1e-8)
        pr.add_option("constr_viol_tol", 1e-8)
        pr.add_option("print_level", 0)
        pr.add_option("file_print_level", 5)
        pr.add_option("nlp_scaling_method", "none")
        if log:
            pr.add_option("output_file", log)
        x, info = pr.solve(np.clip(v0, lb, ub))
        return x, info

    def gaps(self, v):
        self.evaluate(v)
        c = self.c[:6 * (self.n + 2)].reshape(-1, 6) * SC
        return np.linalg.norm(c[:, :3], axis=1), np.linalg.norm(c[:, 3:], axis=1) * 1e3


def initial(cand, m: Model, arc_burn=2.0, arc_coast=4.0, w0=None, w1=None, umax=1.0):
    az, el, ts, te = cand["az"], cand["el"], cand["ts"], cand["te"]
    tm = 0.5 * (ts + te)
    ts = ts if w0 is None else w0
    te = te if w1 is None else w1
    dd, ph = cand["arr"]
    ta = T_DEP + dd * DAY
    t_ref = ta - 5 * DAY
    x_ref = m.coast(ta, dro_state(m, ta, ph), t_ref)
    g0, gR = 9.0, dd - DRO_DUR - 3.0
    grid = list(np.arange(g0, ts, arc_coast)) + list(np.arange(ts, te, arc_burn)) + list(np.arange(te, gR, arc_coast)) + [gR]
    grid = sorted(set(round(x, 6) for x in grid))
    if grid[-1] - grid[-2] < 1.0:
        grid.pop(-2)
    d = dict(grid=grid, w0=ts, w1=te, t_ref=float(t_ref), x_ref=x_ref.tolist(), cand=cand, umax=umax)
    P = NLP(d, m)
    p = np.array([2.3, az, el, 5.0])
    x = P.pre(p)
    xb_end = P.back(p)
    X = [x]
    for i in range(P.n):
        if P.g[i + 1] <= tm:
            x = m.coast(P.t(P.g[i]), x, P.t(P.g[i + 1]))
            X.append(x)
        else:
            break
    Xb = [xb_end]
    for i in range(P.n, len(X) - 1, -1):
        Xb.append(m.coast(P.t(P.g[i]), Xb[-1], P.t(P.g[i - 1])))
    Xb = Xb[::-1][1:]
    X = X + Xb
    assert len(X) == P.n + 1, (len(X), P.n)
    v = np.concatenate([p, (np.array(X) / SC).ravel(), np.zeros(3 * P.nb)])
    return d, v


if __name__ == "__main__":
    m = Model()
    if sys.argv[1] == "--restart":
        d = json.load(open(sys.argv[2])); out = sys.argv[3]
        iters = int(sys.argv[4]) if len(sys.argv) > 4 else 200
        if len(sys.argv) > 5:
            d["fuel"] = sys.argv[5] == "fuel"
        v0 = np.array(d["v"])
        import os
        if "UMAX" in os.environ:
            d["umax"] = float(os.environ["UMAX"])
        if "PREW" in os.environ:
            d["pre_weight"] = float(os.environ["PREW"])
        if "WT" in os.environ:
            d["wt_in"] = [float(c) for c in os.environ["WT"].split(",")]
    else:
        cands = json.load(open(sys.argv[1]))
        import os
        env = lambda k: float(os.environ[k]) if k in os.environ else None  # noqa: E731
        d, v0 = initial(cands[int(sys.argv[2])], m, w0=env("W0"), w1=env("W1"), umax=env("UMAX") or 1.0)
        if "PREW" in os.environ:
            d["pre_weight"] = float(os.environ["PREW"])
        out = sys.argv[3]
        iters = int(sys.argv[4]) if len(sys.argv) > 4 else 200
    P = NLP(d, m)
    dr, dv = P.gaps(v0)
    print("arcs", P.n, "burn arcs", P.nb, "start max gap %.0f km %.2f m/s" % (dr.max(), dv.max()), flush=True)
    tic = time.time()
    v, info = P.solve(v0, iters, log=out + ".ipopt.log")
    dr, dv = P.gaps(v)
    U = P.unpack(v)[2]
    print(info["status"], info["status_msg"][:80], "%.0f s" % (time.time() - tic))
    print("max gap %.4f km %.6f m/s" % (dr.max(), dv.max()), "p", np.round(v[:4], 4).tolist())
    mag = np.linalg.norm(U, axis=1)
    print("|u| per burn arc", np.round(mag, 2).tolist())
    print("long-burn dV m/s (sum |u| T dt/m): %.1f" % (np.sum(mag * P.dts()) * TN * DAY / 14.0))
    d["v"] = v.tolist()
    json.dump(d, open(out, "w"))


def rewindow(d, v, w0, w1, m):
    """The same nodes and pre-flyby/arrival values with a new burn window (thrust kept on arcs
    inside both windows, dropped elsewhere)."""
    P = NLP(d, m)
    p, X, U = P.unpack(np.asarray(v))
    e = dict(d, w0=w0, w1=w1)
    Q = NLP(e, m)
    old = {a: k for k, a in enumerate(P.burn)}
    Un = np.array([U[old[a]] if a in old else np.zeros(3) for a in Q.burn]).reshape(-1, 3)
    e["v"] = np.concatenate([p, (X / SC).ravel(), Un.ravel()]).tolist()
    return e
