"""What a black box returns for one input, and what is recorded about it.

The function ``f`` analysed by the covariance methods maps an input vector ``x`` (shape ``(L,)``)
to an output vector. It may return

* an array-like of shape ``(m,)``: success if every value is finite;
* a :class:`SampleOutcome`: the planner's own verdict (``success``, ``status``, ``iterations``);

or raise an exception. Failures are never fatal: :func:`evaluate_sample` turns each of them into a
:class:`SampleRecord` with ``success=False`` and a status saying why.

An ``f`` may also define ``setup()`` (called once per worker process before its first sample, and
once per :func:`~missionseq.covariance.execution.run_samples` call when run serially; it must be
idempotent) and ``fingerprint() -> str`` (a stable identity used to refuse resuming a different run).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class SampleOutcome:
    """A structured result of one black-box call.

    Attributes
    ----------
    outputs : array_like, shape (m,)
        Output vector (may be meaningless when ``success`` is False).
    success : bool
        Whether the planner converged.
    status : str
        Short reason, e.g. ``"converged"`` or ``"max iterations"``.
    iterations : int or None
        Solver iterations, if known.
    """

    outputs: ArrayLike
    success: bool = True
    status: str = "ok"
    iterations: int | None = None


@runtime_checkable
class SetupAware(Protocol):
    """Optional hook: expensive per-process preparation (compilation, script loading)."""

    def setup(self) -> None: ...


@dataclass(frozen=True)
class SampleRecord:
    """One evaluated input.

    Attributes
    ----------
    index : int
        Position of the input in the run (sample number, sigma-point number, ...).
    input : ndarray, shape (L,)
    outputs : ndarray, shape (m,) or None
        ``None`` when ``f`` raised or returned nothing usable.
    success : bool
    status : str
    iterations : int or None
    wall_s : float
        Wall time of the ``f`` call in the process that ran it (s).
    """

    index: int
    input: NDArray[np.float64]
    outputs: NDArray[np.float64] | None
    success: bool
    status: str
    iterations: int | None
    wall_s: float

    def same_values(self, other: "SampleRecord") -> bool:
        """Bitwise equality of index, input, outputs, success, status and iterations (not time)."""

        def eq(a: NDArray[np.float64] | None, b: NDArray[np.float64] | None) -> bool:
            if a is None or b is None:
                return a is b
            return a.shape == b.shape and a.tobytes() == b.tobytes()

        return (
            self.index == other.index
            and eq(self.input, other.input)
            and eq(self.outputs, other.outputs)
            and (self.success, self.status, self.iterations) == (other.success, other.status, other.iterations)
        )


def evaluate_sample(f: Callable[[NDArray[np.float64]], Any], index: int, x: NDArray[np.float64]) -> SampleRecord:
    """Call ``f(x)`` once and record what happened (never raises for a failure of ``f``).

    ``KeyboardInterrupt`` and ``SystemExit`` propagate (they are not ``Exception``).
    """
    xin = np.array(x, dtype=float, copy=True)
    t0 = time.perf_counter()
    try:
        out = f(xin.copy())
    except Exception as exc:  # the black box failing on one sample is data, not an error
        wall = time.perf_counter() - t0
        return SampleRecord(index, xin, None, False, f"raised {type(exc).__name__}: {exc}"[:500], None, wall)
    wall = time.perf_counter() - t0
    if isinstance(out, SampleOutcome):
        success, status, iterations, values = bool(out.success), str(out.status), out.iterations, out.outputs
    else:
        success, status, iterations, values = True, "ok", None, out
    try:
        y = np.array(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        return SampleRecord(index, xin, None, False, f"unusable output: {exc}"[:500], iterations, wall)
    if success and not np.all(np.isfinite(y)):
        success, status = False, "non-finite output"
    return SampleRecord(index, xin, y, success, status, None if iterations is None else int(iterations), wall)


def fingerprint_of(f: object) -> str:
    """Stable identity of ``f``: ``f.fingerprint()`` if defined, else its module and qualified name
    (plus ``repr`` for dataclass-like objects whose repr shows their parameters)."""
    fp = getattr(f, "fingerprint", None)
    if callable(fp):
        return str(fp())
    t = f if callable(f) and hasattr(f, "__qualname__") else type(f)
    name = f"{getattr(t, '__module__', '?')}.{getattr(t, '__qualname__', repr(t))}"
    if t is type(f) and hasattr(type(f), "__dataclass_fields__"):
        name += ":" + repr(f)
    return name
