"""Build the run's resources from a checked script: field values with GMAT's defaults, and the
initial :class:`~missionseq.interp.world.World`.

Resource-section values are literals (the checker made sure); this turns them into Python values
and applies the schema's defaults. Spacecraft states given in Keplerian elements are converted
with the origin's μ; epochs in any GMAT format are converted to TDB seconds.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from missionseq.interp.world import SpacecraftState, Tank, World
from missionseq.lang import ast as A
from missionseq.lang.checker import CheckedScript
from missionseq.lang.diagnostics import RunError, ScriptError, Diagnostic
from missionseq.lang.span import Span
from missionseq.model import schema as S

KEPLERIAN = ("SMA", "ECC", "INC", "RAAN", "AOP", "TA", "MA", "EA", "HA")
CARTESIAN = ("X", "Y", "Z", "VX", "VY", "VZ")


def literal(e: A.Expr):
    """Python value of a literal expression (number, bool, string, name, list, matrix)."""
    match e:
        case A.Number():
            return e.value
        case A.Bool():
            return e.value
        case A.String():
            return e.value
        case A.Name():
            return e.dotted
        case A.Unary() if isinstance(e.operand, A.Number):
            return -e.operand.value if e.op == "-" else e.operand.value
        case A.Unary() if isinstance(e.operand, A.Name):
            return e.op + e.operand.dotted
        case A.Binary() if e.op == "-" and isinstance(e.right, (A.Name, A.Number)):  # CCSDS-OEM
            return f"{literal(e.left)}-{e.right.dotted if isinstance(e.right, A.Name) else e.right.text}"
        case A.ListLit():
            return [literal(x) for x in e.items]
        case A.Matrix():
            return [[literal(x) for x in row] for row in e.rows]
    raise TypeError(f"not a literal: {type(e).__name__}")


@dataclass
class Resources:
    """Static (script-given) values of every object: ``values[name][field]`` with defaults filled,
    and ``spans[name][field]`` where a value was assigned (for run-time messages)."""

    checked: CheckedScript
    values: dict[str, dict[str, object]]
    spans: dict[str, dict[str, Span]]

    def type_of(self, name: str) -> str:
        return self.checked.objects[name].type_name

    def get(self, name: str, fieldname: str, default=None):
        return self.values.get(name, {}).get(fieldname, default)

    def names_of(self, *types: str) -> list[str]:
        return self.checked.of_type(*types)

    def span(self, name: str, fieldname: str | None = None) -> Span:
        if fieldname and fieldname in self.spans.get(name, {}):
            return self.spans[name][fieldname]
        return self.checked.objects[name].span


def collect(checked: CheckedScript) -> Resources:
    """Field values of every created object (defaults from the schema, then assignments)."""
    values: dict[str, dict[str, object]] = {}
    spans: dict[str, dict[str, Span]] = {}
    for name, info in checked.objects.items():
        if info.builtin or info.type_name not in S.TYPES:
            values[name] = {}
        else:
            spec = S.TYPES[info.type_name]
            values[name] = {k: f.default for k, f in spec.fields.items() if f.kind not in ("gui",)}
        spans[name] = {}
    for name, assigns in checked.assignments.items():
        for path, value, span in assigns:
            key = ".".join(path)
            v = literal(value)
            spec = S.TYPES[checked.objects[name].type_name].fields.get(key) \
                if checked.objects[name].type_name in S.TYPES else None
            if spec is not None and spec.kind == "string" and not isinstance(value, A.String):
                v = value.text if isinstance(value, A.Number) else str(v)  # unquoted text: Sat.Id = 2
            values.setdefault(name, {})[key] = v
            spans.setdefault(name, {})[key] = span
    return Resources(checked, values, spans)


def body_constants(res: Resources) -> dict[str, dict[str, float]]:
    """μ (km³/s²), equatorial radius (km) and flattening per body: GMAT's defaults
    (:data:`missionseq.ephem.constants.GMAT_BODY_CONSTANTS`), overridden by ``Earth.Mu = ...``,
    ``Earth.EquatorialRadius = ...``, ``Earth.Flattening = ...`` in the script."""
    from missionseq.ephem.constants import GMAT_BODY_CONSTANTS

    out: dict[str, dict[str, float]] = {}
    for body in S.CELESTIAL_BODIES:
        base = GMAT_BODY_CONSTANTS[body]
        vals = res.values.get(body, {})
        out[body] = {
            "mu": float(vals.get("Mu", base.mu)),
            "radius": float(vals.get("EquatorialRadius", base.equatorial_radius)),
            "flattening": float(vals.get("Flattening", base.flattening)),
        }
    return out


def initial_world(res: Resources, frames) -> World:
    """The world at the start of the mission sequence.

    ``frames`` is the run's :class:`~missionseq.interp.frames_adapter.FrameService`, used to turn a
    spacecraft's state from its own coordinate system into the internal frame.
    """
    from missionseq.time import to_tdb

    checked = res.checked
    sc: dict[str, SpacecraftState] = {}
    problems: list[Diagnostic] = []
    # spacecraft used as points (a coordinate system's origin) see the states built so far
    frames.bind_states(sc)
    for name in _spacecraft_order(res):
        v = res.values[name]
        fmt = str(v["DateFormat"])
        epoch_value, epoch_fmt = v["Epoch"], fmt
        if "Epoch" not in res.spans.get(name, {}):  # GMAT's default epoch is 21545 TAIModJulian,
            epoch_value, epoch_fmt = 21545.0, "TAIModJulian"  # whatever DateFormat the script chose
        try:
            epoch = to_tdb(epoch_value if isinstance(epoch_value, str) and epoch_fmt.endswith("Gregorian")
                           else float(epoch_value), epoch_fmt)
        except (ValueError, TypeError) as exc:
            problems.append(Diagnostic("E104", f"{name}.Epoch: {exc}", res.span(name, "Epoch")))
            continue
        except RunError as exc:
            problems.append(Diagnostic("E105", f"{name}.Epoch: {exc.message}", res.span(name, "Epoch")))
            continue
        try:
            rv = _initial_state(res, name, epoch, frames)
        except (ValueError, ArithmeticError) as exc:
            span = next((res.span(name, k) for k in KEPLERIAN if k in res.spans[name]), res.span(name))
            problems.append(Diagnostic("E105", f"{name}: the orbit state is invalid: {exc}", span))
            continue
        except RunError as exc:  # the coordinate system cannot be evaluated
            problems.append(Diagnostic("E105", f"{name}.CoordinateSystem: {exc.message}",
                                       res.span(name, "CoordinateSystem")))
            continue
        tanks = {}
        for t in _hardware(res, name, ("ChemicalTank", "ElectricTank")):
            tv = res.values[t]
            tanks[t] = Tank(t, float(tv["FuelMass"]), bool(tv["AllowNegativeFuelMass"]))
        cov = v.get("OrbitErrorCovariance")
        sc[name] = SpacecraftState(
            name=name, epoch=epoch, rv=rv, dry_mass=float(v["DryMass"]), tanks=tanks,
            thrusters=_hardware(res, name, ("ChemicalThruster", "ElectricThruster")),
            cr=float(v["Cr"]), cd=float(v["Cd"]), srp_area=float(v["SRPArea"]), drag_area=float(v["DragArea"]),
            covariance=None if cov is None else np.array(cov, dtype=float), date_format=fmt,
            ephemeris_name=str(v.get("EphemerisName") or ""),
        )
    if problems:
        raise ScriptError(problems)
    variables = {n: float(res.values[n].get("", res.values[n].get("Value", 0.0))) for n in checked.of_type("Variable")}
    arrays = {}
    for n in checked.of_type("Array"):
        dims = checked.objects[n].dims
        shape = (dims[0], dims[1]) if len(dims) == 2 else (dims[0], 1)
        a = np.zeros(shape)
        for path, value, _span in checked.assignments.get(n, []):  # in source order, as GMAT applies them
            if path == ():
                a[...] = np.array(literal(value), dtype=float).reshape(shape)
            else:  # "(i,j)" or "(k)": one element, 1-based (k counts down the columns, as in MATLAB)
                idx = [int(i) - 1 for i in path[0].strip("()").split(",")]
                r, c = (idx[0], idx[1]) if len(idx) == 2 else np.unravel_index(idx[0], shape, order="F")
                a[r, c] = float(literal(value))
        arrays[n] = a
    strings = {n: str(res.values[n].get("", res.values[n].get("Value", ""))) for n in checked.of_type("String")}
    fields: dict[tuple[str, str], object] = {}
    for n in checked.of_type("ImpulsiveBurn", "ChemicalThruster", "ElectricThruster", "ChemicalTank", "ElectricTank",
                             "Propagator", "DifferentialCorrector", "IpoptOptimizer", "FiniteBurn"):
        for k, val in res.values[n].items():
            if isinstance(val, (int, float, bool)):
                fields[(n, k)] = val
    # GMAT attaches a *copy* of each thruster to the spacecraft: its fields live under "Sat.Thruster"
    for name, state in sc.items():
        for hw in state.thrusters:
            for k, val in res.values[hw].items():
                own = res.values[name].get(f"{hw}.{k}", val)
                if isinstance(own, (int, float, bool)):
                    fields[(hardware_key(name, hw), k)] = own
    subs = {n: True for n in checked.of_type("ReportFile", "EphemerisFile", "XYPlot", "OrbitView")}
    world = World(sc, variables, arrays, strings, fields, subs)
    # GMAT's ElapsedSecs/ElapsedDays parameters count from the epoch each spacecraft has when
    # the run starts (TimeData's initial epoch); a Propagate's stopping condition from its own start
    world.elapsed_origin = {n: s.epoch for n, s in sc.items()}
    # from now on spacecraft points follow the world (solver passes replace world.spacecraft)
    frames.bind_world(world)
    return world


def _spacecraft_order(res: Resources) -> list[str]:
    """Spacecraft in an order where one whose coordinate system refers to another spacecraft
    (as Origin, Primary or Secondary) comes after it; a cycle keeps script order (and fails with a
    clear message when the state is converted)."""
    names = res.checked.of_type("Spacecraft")
    deps: dict[str, set[str]] = {}
    for n in names:
        cs = str(res.values[n]["CoordinateSystem"])
        v = res.values.get(cs, {}) if cs in res.checked.objects else {}
        deps[n] = {str(v.get(k)) for k in ("Origin", "Primary", "Secondary")} & (set(names) - {n})
    done: list[str] = []
    pending = list(names)
    while pending:
        ready = [n for n in pending if deps[n] <= set(done)]
        if not ready:
            return done + pending
        done.extend(ready)
        pending = [n for n in pending if n not in ready]
    return done


def hardware_key(spacecraft: str, hardware: str) -> str:
    """Key of a spacecraft's own copy of attached hardware in :attr:`World.fields`."""
    return f"{spacecraft}.{hardware}"


def _hardware(res: Resources, sc: str, types: tuple[str, ...]) -> list[str]:
    v = res.values[sc]
    names: list[str] = []
    for key in ("Tanks", "Thrusters", "AddHardware"):
        for n in v.get(key) or ():
            if n in res.checked.objects and res.type_of(n) in types and n not in names:
                names.append(n)
    return names


def _initial_state(res: Resources, name: str, epoch: float, frames) -> np.ndarray:
    from missionseq.frames.elements import keplerian_to_cartesian

    v = res.values[name]
    assigned = res.spans[name]
    cs = str(v["CoordinateSystem"])
    kep_given = [k for k in KEPLERIAN if k in assigned]
    cart_given = [k for k in CARTESIAN if k in assigned]
    if kep_given and cart_given:
        raise ValueError(f"both Cartesian ({', '.join(cart_given)}) and Keplerian ({', '.join(kep_given)}) "
                         "elements are set; use one representation")
    if kep_given:
        mu = frames.origin_mu(cs)
        # defaults: GMAT's default orbit's Keplerian elements in that frame
        base = np.array([v[k] for k in CARTESIAN], dtype=float)
        from missionseq.frames.elements import cartesian_to_keplerian

        k0 = cartesian_to_keplerian(base, mu)
        el = {k: float(getattr(k0, k)) for k in ("SMA", "ECC", "INC", "RAAN", "AOP", "TA")}
        anomaly = "TA"
        for k in kep_given:
            if k in ("MA", "EA", "HA"):
                anomaly = k
                el["TA"] = float(v[k])
            else:
                el[k] = float(v[k])
        state = keplerian_to_cartesian(el["SMA"], el["ECC"], el["INC"], el["RAAN"], el["AOP"], el["TA"], mu,
                                       anomaly_type=anomaly)
    else:
        state = np.array([float(v[k]) for k in CARTESIAN])
    return frames.to_internal(np.asarray(state, dtype=float), epoch, cs)
