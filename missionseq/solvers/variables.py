"""Solver variables (what a ``Vary`` command declares) and GMAT's variable scaling.

GMAT (``src/base/command/Vary.cpp``, ``Vary::Execute``) hands the solver the *scaled* variable

    s = M * (x + A)

where ``x`` is the variable in the user's units, ``A`` the AdditiveScaleFactor and ``M`` the
MultiplicativeScaleFactor (GMAT stores ``msf = 1/M`` and divides by it). The perturbation and the
maximum step are scaled by ``M`` only, the bounds like the variable. The solver works entirely on
``s``; the variable is recovered as ``x = s / M - A``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from missionseq.solvers.errors import SolverError


@dataclass(frozen=True, slots=True)
class VarySpec:
    """One solver variable, in the user's units.

    Parameters
    ----------
    name : str
        Label used in messages and reports (e.g. ``"TOI.Element1"``).
    x0 : float
        Initial guess (user units). Must lie within ``[lower, upper]``.
    perturbation : float
        Finite-difference step (user units), non-zero. GMAT's default is ``1e-4``. A negative
        value perturbs in the opposite direction, as in GMAT.
    lower, upper : float
        Bounds (user units), ``lower < upper``. Steps are clamped to them.
    max_step : float
        Largest change of this variable in one correction (user units), ``> 0``. When a step
        exceeds it the *whole* step vector is scaled down uniformly.
    additive_scale : float
        GMAT's AdditiveScaleFactor ``A``.
    multiplicative_scale : float
        GMAT's MultiplicativeScaleFactor ``M`` (``> 0``). The solver sees ``M * (x + A)``.
    """

    name: str
    x0: float
    perturbation: float = 1e-4
    lower: float = -math.inf
    upper: float = math.inf
    max_step: float = math.inf
    additive_scale: float = 0.0
    multiplicative_scale: float = 1.0


@dataclass(frozen=True)
class ScaledVariables:
    """The variables of one solve, as arrays in the solver's scaled space.

    All arrays have shape ``(n,)``. Build with :func:`scale_variables`, which validates.
    """

    names: tuple[str, ...]
    multiplicative: np.ndarray
    additive: np.ndarray
    s0: np.ndarray
    perturbation: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    max_step: np.ndarray

    @property
    def n(self) -> int:
        """Number of variables."""
        return len(self.names)

    def to_user(self, s: np.ndarray) -> np.ndarray:
        """Scaled values ``s`` (n,) -> user units ``x = s / M - A`` (n,)."""
        return np.asarray(s, dtype=float) / self.multiplicative - self.additive

    def to_scaled(self, x: np.ndarray) -> np.ndarray:
        """User values ``x`` (n,) -> scaled ``s = M (x + A)`` (n,)."""
        return (np.asarray(x, dtype=float) + self.additive) * self.multiplicative

    def jacobian_to_scaled(self, jac_user):
        """d(.)/dx (m, n) -> d(.)/ds (m, n): each column divided by ``M`` (sparse stays sparse, CSC)."""
        if sp.issparse(jac_user):
            return sp.csc_matrix(jac_user @ sp.diags(1.0 / self.multiplicative), dtype=float)
        return np.asarray(jac_user, dtype=float) / self.multiplicative

    def jacobian_to_user(self, jac_scaled):
        """d(.)/ds (m, n) -> d(.)/dx (m, n): each column multiplied by ``M`` (sparse stays sparse, CSC)."""
        if sp.issparse(jac_scaled):
            return sp.csc_matrix(jac_scaled @ sp.diags(self.multiplicative), dtype=float)
        return np.asarray(jac_scaled, dtype=float) * self.multiplicative


def _check_variable(v: VarySpec) -> None:
    def bad(what: str) -> SolverError:
        return SolverError(f"variable '{v.name}': {what}", v.name)

    for label, value in (("initial value", v.x0), ("perturbation", v.perturbation),
                         ("AdditiveScaleFactor", v.additive_scale),
                         ("MultiplicativeScaleFactor", v.multiplicative_scale)):
        if not math.isfinite(value):
            raise bad(f"{label} must be finite (got {value!r})")
    if v.perturbation == 0.0:
        raise bad("perturbation must be non-zero")
    if not v.multiplicative_scale > 0.0:
        raise bad(f"MultiplicativeScaleFactor must be > 0 (got {v.multiplicative_scale!r})")
    if not v.max_step > 0.0:
        raise bad(f"MaxStep must be > 0 (got {v.max_step!r})")
    if math.isnan(v.lower) or math.isnan(v.upper) or not v.lower < v.upper:
        raise bad(f"Lower ({v.lower!r}) must be less than Upper ({v.upper!r})")
    if not v.lower <= v.x0 <= v.upper:
        raise bad(f"initial value {v.x0!r} is outside its bounds [{v.lower!r}, {v.upper!r}]")


def scale_variables(variables: Sequence[VarySpec]) -> ScaledVariables:
    """Validate ``variables`` and convert them to the solver's scaled space.

    Raises
    ------
    SolverError
        No variables, a duplicate name, or a variable with invalid settings (the message names it).
    """
    variables = tuple(variables)
    if not variables:
        raise SolverError("a solver needs at least one variable (Vary)")
    seen: set[str] = set()
    for v in variables:
        if not isinstance(v, VarySpec):
            raise SolverError(f"expected VarySpec, got {type(v).__name__}")
        if v.name in seen:
            raise SolverError(f"variable '{v.name}' is varied twice", v.name)
        seen.add(v.name)
        _check_variable(v)
    m = np.array([v.multiplicative_scale for v in variables], dtype=float)
    a = np.array([v.additive_scale for v in variables], dtype=float)
    with np.errstate(invalid="ignore"):  # inf + a stays inf
        lower = (np.array([v.lower for v in variables]) + a) * m
        upper = (np.array([v.upper for v in variables]) + a) * m
    return ScaledVariables(
        names=tuple(v.name for v in variables),
        multiplicative=m,
        additive=a,
        s0=(np.array([v.x0 for v in variables], dtype=float) + a) * m,
        perturbation=np.array([v.perturbation for v in variables], dtype=float) * m,
        lower=lower,
        upper=upper,
        max_step=np.array([v.max_step for v in variables], dtype=float) * m,
    )
