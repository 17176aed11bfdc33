"""The interpreter's view of frames: states between the internal frame and a script's coordinate
systems, body-relative states for body-dependent parameters, and burn directions.

Internal frame: Earth-centred ICRF (GMAT's EarthMJ2000Eq). Every conversion goes through one
:class:`~missionseq.frames.FrameContext` built once per run from the script's
``CoordinateSystem``, ``LibrationPoint`` and ``Barycenter`` resources plus GMAT's default
systems; spacecraft are points too (``Origin = Sat``, ``Secondary = Sat``), with the world's
current states. The ephemeris is loaded on first use only: Earth-centred systems with MJ2000Eq,
MJ2000Ec, BodyFixed or ICRF axes never need it, so a pure Earth two-body script does not load
DE421.

All conversions take (6,) or (k, 6) states with scalar or (k,) TDB epochs (s past J2000).
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from missionseq.frames import (
    BarycenterSpec,
    CoordinateSystemSpec,
    FrameContext,
    FrameError,
    LibrationPointSpec,
    SpacecraftPointSpec,
    axes_rotation,
    point_state,
    transform,
)
from missionseq.interp.build import Resources
from missionseq.lang.diagnostics import Diagnostic, RunError, ScriptError

EARTH_FRAME = "EarthMJ2000Eq"
#: Axes whose orientation does not change with time (a direction given in them is inertial).
INERTIAL_AXES = ("MJ2000Eq", "ICRF", "MJ2000Ec", "BodyInertial")
#: Axes whose rotation from ICRF is one constant matrix (:func:`missionseq.frames.axes_rotation`).
_CONSTANT_AXES = ("MJ2000Eq", "ICRF", "MJ2000Ec")


class _LazyEphemeris:
    """Stands in for the ephemeris provider in the :class:`FrameContext`; the service loads it on
    first use."""

    def __init__(self, service: "FrameService") -> None:
        self._service = service

    def posvel(self, body: str, center: str, t):
        return self._service.ephem.posvel(body, center, t)

    def librations(self, t):
        return self._service.ephem.librations(t)

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._service.ephem, name)


class _SpacecraftPoint:
    """State function of a spacecraft used as a point (``FrameContext.spacecraft[name]``)."""

    def __init__(self, service: "FrameService", name: str) -> None:
        self._service, self._name = service, name

    def __call__(self, t: np.ndarray):
        sc = self._service.spacecraft_state(self._name)
        if sc is None:
            raise FrameError(f"spacecraft {self._name} is used as a point before its state is defined "
                             "(a coordinate system's origin cannot be defined through itself)")
        # the spacecraft's current state stands for every epoch asked (GMAT uses the current state)
        return "Earth", np.broadcast_to(np.asarray(sc.rv, dtype=float), (np.size(t), 6))


def _rotated(R: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """``R^T @ vec`` per row: (k,3,3), (k,3) -> (k,3)."""
    return np.einsum("kji,kj->ki", R, vec)


class FrameService:
    """Converts states for one run.

    Parameters
    ----------
    res : Resources
        The run's resources (CoordinateSystem, LibrationPoint, Barycenter, Spacecraft names).
    constants : dict
        ``constants[body] = {"mu", "radius", "flattening"}`` (GMAT defaults with script overrides).
    ephem_factory : callable
        Makes the ephemeris provider (``posvel``, ``librations``, ``span_tdb``) on first use.

    Raises
    ------
    ScriptError
        A CoordinateSystem, LibrationPoint or Barycenter whose fields do not define one
        (e.g. ObjectReferenced axes without exactly two of XAxis/YAxis/ZAxis).
    """

    def __init__(self, res: Resources, constants: dict[str, dict[str, float]], ephem_factory) -> None:
        self.res = res
        self.constants = constants
        self._ephem_factory = ephem_factory
        self._ephem = None
        self._states: Mapping[str, object] = {}
        self._world = None
        self._internal: dict[str, bool] = {}
        self._directions: dict[tuple[str, bytes], np.ndarray] = {}
        self.ctx = self._build_context()

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_ephem"] = None  # a copy loads its own ephemeris on first use
        return state

    # ---------------------------------------------------------------- set-up
    @property
    def ephem(self):
        """The ephemeris provider (loaded on first access)."""
        if self._ephem is None:
            self._ephem = self._ephem_factory()
        return self._ephem

    @property
    def ephemeris_loaded(self) -> bool:
        return self._ephem is not None

    def bind_world(self, world) -> None:
        """Spacecraft used as points (``Origin = Sat``) take their current state from
        ``world.spacecraft`` (call again whenever the executor's world object is replaced)."""
        self._world, self._states = world, {}

    def bind_states(self, states: Mapping[str, object]) -> None:
        """Like :meth:`bind_world` with a plain mapping name -> object with ``rv`` (used while the
        initial world is being built)."""
        self._world, self._states = None, states

    def spacecraft_state(self, name: str):
        """The bound state object (``.epoch``, ``.rv`` internal) of spacecraft ``name``, or None."""
        states = self._world.spacecraft if self._world is not None else self._states
        return states.get(name)

    def _build_context(self) -> FrameContext:
        res = self.res
        problems: list[Diagnostic] = []
        systems: dict[str, CoordinateSystemSpec] = {}
        points: dict[str, object] = {}

        def guarded(name: str, make):
            try:
                return make()
            except FrameError as exc:
                problems.append(Diagnostic("E105", str(exc), res.span(name)))
                return None

        for name in res.names_of("CoordinateSystem"):
            spec = guarded(name, lambda name=name: self._cs_spec(name))
            if spec is not None:
                systems[name] = spec
        for name in res.names_of("LibrationPoint"):
            v = res.values[name]
            spec = guarded(name, lambda name=name, v=v: LibrationPointSpec(
                name, str(v.get("Primary") or "Sun"), str(v.get("Secondary") or "Earth"), str(v.get("Point") or "L1")))
            if spec is not None:
                points[name] = spec
        for name in res.names_of("Barycenter"):
            bodies = tuple(str(b) for b in (res.values[name].get("BodyNames") or ()))
            spec = guarded(name, lambda name=name, bodies=bodies: BarycenterSpec(name, bodies))
            if spec is not None:
                points[name] = spec
        spacecraft = {}
        for name in res.names_of("Spacecraft"):
            points[name] = SpacecraftPointSpec(name)
            spacecraft[name] = _SpacecraftPoint(self, name)
        if problems:
            raise ScriptError(problems)
        mu = {b: c["mu"] for b, c in self.constants.items()}
        return FrameContext(ephem=_LazyEphemeris(self), points=points, systems=systems, mu=mu,
                            spacecraft=spacecraft)

    def _cs_spec(self, name: str) -> CoordinateSystemSpec:
        v = self.res.values[name]
        assigned = self.res.spans.get(name, {})
        axes_given = any(k in assigned for k in ("XAxis", "YAxis", "ZAxis"))
        # GMAT's defaults XAxis = R, ZAxis = N apply only when no axis is given
        x, y, z = ((str(v.get("XAxis") or ""), str(v.get("YAxis") or ""), str(v.get("ZAxis") or ""))
                   if axes_given else ("R", "", "N"))
        return CoordinateSystemSpec(name, origin=str(v.get("Origin") or "Earth"), axes=str(v.get("Axes") or "MJ2000Eq"),
                                    primary=str(v.get("Primary") or "Earth"),
                                    secondary=str(v.get("Secondary") or "Luna"), x_axis=x, y_axis=y, z_axis=z)

    # ---------------------------------------------------------------- coordinate systems
    def spec(self, cs: str) -> CoordinateSystemSpec:
        """The :class:`CoordinateSystemSpec` of a coordinate system name."""
        try:
            return self.ctx.system(cs)
        except FrameError as exc:
            raise RunError("R101", str(exc)) from exc

    def _cs(self, cs: str) -> tuple[str, str]:
        """(origin, axes) of a coordinate system name."""
        s = self.spec(cs)
        return s.origin, s.axes

    def is_body(self, name: str) -> bool:
        return name in self.constants

    def is_internal(self, cs: str) -> bool:
        """True when the name ``cs`` resolves to the internal frame's own spec (a transformation
        between them is the identity, so states are read and set as they are)."""
        known = self._internal.get(cs)
        if known is None:
            try:
                known = self.ctx.system(cs) == self.ctx.system(EARTH_FRAME)
            except FrameError:
                return False
            self._internal[cs] = known
        return known

    def origin_mu(self, cs: str) -> float:
        """μ (km³/s²) of the origin of ``cs``; ValueError unless the origin is a celestial body."""
        origin = self.spec(cs).origin
        if not self.is_body(origin):
            kind = self.res.type_of(origin) if origin in self.res.checked.objects else "point"
            raise ValueError(f"coordinate system {cs} has origin {origin} (a {kind}), which has no gravitational "
                             "parameter: Keplerian elements (and INC, RAAN, AOP in it) need a celestial-body origin; "
                             "give X, Y, Z, VX, VY, VZ")
        return self.constants[origin]["mu"]

    def _origin_state(self, origin: str, t) -> np.ndarray:
        """State (k,6) of a point (body, LibrationPoint, Barycenter, spacecraft) relative to Earth, ICRF axes."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if origin == "Earth":
            return np.zeros((t.size, 6))
        try:
            return point_state(self.ctx, origin, t, "Earth")
        except FrameError as exc:
            raise RunError("R101", str(exc)) from exc

    def _transform(self, rv, t, a: str, b: str) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        if np.ndim(rv) == 1 and t.ndim == 1 and t.size == 1:
            t = t[0]
        try:
            return transform(rv, t, a, b, self.ctx)
        except FrameError as exc:
            raise RunError("R101", f"converting a state from {a} to {b}: {exc}") from exc

    def from_internal(self, rv: np.ndarray, t, cs: str) -> np.ndarray:
        """Internal (k,6) or (6,) -> coordinate system ``cs`` (same shape)."""
        return self._transform(rv, t, EARTH_FRAME, cs)

    def to_internal(self, rv: np.ndarray, t, cs: str) -> np.ndarray:
        """Coordinate system ``cs`` -> internal (same shape)."""
        return self._transform(rv, t, cs, EARTH_FRAME)

    def relative_to_body(self, rv: np.ndarray, t, body: str) -> np.ndarray:
        """Internal states (k,6) -> states relative to the point ``body`` in ICRF axes (k,6) (what
        body-dependent parameters and Local burn axes use)."""
        rv2 = np.atleast_2d(rv)
        if body == "Earth":
            return rv2
        return rv2 - self._origin_state(body, t)

    def body_fixed(self, rv: np.ndarray, t, body: str) -> np.ndarray:
        """Internal states (k,6) -> states relative to ``body`` in its BodyFixed axes (k,6)."""
        rel = self.relative_to_body(rv, t, body)
        spec = CoordinateSystemSpec(f"{body}Fixed", origin=body, axes="BodyFixed")
        try:
            R, Rd = axes_rotation(spec, np.broadcast_to(np.asarray(t, dtype=float), (rel.shape[0],)), self.ctx)
        except FrameError as exc:
            raise RunError("R101", str(exc)) from exc
        r = np.einsum("kij,kj->ki", R, rel[:, :3])
        v = np.einsum("kij,kj->ki", R, rel[:, 3:]) + np.einsum("kij,kj->ki", Rd, rel[:, :3])
        return np.concatenate([r, v], axis=1)

    # ---------------------------------------------------------------- directions
    def has_inertial_axes(self, cs: str) -> bool:
        """True when the axes of ``cs`` do not rotate (MJ2000Eq, ICRF, MJ2000Ec, BodyInertial)."""
        return self.spec(cs).axes in INERTIAL_AXES

    def vector_to_internal(self, vec, t, cs: str) -> np.ndarray:
        """Components (3,) or (k,3) of a free vector (ΔV, thrust direction) in the axes of ``cs``
        -> internal (ICRF) components, same shape. Rotation only: no origin shift, no ω×r term."""
        v = np.atleast_2d(np.asarray(vec, dtype=float))
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        if tt.size == 1 and v.shape[0] > 1:
            tt = np.full(v.shape[0], tt[0])
        try:
            R, _ = axes_rotation(self.spec(cs), tt, self.ctx)
        except FrameError as exc:
            raise RunError("R101", f"axes of {cs}: {exc}") from exc
        k = max(v.shape[0], tt.size)
        out = _rotated(np.broadcast_to(R, (k, 3, 3)), np.broadcast_to(v, (k, 3)))
        return out[0] if np.ndim(vec) == 1 else out

    def inertial_thrust_direction(self, direction, t: float, cs: str) -> np.ndarray:
        """A finite-burn thrust direction (3,) given in the axes of ``cs`` -> MJ2000Eq components.

        Only for axes that do not rotate (:data:`INERTIAL_AXES`): the propagator then keeps the
        direction fixed in inertial space, exactly as the script means. Rotating axes
        (ObjectReferenced, BodyFixed) would need the rotation along the arc: RunError R313.
        """
        axes = self.spec(cs).axes
        if axes not in INERTIAL_AXES:
            raise RunError("R313", f"thrust directions in coordinate system {cs} ({axes} axes, which "
                                   "rotate) are not supported; use Local axes (VNB/LVLH) or non-rotating axes")
        d = np.asarray(direction, dtype=float).reshape(3)
        if axes not in _CONSTANT_AXES:
            return self.vector_to_internal(d, t, cs)
        # constant rotation: the same direction gives the same components at any epoch (a solver
        # pass sets the same directions again and again)
        key = (cs, d.tobytes())
        out = self._directions.get(key)
        if out is None:
            if len(self._directions) >= 4096:
                self._directions.clear()
            out = self._directions[key] = self.vector_to_internal(d, t, cs)
        return out.copy()


__all__ = ["EARTH_FRAME", "INERTIAL_AXES", "FrameService"]
