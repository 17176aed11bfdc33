"""Force-model description (what GMAT's ForceModel resource holds) and its assembly into the
flat ``model`` tuple the compiled right-hand side reads (:mod:`missionseq.kernels.rhs`)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, Sequence

import numpy as np

from missionseq.ephem.constants import BodyConstants, body_constants
from missionseq.dynamics.thrust import ThrustSpec
from missionseq.kernels import rhs as _rhs

__all__ = ["ForceModelSpec", "ChebTableLike", "build_model", "thrust_table"]


class ChebTableLike(Protocol):
    """What the propagator needs of ``missionseq.ephem.ChebTable`` (see the dynamics contracts)."""

    bodies: tuple[str, ...]
    center: str
    t0: float
    seg_len: float
    coef: np.ndarray  # (nbody, nseg, 3, ncoef) km


@dataclass(frozen=True)
class ForceModelSpec:
    """A force model.

    Attributes
    ----------
    central_body : str
        Origin of integration (GMAT CentralBody), e.g. 'Earth'.
    point_masses : tuple of str
        Third bodies (GMAT PointMasses) other than the central body, with indirect terms.
    constants : dict
        Per-body :class:`missionseq.ephem.constants.BodyConstants` overriding GMAT's defaults
        (:data:`missionseq.ephem.constants.GMAT_BODY_CONSTANTS`).
    impact_check : bool
        Stop with an impact error when a spacecraft is inside the central body or a point mass.
    error_control : str
        GMAT ErrorControl: 'RSSStep' (default), 'RSSState', 'LargestStep', 'LargestState', 'None'.
    gravity_fields, srp
        Reserved for spherical harmonics and SRP (their kernels are not wired yet: a non-empty
        value raises ``NotImplementedError`` when the model is built).
    """

    central_body: str = "Earth"
    point_masses: tuple[str, ...] = ()
    constants: dict[str, BodyConstants] = field(default_factory=dict)
    impact_check: bool = True
    error_control: str = "RSSStep"
    gravity_fields: tuple = ()
    srp: object | None = None

    def __post_init__(self) -> None:
        if self.central_body in self.point_masses:
            object.__setattr__(self, "point_masses",
                               tuple(b for b in self.point_masses if b != self.central_body))

    def _constants(self, body: str) -> BodyConstants:
        return self.constants[body] if body in self.constants else body_constants(body)

    def mu(self, body: str) -> float:
        """GM of ``body``, km^3/s^2 (GMAT's default unless overridden in :attr:`constants`)."""
        return self._constants(body).mu

    def radius(self, body: str) -> float:
        """Equatorial radius of ``body``, km (GMAT's default unless overridden)."""
        return self._constants(body).equatorial_radius

    @property
    def bodies(self) -> tuple[str, ...]:
        """The central body followed by the point masses."""
        return (self.central_body, *self.point_masses)


def thrust_table(thrust: Sequence[Sequence[ThrustSpec] | None] | None, nsc: int,
                 table_bodies: Sequence[str], central: str) -> np.ndarray:
    """Kernel thruster table (nthr, NTHR) for the active thrusters of ``nsc`` spacecraft."""
    rows = []
    if thrust is not None:
        if len(thrust) != nsc:
            raise ValueError(f"thrust must list {nsc} entries (one per spacecraft), got {len(thrust)}")
        for sc, lst in enumerate(thrust):
            for th in lst or ():
                row = np.zeros(_rhs.NTHR)
                row[_rhs.T_SC] = sc
                row[_rhs.T_AXES] = th.axes_code
                row[_rhs.T_DIR:_rhs.T_DIR + 3] = th.unit_direction()
                row[_rhs.T_F] = th.applied_thrust_n
                row[_rhs.T_MDOT] = th.mass_flow
                if th.origin is None or th.origin == central:
                    row[_rhs.T_ORIGIN] = -1
                else:
                    if th.origin not in table_bodies:
                        raise ValueError(f"thrust origin {th.origin!r} is not a body of the force model")
                    row[_rhs.T_ORIGIN] = list(table_bodies).index(th.origin)
                rows.append(row)
    if not rows:
        return np.zeros((0, _rhs.NTHR))
    return np.ascontiguousarray(np.array(rows))


def build_model(spec: ForceModelSpec, table: ChebTableLike | None,
                thr: np.ndarray | None = None) -> tuple:
    """Assemble the kernel ``model`` tuple for ``spec`` with ephemeris ``table``.

    ``table`` must hold every point mass relative to the central body (it may be None when there
    are no point masses). ``thr`` is a thruster table from :func:`thrust_table`.
    """
    if spec.gravity_fields:
        raise NotImplementedError("spherical-harmonic gravity is not wired into the propagator yet")
    if spec.srp is not None:
        raise NotImplementedError("solar radiation pressure is not wired into the propagator yet")
    npm = len(spec.point_masses)
    if npm:
        if table is None:
            raise ValueError("point masses need an ephemeris table")
        if table.center != spec.central_body:
            raise ValueError(f"ephemeris table centred on {table.center}, force model on {spec.central_body}")
        tab_bodies = list(table.bodies)
        missing = [b for b in spec.point_masses if b not in tab_bodies]
        if missing:
            raise ValueError(f"ephemeris table lacks {missing}")
        cheb = np.ascontiguousarray(table.coef, dtype=np.float64)
        t0, seg = float(table.t0), float(table.seg_len)
        pm_tab = np.array([tab_bodies.index(b) for b in spec.point_masses], dtype=np.int64)
    else:
        cheb = np.zeros((0, 1, 3, 1))
        t0, seg = 0.0, 1.0
        pm_tab = np.zeros(0, dtype=np.int64)
    nb = cheb.shape[0]
    pm_mu = np.array([spec.mu(b) for b in spec.point_masses], dtype=np.float64)
    if spec.impact_check:
        rad_c = spec.radius(spec.central_body)
        pm_rad = np.array([spec.radius(b) for b in spec.point_masses], dtype=np.float64)
    else:
        rad_c = 0.0
        pm_rad = np.zeros(npm)
    if thr is None:
        thr = np.zeros((0, _rhs.NTHR))
    return (float(spec.mu(spec.central_body)), float(rad_c), pm_mu, pm_tab, pm_rad, cheb, t0, seg,
            np.ascontiguousarray(thr, dtype=np.float64), np.zeros((max(nb, 1), 3)),
            np.zeros((max(nb, 1), 3)), np.zeros(_rhs.NWORK))
