"""missionseq.propagation: propagator configuration, runs, stopping conditions.

Typical use::

    prop = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89"), ForceModelSpec("Earth",
                      ("Luna", "Sun"))), ephem, (t0, t1))
    run = prop.start(t0, states, masses, thrust=None, stm=False)
    res = run.advance(t1, events=[periapsis(0)])
"""
from missionseq.dynamics.forces import ForceModelSpec, SRPSpec
from missionseq.dynamics.thrust import ThrustSpec
from missionseq.propagation.errors import (AccuracyError, ImpactError, MassDepletedError,
                                           PropagationError, StepAttemptsError)
from missionseq.propagation.events import Event, apoapsis, periapsis, radius_crossing
from missionseq.propagation.propagator import AdvanceResult, Propagator, Run
from missionseq.propagation.spec import IntegratorSpec, PropagatorSpec

__all__ = ["ForceModelSpec", "SRPSpec", "ThrustSpec", "IntegratorSpec", "PropagatorSpec", "Propagator", "Run",
           "AdvanceResult", "Event", "periapsis", "apoapsis", "radius_crossing", "PropagationError",
           "ImpactError", "AccuracyError", "StepAttemptsError", "MassDepletedError"]
