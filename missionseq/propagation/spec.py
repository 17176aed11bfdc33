"""Propagator configuration (what GMAT's Propagator resource holds)."""
from __future__ import annotations

from dataclasses import dataclass, field

from missionseq.dynamics.forces import ForceModelSpec
from missionseq.kernels import integrators as _k
from missionseq.kernels.tableaus import TABLEAUS

__all__ = ["IntegratorSpec", "PropagatorSpec", "ERROR_CONTROL"]

#: GMAT ErrorControl name -> kernel code
ERROR_CONTROL = {"RSSStep": _k.ERR_RSS_STEP, "RSSState": _k.ERR_RSS_STATE,
                 "LargestStep": _k.ERR_LARGEST_STEP, "LargestState": _k.ERR_LARGEST_STATE,
                 "None": _k.ERR_NONE}


@dataclass(frozen=True)
class IntegratorSpec:
    """GMAT Propagator integrator settings, with GMAT's defaults (``Resource_Propagator.xml``).

    ``min_step == max_step`` gives a fixed step of that size (accuracy still checked, as GMAT
    does; set the force model's ``error_control='None'`` to switch the check off).
    ``min_step = 0`` (allowed by GMAT, used by its samples) sets no lower bound: a step that keeps
    failing ends after ``max_step_attempts`` tries.
    """

    type: str = "RungeKutta89"
    accuracy: float = 1e-11
    initial_step: float = 60.0
    min_step: float = 0.001
    max_step: float = 2700.0
    max_step_attempts: int = 50
    stop_if_accuracy_violated: bool = True
    #: AdamsBashforthMoulton only: a step whose error is below ``lower_error`` grows; a step
    #: change aims at ``target_error`` (GMAT's LowerError, TargetError)
    lower_error: float = 1e-13
    target_error: float = 1e-11

    def __post_init__(self) -> None:
        if self.type not in TABLEAUS and self.type != "AdamsBashforthMoulton":
            raise ValueError(f"unknown integrator {self.type!r}; known: {sorted(TABLEAUS) + ['AdamsBashforthMoulton']}")
        if self.type == "AdamsBashforthMoulton" and not (0.0 < self.lower_error < self.target_error < self.accuracy):
            raise ValueError("AdamsBashforthMoulton needs 0 < LowerError < TargetError < Accuracy (as GMAT)")
        if not 0.0 < self.accuracy < 1.0:
            raise ValueError("Accuracy must be in (0, 1)")
        if not (0.0 <= self.min_step <= self.max_step and self.max_step > 0.0):
            raise ValueError("need 0 <= MinStep <= MaxStep and MaxStep > 0")
        if self.max_step_attempts < 1:
            raise ValueError("MaxStepAttempts must be >= 1")


@dataclass(frozen=True)
class PropagatorSpec:
    """An integrator and a force model."""

    integrator: IntegratorSpec = field(default_factory=IntegratorSpec)
    force_model: ForceModelSpec = field(default_factory=ForceModelSpec)
