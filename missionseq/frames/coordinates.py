"""Coordinate systems, calculated points and state transformations (GMAT semantics).

A coordinate system is an origin (a point) and axes. Points are celestial bodies (served by the
ephemeris provider), ``Barycenter`` and ``LibrationPoint`` resources, or spacecraft (whose
state the caller supplies). Internally every state is carried in ICRF axes, which this project
treats as GMAT's MJ2000Eq (the DE ephemeris axes, as GMAT reads DE files without a frame bias).

``transform(state, t, from_cs, to_cs, ctx)`` converts ``(6,)`` or ``(k, 6)`` states with exact
kinematics: ``v_axes = R v_icrf + Rdot r_icrf``, so rotating frames include the ``omega x r``
term, and the origin shift carries the origin's velocity.

GMAT details reproduced (sources in nasa/GMAT ``src/base``):

* ``ObjectReferencedAxes.cpp``: r, v of the secondary relative to the primary, ``n = r x v``;
  two of X/Y/Z chosen among ``R, V, N, -R, -V, -N``, the third completes a right-handed set;
  GMAT takes the relative acceleration as zero in the axis rates (``FrameContext``'s
  ``object_referenced_acceleration=True`` uses the ephemeris acceleration instead).
* ``MJ2000EcAxes.cpp``: a constant rotation with cos/sin of the obliquity 23.43929111 deg
  (0.917482062076895741 / 0.397777155914121383).
* ``LibrationPoint.cpp``: the CR3BP collinear quintics solved by Newton for gamma (1e-8) from the
  instantaneous primary->secondary geometry with mass ratio mu2/(mu1+mu2) (GMAT's GM values),
  positions measured from the primary along the rotating axes (x along r, z along r x v),
  velocity ``Rdot p + R (r.v/|r|) p/|r|`` (pulsating frame), relative acceleration included.
* ``Barycenter.cpp``: GM-weighted mean of the bodies' states.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Callable, Literal, Mapping, Protocol, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionseq.frames.bodies import GMAT_BODIES
from missionseq.frames.errors import FrameError
from missionseq.frames.orientation import (
    earth_fixed_rotation,
    iau_body_rotation,
    iau_rotation_from_angles,
    moon_fixed_rotation,
    moon_iau2009_angles,
)

__all__ = [
    "EphemerisProvider",
    "CoordinateSystemSpec",
    "LibrationPointSpec",
    "BarycenterSpec",
    "SpacecraftPointSpec",
    "FrameContext",
    "default_coordinate_systems",
    "transform",
    "axes_rotation",
    "point_state",
    "libration_point_gamma",
    "MJ2000EC_ROTATION",
    "EPHEMERIS_POINTS",
]

Axes = Literal["MJ2000Eq", "MJ2000Ec", "ICRF", "ObjectReferenced", "BodyFixed", "BodyInertial"]
AXES_TYPES = ("MJ2000Eq", "MJ2000Ec", "ICRF", "ObjectReferenced", "BodyFixed", "BodyInertial")
AXIS_CHOICES = ("R", "V", "N", "-R", "-V", "-N", "")

_C_EC, _S_EC = 0.917482062076895741, 0.397777155914121383
#: ICRF/MJ2000Eq -> MJ2000Ec (r_ec = M @ r_eq); GMAT's matrix, obliquity 23.43929111 deg.
MJ2000EC_ROTATION = np.array([[1.0, 0.0, 0.0], [0.0, _C_EC, _S_EC], [0.0, -_S_EC, _C_EC]])

#: Points the ephemeris provider serves directly (GMAT built-ins).
EPHEMERIS_POINTS = tuple(GMAT_BODIES) + ("SolarSystemBarycenter", "EarthMoonBarycenter")


class EphemerisProvider(Protocol):
    """What the frames need from an ephemeris (``missionseq.ephem.DE421Ephemeris`` provides it)."""

    def posvel(self, body: str, center: str, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Position (km) and velocity (km/s) of ``body`` relative to ``center``, ICRF axes."""
        ...


@dataclass(frozen=True)
class CoordinateSystemSpec:
    """A GMAT ``CoordinateSystem`` resource (defaults are GMAT's).

    Attributes
    ----------
    name : resource name.
    origin : point name (celestial body, Barycenter, LibrationPoint, spacecraft).
    axes : 'MJ2000Eq', 'MJ2000Ec', 'ICRF' (= MJ2000Eq here), 'ObjectReferenced', 'BodyFixed'
        (origin must be a celestial body), 'BodyInertial' (celestial body origin).
    primary, secondary : points defining ObjectReferenced axes.
    x_axis, y_axis, z_axis : 'R', 'V', 'N', '-R', '-V', '-N' or '' (exactly two non-empty).
    """

    name: str
    origin: str = "Earth"
    axes: str = "MJ2000Eq"
    primary: str = "Earth"
    secondary: str = "Luna"
    x_axis: str = "R"
    y_axis: str = ""
    z_axis: str = "N"

    def __post_init__(self) -> None:
        if self.axes not in AXES_TYPES:
            raise FrameError(f"coordinate system {self.name!r}: unknown Axes {self.axes!r}; "
                             f"expected one of {', '.join(AXES_TYPES)}")
        if self.axes == "ObjectReferenced":
            choices = [a.upper() for a in (self.x_axis, self.y_axis, self.z_axis)]
            for a in choices:
                if a not in AXIS_CHOICES:
                    raise FrameError(f"coordinate system {self.name!r}: axis {a!r} is not one of R, V, N, -R, -V, -N")
            used = [a for a in choices if a]
            if len(used) != 2:
                raise FrameError(f"coordinate system {self.name!r}: ObjectReferenced axes need exactly two of "
                                 f"XAxis/YAxis/ZAxis (got {len(used)})")
            if used[0].lstrip("-") == used[1].lstrip("-"):
                raise FrameError(f"coordinate system {self.name!r}: axes {used[0]} and {used[1]} are not orthogonal")
            if self.primary == self.secondary:
                raise FrameError(f"coordinate system {self.name!r}: Primary and Secondary must differ")


@dataclass(frozen=True)
class LibrationPointSpec:
    """A GMAT ``LibrationPoint``: ``point`` in L1..L5 of the ``primary``/``secondary`` pair
    (celestial bodies or Barycenters)."""

    name: str
    primary: str = "Sun"
    secondary: str = "Earth"
    point: str = "L1"

    def __post_init__(self) -> None:
        if self.point not in ("L1", "L2", "L3", "L4", "L5"):
            raise FrameError(f"LibrationPoint {self.name!r}: Point must be L1..L5, got {self.point!r}")
        if self.primary == self.secondary:
            raise FrameError(f"LibrationPoint {self.name!r}: Primary and Secondary must differ")
        if "SolarSystemBarycenter" in (self.primary, self.secondary):
            raise FrameError(f"LibrationPoint {self.name!r}: SolarSystemBarycenter cannot be Primary or Secondary")


@dataclass(frozen=True)
class BarycenterSpec:
    """A GMAT ``Barycenter``: GM-weighted centre of ``bodies`` (celestial bodies)."""

    name: str
    bodies: tuple[str, ...] = ("Earth", "Luna")

    def __post_init__(self) -> None:
        if len(self.bodies) == 0:
            raise FrameError(f"Barycenter {self.name!r}: BodyNames is empty")


@dataclass(frozen=True)
class SpacecraftPointSpec:
    """A spacecraft used as a point; its state comes from ``FrameContext.spacecraft[name]``."""

    name: str


PointSpec = Union[LibrationPointSpec, BarycenterSpec, SpacecraftPointSpec]
#: ``f(t (k,)) -> (center body name, states (k, 6) ICRF relative to that body)``
SpacecraftStateFn = Callable[[NDArray[np.float64]], tuple[str, NDArray[np.float64]]]


def default_coordinate_systems() -> dict[str, CoordinateSystemSpec]:
    """The coordinate systems GMAT creates by default.

    ``EarthICRF`` has ICRF axes, identical to MJ2000Eq in this project (GMAT distinguishes them by
    the ~23 mas frame bias of FK5 vs ICRF; DE axes are ICRF and are used as MJ2000Eq).
    """
    return dict(_DEFAULT_SYSTEMS)


#: The specs behind :func:`default_coordinate_systems`, built once (they are frozen; resolving a
#: name is on the path of every parameter read and used to build four new specs each time).
_DEFAULT_SYSTEMS: Mapping[str, CoordinateSystemSpec] = MappingProxyType({
    "EarthMJ2000Eq": CoordinateSystemSpec("EarthMJ2000Eq", "Earth", "MJ2000Eq"),
    "EarthMJ2000Ec": CoordinateSystemSpec("EarthMJ2000Ec", "Earth", "MJ2000Ec"),
    "EarthFixed": CoordinateSystemSpec("EarthFixed", "Earth", "BodyFixed"),
    "EarthICRF": CoordinateSystemSpec("EarthICRF", "Earth", "ICRF"),
})


@dataclass(frozen=True)
class FrameContext:
    """Everything a transformation needs, passed explicitly.

    Attributes
    ----------
    ephem : EphemerisProvider.
    points : user points (LibrationPoint, Barycenter, spacecraft) by name.
    systems : coordinate systems by name (GMAT's defaults are added unless given).
    mu : GM by body name (km^3/s^2), GMAT defaults.
    librations : provider of DE lunar librations for Luna BodyFixed (model 'DE'); if None the
        ephemeris provider is used when it has a ``librations`` method.
    moon_model : 'DE' (GMAT default, principal axes) or 'IAU2009'.
    spacecraft : state functions of spacecraft used as points.
    object_referenced_acceleration : include the relative acceleration (central difference of
        the ephemeris velocity) in ObjectReferenced axis rates; GMAT uses zero (default False).
    """

    ephem: EphemerisProvider
    points: Mapping[str, PointSpec] = field(default_factory=dict)
    systems: Mapping[str, CoordinateSystemSpec] = field(default_factory=dict)
    mu: Mapping[str, float] = field(default_factory=lambda: {k: v.mu for k, v in GMAT_BODIES.items()})
    librations: object | None = None
    moon_model: Literal["DE", "IAU2009"] = "DE"
    spacecraft: Mapping[str, SpacecraftStateFn] = field(default_factory=dict)
    object_referenced_acceleration: bool = False

    def system(self, cs: str | CoordinateSystemSpec) -> CoordinateSystemSpec:
        """Resolve a coordinate system by name (user systems first, then GMAT defaults)."""
        if isinstance(cs, CoordinateSystemSpec):
            return cs
        if cs in self.systems:
            return self.systems[cs]
        spec = _DEFAULT_SYSTEMS.get(cs)
        if spec is not None:
            return spec
        raise FrameError(f"unknown coordinate system {cs!r}")

    def is_body(self, name: str) -> bool:
        return name in GMAT_BODIES or (name not in self.points and name in self.mu)

    def point_mu(self, name: str) -> float:
        """GM of a body or of a Barycenter (sum of its bodies), km^3/s^2."""
        spec = self.points.get(name)
        if isinstance(spec, BarycenterSpec):
            return float(sum(self.point_mu(b) for b in spec.bodies))
        if name in self.mu:
            return float(self.mu[name])
        raise FrameError(f"{name!r} has no gravitational parameter (needed as a Barycenter or LibrationPoint body)")


# ----------------------------------------------------------------------------- points
def _eph_state(ctx: FrameContext, body: str, center: str, t: NDArray[np.float64]) -> NDArray[np.float64]:
    r, v = ctx.ephem.posvel(body, center, t)
    return np.concatenate([np.reshape(r, (-1, 3)), np.reshape(v, (-1, 3))], axis=1) * np.ones((t.size, 1))


def _base_body(ctx: FrameContext, name: str) -> str:
    spec = ctx.points.get(name)
    if isinstance(spec, BarycenterSpec):
        return _base_body(ctx, spec.bodies[0])
    if isinstance(spec, LibrationPointSpec):
        return _base_body(ctx, spec.primary)
    if isinstance(spec, SpacecraftPointSpec):
        return "Earth"
    return name


def point_state(ctx: FrameContext, name: str, t: ArrayLike, center: str) -> NDArray[np.float64]:
    """ICRF state ``(k, 6)`` of point ``name`` relative to the point ``center`` at TDB ``t`` ``(k,)``."""
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    if name == center:
        return np.zeros((tt.size, 6))
    if center not in EPHEMERIS_POINTS:
        base = _base_body(ctx, center)
        return point_state(ctx, name, tt, base) - point_state(ctx, center, tt, base)
    spec = ctx.points.get(name)
    if spec is None:
        if name in EPHEMERIS_POINTS:
            return _eph_state(ctx, name, center, tt)
        raise FrameError(f"unknown point {name!r}")
    if isinstance(spec, BarycenterSpec):
        mus = np.array([ctx.point_mu(b) for b in spec.bodies])
        states = np.stack([point_state(ctx, b, tt, center) for b in spec.bodies])
        return np.tensordot(mus / mus.sum(), states, axes=1)
    if isinstance(spec, LibrationPointSpec):
        p = point_state(ctx, spec.primary, tt, center)
        rel = point_state(ctx, spec.secondary, tt, spec.primary)
        acc = _relative_acceleration(ctx, spec.secondary, spec.primary, tt)
        mu_star = ctx.point_mu(spec.secondary) / (ctx.point_mu(spec.primary) + ctx.point_mu(spec.secondary))
        return p + _libration_offset(rel, acc, mu_star, spec.point)
    if isinstance(spec, SpacecraftPointSpec):
        if name not in ctx.spacecraft:
            raise FrameError(f"no state is available for spacecraft {name!r} used as a point")
        c0, st = ctx.spacecraft[name](tt)
        return np.reshape(st, (-1, 6)) + point_state(ctx, c0, tt, center)
    raise FrameError(f"unsupported point specification for {name!r}")


def _relative_acceleration(ctx: FrameContext, a: str, b: str, t: NDArray[np.float64],
                           h: float = 60.0) -> NDArray[np.float64]:
    """Acceleration of ``a`` relative to ``b`` (km/s^2) by a central difference of velocities."""
    vp = point_state(ctx, a, t + h, b)[:, 3:]
    vm = point_state(ctx, a, t - h, b)[:, 3:]
    return (vp - vm) / (2.0 * h)


def libration_point_gamma(mu_star: float, point: str, tol: float = 1e-8, max_iter: int = 2000) -> float:
    """GMAT's gamma for L1/L2 (distance from the secondary) or L3 (distance from the primary),
    in units of the primary-secondary distance (Newton on the CR3BP quintic, as LibrationPoint.cpp)."""
    m = mu_star
    g = 1.0 if point == "L3" else (m / (3.0 * (1.0 - m))) ** (1.0 / 3.0)
    for _ in range(max_iter):
        if point == "L1":
            F = g**5 - (3 - m) * g**4 + (3 - 2 * m) * g**3 - m * g**2 + 2 * m * g - m
            dF = 5 * g**4 - 4 * (3 - m) * g**3 + 3 * (3 - 2 * m) * g**2 - 2 * m * g + 2 * m
        elif point == "L2":
            F = g**5 + (3 - m) * g**4 + (3 - 2 * m) * g**3 - m * g**2 - 2 * m * g - m
            dF = 5 * g**4 + 4 * (3 - m) * g**3 + 3 * (3 - 2 * m) * g**2 - 2 * m * g - 2 * m
        elif point == "L3":
            F = g**5 + (2 + m) * g**4 + (1 + 2 * m) * g**3 - (1 - m) * g**2 - 2 * (1 - m) * g - (1 - m)
            dF = 5 * g**4 + 4 * (2 + m) * g**3 + 3 * (1 + 2 * m) * g**2 - 2 * (1 - m) * g - 2 * (1 - m)
        else:
            raise FrameError(f"gamma is defined for L1, L2, L3 only, not {point!r}")
        step = F / dF
        g -= step
        if abs(step) <= tol:
            return g
    raise FrameError(f"libration point {point} gamma did not converge")


def _libration_offset(rel: NDArray[np.float64], acc: NDArray[np.float64], mu_star: float,
                      point: str) -> NDArray[np.float64]:
    """State of the libration point relative to the primary (GMAT LibrationPoint::GetMJ2000State)."""
    if point in ("L1", "L2", "L3"):
        g = libration_point_gamma(mu_star, point)
        x, y = {"L1": (1.0 - g, 0.0), "L2": (1.0 + g, 0.0), "L3": (-g, 0.0)}[point]
    else:
        x, y = 0.5, (np.sqrt(3.0) / 2.0) * (1.0 if point == "L4" else -1.0)
    r, v = rel[:, :3], rel[:, 3:]
    R, Rd = _triad_rates(r, v, acc)  # rows = x, y, z unit vectors
    rmag = np.linalg.norm(r, axis=1)
    if np.any(rmag <= 1e-9):
        raise FrameError("libration point undefined: primary and secondary are too close together")
    p = np.array([x, y, 0.0])
    ri = rmag[:, None] * p
    vi = (np.einsum("ij,ij->i", v, r) / rmag)[:, None] * p
    pos = np.einsum("kji,kj->ki", R, ri)
    vel = np.einsum("kji,kj->ki", Rd, ri) + np.einsum("kji,kj->ki", R, vi)
    return np.concatenate([pos, vel], axis=1)


# ----------------------------------------------------------------------------- axes
def _unit_and_rate(w: NDArray[np.float64], wdot: NDArray[np.float64]):
    n = np.linalg.norm(w, axis=1)[:, None]
    u = w / n
    return u, wdot / n - u * np.einsum("ij,ij->i", u, wdot)[:, None] / n


def _triad_rates(r, v, a):
    """Rows x = r^, z = (r x v)^, y = z x x and their time derivatives, (k,3,3) each."""
    x, xd = _unit_and_rate(r, v)
    z, zd = _unit_and_rate(np.cross(r, v), np.cross(r, a))
    y = np.cross(z, x)
    yd = np.cross(zd, x) + np.cross(z, xd)
    return np.stack([x, y, z], axis=1), np.stack([xd, yd, zd], axis=1)


def _object_referenced(cs: CoordinateSystemSpec, t: NDArray[np.float64], ctx: FrameContext):
    rel = point_state(ctx, cs.secondary, t, cs.primary)
    r, v = rel[:, :3], rel[:, 3:]
    if ctx.object_referenced_acceleration:
        a = _relative_acceleration(ctx, cs.secondary, cs.primary, t)
    else:
        a = np.zeros_like(r)
    for w in (r, v, np.cross(r, v)):
        if np.any(np.linalg.norm(w, axis=1) < 1e-9):
            raise FrameError(f"object referenced axis system {cs.name!r} is undefined: an axis is near zero length")
    dirs = {"R": _unit_and_rate(r, v), "V": _unit_and_rate(v, a), "N": _unit_and_rate(np.cross(r, v), np.cross(r, a))}

    def pick(spec: str):
        s = spec.upper()
        if not s:
            return None
        u, ud = dirs[s.lstrip("-")]
        return (-u, -ud) if s.startswith("-") else (u, ud)

    X, Y, Z = pick(cs.x_axis), pick(cs.y_axis), pick(cs.z_axis)
    if Z is None:
        Z = (np.cross(X[0], Y[0]), np.cross(X[1], Y[0]) + np.cross(X[0], Y[1]))
    elif Y is None:
        Y = (np.cross(Z[0], X[0]), np.cross(Z[1], X[0]) + np.cross(Z[0], X[1]))
    else:
        X = (np.cross(Y[0], Z[0]), np.cross(Y[1], Z[0]) + np.cross(Y[0], Z[1]))
    R = np.stack([X[0], Y[0], Z[0]], axis=1)
    Rd = np.stack([X[1], Y[1], Z[1]], axis=1)
    if np.any(np.abs(np.linalg.det(R) - 1.0) > 1e-6):
        raise FrameError(f"object referenced axis system {cs.name!r} is not right-handed orthonormal "
                         f"(XAxis={cs.x_axis!r}, YAxis={cs.y_axis!r}, ZAxis={cs.z_axis!r})")
    return R, Rd


def axes_rotation(cs: str | CoordinateSystemSpec, t: ArrayLike, ctx: FrameContext):
    """ICRF -> axes of ``cs``: ``(R, Rdot)`` each ``(k, 3, 3)`` at TDB epochs ``t`` ``(k,)``."""
    spec = ctx.system(cs)
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    k = tt.size
    if spec.axes in ("MJ2000Eq", "ICRF"):
        return np.broadcast_to(np.eye(3), (k, 3, 3)), np.zeros((k, 3, 3))
    if spec.axes == "MJ2000Ec":
        return np.broadcast_to(MJ2000EC_ROTATION, (k, 3, 3)), np.zeros((k, 3, 3))
    if spec.axes == "ObjectReferenced":
        return _object_referenced(spec, tt, ctx)
    body = spec.origin
    if not ctx.is_body(body):
        raise FrameError(f"coordinate system {spec.name!r}: {spec.axes} axes need a celestial body origin, "
                         f"not {body!r}")
    if spec.axes == "BodyFixed":
        if body == "Earth":
            return earth_fixed_rotation(tt)
        if body == "Luna":
            lib = ctx.librations if ctx.librations is not None else ctx.ephem
            return moon_fixed_rotation(tt, lib, ctx.moon_model)
        return iau_body_rotation(body, tt)
    # BodyInertial
    if body == "Earth":
        return np.broadcast_to(np.eye(3), (k, 3, 3)), np.zeros((k, 3, 3))
    if body == "Luna":
        ang, _ = moon_iau2009_angles(np.zeros(1))
        ang[:, 2] = 0.0
        R, _ = iau_rotation_from_angles(ang, np.zeros_like(ang))
        return np.broadcast_to(R[0], (k, 3, 3)), np.zeros((k, 3, 3))
    return iau_body_rotation(body, tt, at_epoch_only=True)


# ----------------------------------------------------------------------------- transform
def _prepare(state: ArrayLike, t: ArrayLike):
    s = np.asarray(state, dtype=float)
    scalar = s.ndim == 1 and np.ndim(t) == 0
    s = np.atleast_2d(s)
    if s.shape[1] != 6:
        raise ValueError(f"state must have shape (6,) or (k, 6), got {np.shape(state)}")
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    if tt.size == 1 and s.shape[0] > 1:
        tt = np.full(s.shape[0], tt[0])
    if s.shape[0] == 1 and tt.size > 1:
        s = np.repeat(s, tt.size, axis=0)
    if tt.size != s.shape[0]:
        raise ValueError(f"{s.shape[0]} states but {tt.size} epochs")
    return s, tt, scalar


def to_icrf(state: NDArray[np.float64], R: NDArray[np.float64], Rd: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inverse of ``from_icrf``: axes components -> ICRF components (same origin)."""
    r = np.einsum("kji,kj->ki", R, state[:, :3])
    v = np.einsum("kji,kj->ki", R, state[:, 3:] - np.einsum("kij,kj->ki", Rd, r))
    return np.concatenate([r, v], axis=1)


def from_icrf(state: NDArray[np.float64], R: NDArray[np.float64], Rd: NDArray[np.float64]) -> NDArray[np.float64]:
    """ICRF components -> axes components: ``r' = R r``, ``v' = R v + Rdot r``."""
    r = np.einsum("kij,kj->ki", R, state[:, :3])
    v = np.einsum("kij,kj->ki", R, state[:, 3:]) + np.einsum("kij,kj->ki", Rd, state[:, :3])
    return np.concatenate([r, v], axis=1)


def transform(state: ArrayLike, t: ArrayLike, from_cs: str | CoordinateSystemSpec,
              to_cs: str | CoordinateSystemSpec, ctx: FrameContext) -> NDArray[np.float64]:
    """Convert states between coordinate systems.

    Parameters
    ----------
    state : (6,) or (k, 6)
        Position (km) and velocity (km/s) in ``from_cs``.
    t : float or (k,)
        TDB seconds past J2000 (a scalar applies to every state; one state with k epochs is
        broadcast).
    from_cs, to_cs : str or CoordinateSystemSpec
        Names are resolved through ``ctx`` (user systems, then GMAT defaults).
    ctx : FrameContext

    Returns
    -------
    (6,) for one state at a scalar epoch, else (k, 6): the state in ``to_cs``.
    """
    s, tt, scalar = _prepare(state, t)
    a, b = ctx.system(from_cs), ctx.system(to_cs)
    if a == b:
        return s[0].copy() if scalar else s.copy()
    Ra, Rda = axes_rotation(a, tt, ctx)
    icrf = to_icrf(s, Ra, Rda)
    if a.origin != b.origin:
        icrf = icrf + point_state(ctx, a.origin, tt, b.origin)
    Rb, Rdb = axes_rotation(b, tt, ctx)
    out = from_icrf(icrf, Rb, Rdb)
    return out[0] if scalar else out


def origin_state(cs: str | CoordinateSystemSpec, t: ArrayLike, ctx: FrameContext,
                 center: str = "Earth") -> NDArray[np.float64]:
    """ICRF state ``(k, 6)`` of the origin of ``cs`` relative to ``center``."""
    return point_state(ctx, ctx.system(cs).origin, t, center)

