"""Errors raised while propagating (the interpreter adds the command's position)."""
from __future__ import annotations

from missionseq.lang.diagnostics import RunError

__all__ = ["PropagationError", "ImpactError", "AccuracyError", "StepAttemptsError",
           "MassDepletedError"]


class PropagationError(RunError):
    """Base of the propagation failures. ``t`` is the TDB epoch (s past J2000) of the failure."""

    code = "R200"

    def __init__(self, message: str, t: float, spacecraft: int | None = None) -> None:
        self.t = float(t)
        self.spacecraft = spacecraft
        super().__init__(type(self).code, message)


class ImpactError(PropagationError):
    """A spacecraft reached the surface of ``body`` at epoch ``t`` (located to 1e-7 s)."""

    code = "R201"

    def __init__(self, body: str, t: float, spacecraft: int = 0) -> None:
        self.body = body
        super().__init__(f"spacecraft {spacecraft} impacted {body} at TDB {t:.6f} s past J2000",
                         t, spacecraft)


class AccuracyError(PropagationError):
    """GMAT: 'Accuracy settings will be violated with current step size values'
    (StopIfAccuracyIsViolated = true and the error exceeded Accuracy at MinStep)."""

    code = "R202"


class StepAttemptsError(PropagationError):
    """More than MaxStepAttempts consecutive rejected steps."""

    code = "R203"


class MassDepletedError(PropagationError):
    """A spacecraft's fuel would go negative (and AllowNegativeFuelMass is false)."""

    code = "R204"
