"""Analytic derivatives of ``Target``/``Optimize`` bodies from the state transition matrix.

A solver body whose varied quantities reach its goals only through one spacecraft's state is
differentiated in ONE pass (forward-mode, "tangent" pass): every command carries the tangent
``d(quantity)/dx`` (``x`` the Vary values, user units) of what it changes:

* the tracked spacecraft's internal (Earth-centred ICRF) state ``S = d rv / dx`` (6, n), mass
  ``mt = d m / dx`` (n,) and epoch ``tau = d t / dx`` (n,) (non-zero after a propagation that stops
  on an event);
* Variables, ImpulsiveBurn elements and the spacecraft's thruster parameters
  (``Sat.Thruster.ThrustScaleFactor``, ``.ThrustDirection1..3``) ``d value / dx`` (n,).

Rules per command (:class:`Tangent`):

* ``Vary``: its target's tangent becomes the unit vector ``e_i`` (a Cartesian element of the
  spacecraft in ``EarthMJ2000Eq`` replaces that row of ``S``);
* ``Assign`` (Variable or burn element): the gradient of the right-hand side times the tangents
  of its inputs;
* ``Maneuver``: ``S += [0; D_rv S + D_t tau + R C]``, with ``R`` the burn axes (columns: unit
  components mapped to ICRF), ``C`` the element tangents, and ``D_rv``/``D_t`` the dependence of
  VNB/LVLH axes on the state and of a coordinate system's axes on the epoch; with DecrementMass
  ``m+ = m e^(-|E|/c)``: ``mt+ = e^(-|E|/c) mt - (m+/c) (E/|E|) C``;
* ``Propagate`` of the spacecraft, on the 7-vector ``y = [r v m]``: the propagation's 7x7
  transition ``Phi7 = [[Phi, s_m0], [0, 1]]`` (STM and initial-mass sensitivity, several segments
  chained) and the sensitivities ``S_p`` to the parameters ``p`` of the thrusters that fire,
  with the start-time and stop-time partials:
  ``dy_f = Phi7 (dy_0 - f_0 tau_0) + S_p dp + f_f dt_f``, where ``dt_f = tau_0`` for
  ``ElapsedSecs``/``ElapsedDays`` stops, ``0`` for epoch stops, and for an event ``g(t, y) = 0``:
  ``dt_f = -g_y (Phi7 (dy_0 - f_0 tau_0) + S_p dp) / (g_y f_f + g_t)``;
* ``Achieve``/``Minimize``/``NonlinearConstraint``: the gradient of the expressions at that moment
  times the tangents.

Gradients of *expressions* (goal parameters such as ``Sat.Earth.SMA``, ``sqrt(TOI.Element1^2)``)
with respect to the spacecraft state, epoch, Variables and burn elements are central differences
of the expression alone (no propagation); everything that costs a propagation is analytic.

:func:`recognise` decides statically whether a body fits these rules; anything else is left to
finite differences.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from missionseq.dynamics.thrust import SENS_PARAMS
from missionseq.interp.build import hardware_key
from missionseq.lang import ast as A
from missionseq.model.parameters import SPACECRAFT_PARAMETERS

_CART = {"X": 0, "Y": 1, "Z": 2, "VX": 3, "VY": 4, "VZ": 5}
_ANGLES = ("TA", "MA", "EA", "HA", "RAAN", "AOP", "INC")
_ELAPSED = ("ElapsedSecs", "ElapsedDays")
#: commands that neither change a state nor read a goal
_INERT = (A.Report, A.Toggle, A.OtherCommand)
#: relative central-difference steps for expression gradients: positions, velocities, epoch (s)
_REL_STEP = 1e-6
_EPOCH_STEP_S = 1.0


class NotDifferentiable(Exception):
    """The body does not fit the tangent rules (the message says why)."""


@dataclass
class Plan:
    """What :func:`recognise` found: the tracked spacecraft and the Vary commands in order."""

    spacecraft: str | None
    varies: list
    thrust: bool  # a finite burn may fire during a propagation of the spacecraft


# ------------------------------------------------------------------------------------ recogniser
def _names(e) -> list:
    """Every Name read by an expression (function names excluded)."""
    match e:
        case A.Name():
            return [e]
        case A.Call():
            return [n for a in e.args for n in _names(a)] + ([e.func] if e.func is not None else [])
        case A.Matrix():
            return [n for row in e.rows for x in row for n in _names(x)]
        case A.ListLit():
            return [n for x in e.items for n in _names(x)]
        case A.Unary() | A.Transpose():
            return _names(e.operand)
        case A.Binary() | A.Compare() | A.Logical():
            return _names(e.left) + _names(e.right)
    return []


def _refs(ex, e) -> list:
    return [ex.checked.refs[n] for n in _names(e) if n in ex.checked.refs]


def _is_burn_element(ex, ref) -> bool:
    return (ref.kind == "field" and ref.name in ("Element1", "Element2", "Element3")
            and ex.res.type_of(ref.owner) == "ImpulsiveBurn")


def _is_thrust_param(ex, ref) -> bool:
    """``Sat.Thruster.ThrustScaleFactor`` / ``.ThrustDirection1..3``: a parameter of the spacecraft's
    own copy of a thruster, which the propagation's sensitivities differentiate."""
    return (ref.kind == "hardware" and ref.name in SENS_PARAMS
            and ex.res.type_of(ref.sub) in ("ChemicalThruster", "ElectricThruster"))


def recognise(ex, s: A.SolverBlock) -> Plan:
    """Check that the body of ``s`` can be differentiated by :class:`Tangent`.

    Returns
    -------
    Plan

    Raises
    ------
    NotDifferentiable
        With the reason (the first command that does not fit).
    """
    body = list(s.body)
    varies = [c for c in body if isinstance(c, A.Vary)]
    sats: set[str] = set()
    changed_vars: set[str] = set()
    for c in body:
        if isinstance(c, A.Vary):
            if c.solver != s.solver:
                raise NotDifferentiable("a Vary of another solver is in the body")
            if not isinstance(c.target, A.Name):
                raise NotDifferentiable(f"Vary {_label(c.target)}: Array elements are not differentiated")
            ref = ex.checked.refs[c.target]
            if ref.kind == "sc" and ref.name in _CART and ref.dep in ("EarthMJ2000Eq", "Earth"):
                sats.add(ref.owner)
            elif ref.kind == "variable":
                changed_vars.add(ref.owner)
            elif _is_thrust_param(ex, ref):
                sats.add(ref.owner)
            elif (ref.kind == "field" and ref.name in SENS_PARAMS
                  and ex.res.type_of(ref.owner) in ("ChemicalThruster", "ElectricThruster")):
                raise NotDifferentiable(f"Vary {ref.label}: that is the thruster resource, while a spacecraft "
                                        f"fires its own copy (vary <Spacecraft>.{ref.owner}.{ref.name})")
            elif not _is_burn_element(ex, ref):
                raise NotDifferentiable(f"Vary {ref.label}: only Cartesian elements in EarthMJ2000Eq, "
                                        "ImpulsiveBurn elements, Variables and a spacecraft's thruster "
                                        "ThrustScaleFactor/ThrustDirection1..3 (Sat.Thruster.Field) are "
                                        "differentiated")
        elif isinstance(c, A.Maneuver):
            sats.add(c.spacecraft.parts[0])
        elif isinstance(c, A.Assign):
            if not isinstance(c.target, A.Name):
                raise NotDifferentiable("an assignment to an Array element is in the body")
            ref = ex.checked.refs[c.target]
            if ref.kind == "variable":
                changed_vars.add(ref.owner)
            elif _is_thrust_param(ex, ref):
                sats.add(ref.owner)
            elif not _is_burn_element(ex, ref):
                raise NotDifferentiable(f"the body assigns {ref.label}")
        elif isinstance(c, (A.Propagate, A.FiniteBurnToggle, A.Achieve, A.Minimize, A.NonlinearConstraint)
                        + _INERT):
            if isinstance(c, (A.Achieve, A.Minimize, A.NonlinearConstraint)) and c.solver != s.solver:
                raise NotDifferentiable("a goal of another solver is in the body")
        else:
            raise NotDifferentiable(f"the body has a {type(c).__name__} command")
    if len(sats) > 1:
        raise NotDifferentiable(f"the varied quantities reach several spacecraft ({', '.join(sorted(sats))})")
    sat = next(iter(sats), None)
    thrust = bool(sat and ex.world.spacecraft[sat].active_burns) or any(
        isinstance(c, A.FiniteBurnToggle) and c.begin and any(n.parts[0] == sat for n in c.spacecraft) for c in body)

    def check_expr(e, what: str, constant: bool = False) -> None:
        for ref in _refs(ex, e):
            if ref.kind in ("hardware", "string"):
                raise NotDifferentiable(f"{what} reads {ref.label}")
            if ref.kind == "sc" and ref.owner == sat:
                info = SPACECRAFT_PARAMETERS[ref.name]
                if constant or info.dependency == "none" or ref.name in ("Periapsis", "Apoapsis"):
                    raise NotDifferentiable(f"{what} reads {ref.label}")
            if constant and ((ref.kind == "variable" and ref.owner in changed_vars) or _is_burn_element(ex, ref)):
                raise NotDifferentiable(f"{what} depends on a varied quantity ({ref.label})")

    for c in body:
        if isinstance(c, A.Vary):
            for o in c.options:
                check_expr(o.value, "a Vary option")
        elif isinstance(c, A.Assign):
            check_expr(c.value, "an assignment")
        elif isinstance(c, A.Achieve):
            check_expr(c.goal, "an Achieve")
            check_expr(c.value, "an Achieve")
        elif isinstance(c, A.Minimize):
            check_expr(c.objective, "the Minimize")
        elif isinstance(c, A.NonlinearConstraint):
            check_expr(c.lhs, "a NonlinearConstraint")
            check_expr(c.rhs, "a NonlinearConstraint")
        elif isinstance(c, A.Propagate):
            for st in c.stops:  # a stop time or value that depends on a varied quantity is not modelled
                if st.value is not None:
                    check_expr(st.value, "a stopping value", constant=True)
            names = [n.parts[0] for g in c.groups for n in g.spacecraft]
            if sat not in names:
                continue
            if len(names) > 1:
                raise NotDifferentiable("a Propagate moves the varied spacecraft together with others")
            kinds = set()
            for st in c.stops:
                ref = ex.checked.refs[st.param]
                if ref.kind != "sc" or ref.owner != sat:
                    raise NotDifferentiable(f"a Propagate stops on {ref.label}")
                if ref.name in _ELAPSED:
                    kinds.add("elapsed")
                elif SPACECRAFT_PARAMETERS[ref.name].dependency == "none":
                    if ref.name in ("TotalMass", "DryMass") or SPACECRAFT_PARAMETERS[ref.name].unit == "kg":
                        raise NotDifferentiable(f"a Propagate stops on {ref.label}")
                    kinds.add("epoch")
                else:
                    kinds.add("event")
            if {"elapsed", "epoch"} <= kinds:
                raise NotDifferentiable("a Propagate mixes elapsed-time and epoch stops")
    return Plan(sat, varies, thrust)


# ------------------------------------------------------------------------------------ tangent pass
@dataclass
class Tangent:
    """The tangent pass of one solver body (see the module docstring).

    After :meth:`run`, ``rows[node]`` is ``d(value)/dx`` (n,) of every Achieve
    (``goal - value``) and NonlinearConstraint (``lhs - rhs``) reached, ``objective`` that of the
    last Minimize.
    """

    ex: object
    plan: Plan
    n: int
    S: np.ndarray = None  # (6, n)
    tau: np.ndarray = None  # (n,)
    mt: np.ndarray = None  # (n,) d mass / dx
    var_t: dict = field(default_factory=dict)
    field_t: dict = field(default_factory=dict)
    rows: dict = field(default_factory=dict)
    objective: np.ndarray | None = None
    _phi: np.ndarray | None = None  # (7, 7) [[Phi, s_m0], [0, 1]] of the current Propagate
    _sp: np.ndarray | None = None  # (7, 4 k) sensitivities to the tracked thrusters' parameters
    _keys: list = field(default_factory=list)  # their ThrustSpec keys (Sat.Thruster)
    _thruster: dict = field(default_factory=dict)  # key -> thruster name
    _pending: object = None
    stm_propagations: int = 0

    def __post_init__(self) -> None:
        self.S = np.zeros((6, self.n))
        self.tau = np.zeros(self.n)
        self.mt = np.zeros(self.n)

    # -- driving ------------------------------------------------------------------------------
    def run(self, body) -> None:
        """Execute ``body`` with the executor, applying the tangent rule of every command."""
        ctx = self.ex.ctx
        ctx.tangent = self
        try:
            for c in body:
                after = self._before(c)
                self.ex.execute(c)
                if after is not None:
                    after()
        finally:
            ctx.tangent = None

    def tracks(self, names: list[str]) -> bool:
        """True when a Propagate of ``names`` needs the STM (the tracked spacecraft has a tangent:
        state, epoch, mass or one of its thrusters' parameters)."""
        return (names == [self.plan.spacecraft]
                and (bool(np.any(self.S)) or bool(np.any(self.tau)) or bool(np.any(self.mt))
                     or any(np.any(self.field_t[k]) for k in self.field_t if k[0] in self._thruster)))

    def sensitivity_keys(self, specs) -> list[str] | None:
        """Thruster keys whose parameter sensitivities the Propagate about to start must carry,
        given the tracked spacecraft's active thrusters ``specs`` (ThrustSpec list or None).

        ``[]`` asks for the initial-mass column alone (the mass matters to the thrust, or to SRP,
        once it has a tangent); None: the STM suffices."""
        keys = []
        for th in specs or ():
            k = th.key
            if k in self._thruster and k not in keys and any(
                    np.any(self.field_t.get((k, p), 0.0)) for p in SENS_PARAMS):
                keys.append(k)
        self._keys = keys
        self._sp = np.zeros((7, len(SENS_PARAMS) * len(keys)))
        return keys if (specs or np.any(self.mt)) else None

    # -- command rules ------------------------------------------------------------------------
    def _before(self, c):
        ex = self.ex
        if isinstance(c, A.Vary):
            i = self.plan.varies.index(c)
            return lambda: self._set(ex.checked.refs[c.target], np.eye(self.n)[i])
        if isinstance(c, A.Assign):
            row = self._row(c.value)
            return lambda: self._set(ex.checked.refs[c.target], row)
        if isinstance(c, A.Maneuver):
            return self._maneuver(c)
        if isinstance(c, A.Propagate):
            self._pending = None
            names = [n.parts[0] for g in c.groups for n in g.spacecraft]
            if self.tracks(names):
                sc = ex.world.spacecraft[self.plan.spacecraft]
                self._pending = (c, float(sc.epoch))
                self._phi = np.eye(7)
                self._keys, self._sp = [], np.zeros((7, 0))
            return None
        if isinstance(c, A.Achieve):
            return lambda: self.rows.__setitem__(c, self._row(c.goal) - self._row(c.value))
        if isinstance(c, A.NonlinearConstraint):
            return lambda: self.rows.__setitem__(c, self._row(c.lhs) - self._row(c.rhs))
        if isinstance(c, A.Minimize):
            return lambda: setattr(self, "objective", self._row(c.objective))
        return None

    def _set(self, ref, row: np.ndarray) -> None:
        if ref.kind == "sc":
            self.S[_CART[ref.name]] = row
        elif ref.kind == "variable":
            self.var_t[ref.owner] = np.array(row, dtype=float)
        elif ref.kind == "hardware":
            key = hardware_key(ref.owner, ref.sub)
            self._thruster[key] = ref.sub
            self.field_t[(key, ref.name)] = np.array(row, dtype=float)
        else:
            self.field_t[(ref.owner, ref.name)] = np.array(row, dtype=float)

    def _maneuver(self, c: A.Maneuver):
        from missionseq.interp.burns import burn_direction_inertial

        ex = self.ex
        sc = ex.world.spacecraft[c.spacecraft.parts[0]]
        vals = ex.res.values[c.burn]
        comp = np.array([float(ex.world.fields[(c.burn, f"Element{i}")]) for i in (1, 2, 3)])
        C = np.array([self.field_t.get((c.burn, f"Element{i}"), np.zeros(self.n)) for i in (1, 2, 3)])
        rv, t = sc.rv.copy(), float(sc.epoch)
        origin, axes, cs = str(vals["Origin"]), str(vals["Axes"]), str(vals["CoordinateSystem"])

        def dv(r, tt, k):
            return burn_direction_inertial(ex, r, tt, origin, axes, k, cs)

        R = np.column_stack([dv(rv, t, e) for e in np.eye(3)])
        d = R @ C
        mass_after = None
        if vals.get("DecrementMass"):
            c_ex = float(vals["Isp"]) * float(vals["GravitationalAccel"]) / 1000.0  # km/s
            nrm = float(np.linalg.norm(comp))
            decay = np.exp(-nrm / c_ex)
            m1 = float(sc.total_mass) * decay
            dnrm = (comp / nrm) @ C if nrm > 0.0 else np.zeros(self.n)  # |E| at E = 0: subgradient 0
            mass_after = decay * self.mt - m1 / c_ex * dnrm
        if cs in ("Local", "") and axes not in ("MJ2000Eq", "Inertial") and np.any(self.S):
            D = np.empty((3, 6))
            for k in range(6):
                h = _step(rv, k)
                e = np.zeros(6)
                e[k] = h
                D[:, k] = (dv(rv + e, t, comp) - dv(rv - e, t, comp)) / (2 * h)
            d = d + D @ self.S
        if np.any(self.tau):
            d = d + np.outer((dv(rv, t + _EPOCH_STEP_S, comp) - dv(rv, t - _EPOCH_STEP_S, comp))
                             / (2 * _EPOCH_STEP_S), self.tau)

        def after():
            self.S[3:6] += d
            if mass_after is not None:
                self.mt = mass_after
        return after

    # -- Propagate (called by PropagationService) ---------------------------------------------
    def segment(self, stm: np.ndarray, sens: np.ndarray | None = None) -> None:
        """Chain one integration segment of the current Propagate: its STM (6, 6) and, when the
        run carried them, its sensitivities (7, 1 + 4 k) to the initial mass and to the
        parameters of :meth:`sensitivity_keys`' thrusters."""
        T = np.eye(7)
        T[:6, :6] = stm
        if sens is not None:
            T[:6, 6] = sens[:6, 0]
        self._phi = T @ self._phi
        if sens is not None and self._sp.shape[1]:
            self._sp = T @ self._sp + sens[:, 1:1 + self._sp.shape[1]]

    def propagated(self, run, out, event, central: str, t0: float, y0: np.ndarray) -> None:
        """Apply the Propagate rule after the spacecraft reached ``out.t``.

        Parameters
        ----------
        run : missionseq.propagation.Run
            The last run (its model gives the equations of motion, thrust included).
        out : AdvanceResult
            The final result (``out.states[0]`` relative to ``central``).
        event : Event or None
            The event that ended the propagation (None: the time stop).
        central : str
            The propagator's central body.
        t0 : float
            Start epoch, TDB s; ``y0`` (7,) the start state relative to ``central`` and mass.
        """
        if self._pending is None:
            return
        c, _ = self._pending
        self._pending = None
        self.stm_propagations += 1
        tau0 = self.tau.copy()
        moving = bool(np.any(tau0))
        dy0 = np.vstack([self.S, self.mt[None, :]])
        if moving:
            dy0[:6] -= np.outer(self._body_rate(central, t0), tau0)
            dy0 -= np.outer(self._f(run, t0, y0), tau0)
        dyf = self._phi @ dy0 + self._parameter_term()
        tf = float(out.t)
        yf = np.concatenate([out.states[0], [out.masses[0]]])
        ff = None
        if event is not None:
            ff = self._f(run, tf, yf)
            gy, gt = _event_partials(event, tf, yf)
            gy = np.append(gy, 0.0)  # events of orbit parameters: no mass dependence
            dtf = -(gy @ dyf) / (gy @ ff + gt)
        elif any(self.ex.checked.refs[st.param].name in _ELAPSED for st in c.stops):
            dtf = tau0
        else:
            dtf = np.zeros(self.n)
        if np.any(dtf):
            ff = self._f(run, tf, yf) if ff is None else ff
            dyf = dyf + np.outer(ff, dtf)
            dyf[:6] += np.outer(self._body_rate(central, tf), dtf)
        self.S = dyf[:6]
        self.mt = dyf[6].copy()
        self.tau = np.asarray(dtf, dtype=float).copy()

    def _parameter_term(self) -> np.ndarray:
        """``S_p dp`` (7, n): the thrust-parameter sensitivities of the Propagate times the tangents
        of those parameters (directions mapped into the propagator's axes, see
        :meth:`PropagationService.thrust_direction_map`)."""
        out = np.zeros((7, self.n))
        sc = self.ex.world.spacecraft[self.plan.spacecraft]
        for i, key in enumerate(self._keys):
            tan = np.array([self.field_t.get((key, p), np.zeros(self.n)) for p in SENS_PARAMS])
            J = self.ex.propagation.thrust_direction_map(sc, self._thruster[key])
            tan[1:] = J @ tan[1:]
            out += self._sp[:, 4 * i:4 * i + 4] @ tan
        return out

    def _f(self, run, t: float, y7: np.ndarray) -> np.ndarray:
        """Time derivative (7,) of a central-body state and mass with the run's forces."""
        from missionseq.kernels.rhs import ND_PLAIN, rhs

        y = np.ascontiguousarray(y7, dtype=float).copy()
        dy = np.zeros(ND_PLAIN)
        rhs(float(t), y, dy, 1, ND_PLAIN, run.model)
        return dy

    def _body_rate(self, central: str, t: float) -> np.ndarray:
        """d/dt (6,) of the central body's state relative to Earth (zero for Earth)."""
        if central == "Earth":
            return np.zeros(6)
        frames = self.ex.frames
        h = 10.0
        st = frames._origin_state(central, np.array([t - h, t, t + h]))
        return np.concatenate([st[1, 3:], (st[2, 3:] - st[0, 3:]) / (2 * h)])

    # -- expression gradients -----------------------------------------------------------------
    def _row(self, e) -> np.ndarray:
        """d(expression)/dx (n,) at the current world: central differences of the expression in
        its inputs (no propagation) times their tangents."""
        ex, w = self.ex, self.ex.world
        f = ex.compiler.expr(e)
        angle = isinstance(e, A.Name) and e in ex.checked.refs and ex.checked.refs[e].name in _ANGLES

        def val() -> float:
            return float(np.asarray(f(w), dtype=float).reshape(()))

        row = np.zeros(self.n)
        refs = _refs(ex, e)
        f0 = None
        sat = self.plan.spacecraft
        if sat is not None and any(r.kind == "sc" and r.owner == sat for r in refs):
            sc = w.spacecraft[sat]
            rv, t = sc.rv.copy(), float(sc.epoch)
            f0 = val()
            if np.any(self.S):
                grad = np.zeros(6)
                for k in range(6):
                    def at(d, k=k):
                        sc.rv = rv.copy()
                        sc.rv[k] += d
                        return val()
                    try:
                        grad[k] = _derivative(at, f0, _step(rv, k), angle)
                    finally:
                        sc.rv = rv
                row += grad @ self.S
            if np.any(self.tau):
                def at_t(d):
                    sc.epoch = t + d
                    return val()
                try:
                    row += _derivative(at_t, f0, _EPOCH_STEP_S, angle) * self.tau
                finally:
                    sc.epoch = t
        for r in refs:
            if r.kind == "variable" and r.owner in self.var_t:
                store, key, tan = w.variables, r.owner, self.var_t[r.owner]
            elif r.kind == "field" and (r.owner, r.name) in self.field_t:
                store, key, tan = w.fields, (r.owner, r.name), self.field_t[(r.owner, r.name)]
            else:
                continue
            v0 = float(store[key])
            f0 = val() if f0 is None else f0

            def at_v(d, store=store, key=key, v0=v0):
                store[key] = v0 + d
                return val()
            try:
                row += _derivative(at_v, f0, _REL_STEP * max(abs(v0), 1.0), angle) * tan
            finally:
                store[key] = v0
        return row


def _derivative(at, f0: float, h: float, angle: bool = False) -> float:
    """Central difference of ``at(d)`` (the value with one input moved by ``d``) at 0.

    Near the kink of a norm (``ECC`` or ``RMAG`` close to 0, within a step of it) the one-sided
    differences have opposite signs and exceed the value itself; the step is then shrunk (by 100,
    at most three times) so that the derivative on the value's side of the kink is returned. A
    smooth extremum (changes much smaller than the value) keeps its step.
    """
    def wrap(d: float) -> float:
        return (d + 180.0) % 360.0 - 180.0 if angle else d

    for _ in range(4):
        up, down = wrap(at(h) - f0), wrap(f0 - at(-h))
        if not (up * down < 0.0 and max(abs(up), abs(down)) > 0.1 * abs(f0)):
            break
        h *= 1e-2
    return (up + down) / (2 * h)


def _step(rv: np.ndarray, k: int) -> float:
    """Central-difference step for state component ``k``: relative to |r| or |v|."""
    mag = np.linalg.norm(rv[:3]) if k < 3 else np.linalg.norm(rv[3:6])
    return _REL_STEP * max(float(mag), 1e-3)


def _event_partials(event, t: float, y7: np.ndarray) -> tuple[np.ndarray, float]:
    """(dg/dy (6,), dg/dt) of an event function at ``(t, y)`` by central differences."""
    rows = np.repeat(y7[None, :], 14, axis=0)
    ts = np.full(14, t)
    hs = np.array([_step(y7[:6], k) for k in range(6)])
    for k in range(6):
        rows[2 * k, k] += hs[k]
        rows[2 * k + 1, k] -= hs[k]
    ts[12] += _EPOCH_STEP_S
    ts[13] -= _EPOCH_STEP_S
    g = np.asarray(event.g(ts, rows), dtype=float)
    gy = (g[0:12:2] - g[1:12:2]) / (2 * hs)
    gt = (g[12] - g[13]) / (2 * _EPOCH_STEP_S)
    return gy, float(gt)


def _label(e) -> str:
    from missionseq.interp.executor import _label as lab

    return lab(e)


# ------------------------------------------------------------------------------------ solver glue
#: what ``run.json``'s solver entry says under ``derivatives``
STM, FINITE_DIFFERENCE = "stm", "finite-difference"


class AnalyticDerivatives:
    """Jacobian / gradient callables of one solver block from tangent passes.

    ``run_pass(x, silent, tangent)`` is the glue's pass function. The last tangent pass is cached
    by ``x``, so a residual computed by :meth:`evaluate` gives the Jacobian at the same point for
    free (Newton-Raphson asks for both at every nominal pass).
    """

    def __init__(self, ex, s: A.SolverBlock, plan: Plan, run_pass) -> None:
        self.ex, self.s, self.plan, self.run_pass = ex, s, plan, run_pass
        self.passes = 0
        self._cache: tuple[bytes, object, Tangent] | None = None

    def evaluate(self, x: np.ndarray):
        """One tangent pass at ``x``; returns the :class:`SolverPass` (values as a plain pass)."""
        key = np.ascontiguousarray(x, dtype=float).tobytes()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        tangent = Tangent(self.ex, self.plan, len(self.plan.varies))
        p = self.run_pass(np.asarray(x, dtype=float), True, tangent)
        self.passes += 1
        self._cache = (key, p, tangent)
        return p

    def _tangent(self, x) -> Tangent:
        self.evaluate(x)
        return self._cache[2]

    def jacobian(self, achieves: list):
        """``jacobian(x) -> (m, n)``: d(achieved - desired)/dx of ``achieves``."""
        def jac(x):
            t = self._tangent(x)
            return np.array([t.rows[a] for a in achieves]).reshape(len(achieves), len(self.plan.varies))
        return jac

    def gradient(self, constraints: list, has_objective: bool):
        """``gradient(x) -> (grad f (n,), jac g (m, n))`` of an Optimize body."""
        n = len(self.plan.varies)

        def grad(x):
            t = self._tangent(x)
            gf = t.objective if (has_objective and t.objective is not None) else np.zeros(n)
            jg = np.array([t.rows[c] for c in constraints]).reshape(len(constraints), n)
            return gf, jg
        return grad


def analytic_for(ex, s: A.SolverBlock, method: str, run_pass) -> tuple[AnalyticDerivatives | None, str]:
    """The analytic derivatives of ``s`` when ``method`` is ``"Analytic"`` and the body fits.

    Returns ``(derivatives or None, finite-difference method)``. A body that does not fit falls
    back to ``ForwardDifference`` with warning W403 (once, outside nested solver passes).
    """
    if method != "Analytic":
        return None, method
    try:
        plan = recognise(ex, s)
    except NotDifferentiable as exc:
        if not ex.ctx.silent:
            ex.ctx.warnings.append(f"{s.span}: warning[W403]: {s.kind} {s.label or s.solver}: DerivativeMethod = "
                                   f"Analytic, but {exc}; finite differences (ForwardDifference) are used")
        return None, "ForwardDifference"
    return AnalyticDerivatives(ex, s, plan, run_pass), "ForwardDifference"


__all__ = ["recognise", "Tangent", "Plan", "NotDifferentiable", "AnalyticDerivatives", "analytic_for",
           "STM", "FINITE_DIFFERENCE"]
