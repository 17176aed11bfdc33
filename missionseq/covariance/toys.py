"""Closed-form black boxes for tests, benchmarks and documentation examples.

All are top-level dataclasses, hence picklable for the parallel executors, and deterministic.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from missionseq.covariance.samples import SampleOutcome


@dataclass(frozen=True)
class LinearMap:
    """``u = M x + c``; output covariance ``M P M^T`` exactly."""

    M: tuple[tuple[float, ...], ...]
    c: tuple[float, ...] | None = None

    def __call__(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        u = np.asarray(self.M, dtype=float) @ x
        return u if self.c is None else u + np.asarray(self.c, dtype=float)


@dataclass(frozen=True)
class QuadraticForm:
    """``u = x^T A x`` (scalar output); ``E[u] = tr(A P) + m^T A m`` for any distribution with
    mean ``m`` and covariance ``P``; for a normal input ``Var[u] = 2 tr(A P A P) + 4 m^T A P A m``
    (``A`` symmetric)."""

    A: tuple[tuple[float, ...], ...]

    def __call__(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        A = np.asarray(self.A, dtype=float)
        return np.array([x @ A @ x])


@dataclass(frozen=True)
class PolarToCartesian:
    """``(r, theta) -> (r cos theta, r sin theta)``: the classic nonlinear UT test."""

    def __call__(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array([x[0] * np.cos(x[1]), x[0] * np.sin(x[1])])


@dataclass(frozen=True)
class BusyPlanner:
    """A CPU-bound stand-in for a maneuver planner.

    Runs ``iterations`` steps of a damped fixed-point iteration ``y <- y - 0.5 (tanh(y) + y/4 - x)``
    (pure Python loop over small numpy operations; about 2.5 us per step), returning the 6-vector
    ``y`` (or the first ``min(L, 6)`` components). Fails (``success=False``) when
    ``x[0] > fail_above``. ``setup_log``: a file to which ``setup()`` appends this process's id,
    so a test can count setups per process.
    """

    iterations: int = 800
    fail_above: float = float("inf")
    setup_log: str | None = None
    _state: dict = field(default_factory=dict, compare=False, repr=False, hash=False)

    def setup(self) -> None:
        if self._state.get("pid") == os.getpid():
            return
        if self.setup_log is not None:
            with Path(self.setup_log).open("a") as fh:
                fh.write(f"{os.getpid()}\n")
        self._state["pid"] = os.getpid()

    def __call__(self, x: NDArray[np.float64]) -> SampleOutcome:
        y = np.zeros_like(x)
        for _ in range(self.iterations):
            y = y - 0.5 * (np.tanh(y) + 0.25 * y - x)
        ok = not (x[0] > self.fail_above)
        return SampleOutcome(y, success=ok, status="converged" if ok else "did not converge", iterations=self.iterations)


def trivial(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The cheapest black box (for measuring execution overhead): returns ``x``."""
    return x
