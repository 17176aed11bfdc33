"""GMAT's built-in ``GetEphemStates``: the first and last epoch and state of an ephemeris.

``[initialEpoch, initialState, finalEpoch, finalState] = GetEphemStates('CCSDS-OEM', Sat,
'UTCGregorian', EarthMJ2000Eq)`` reads the ephemeris of ``Sat`` (``'CCSDS-OEM'`` and ``'STK'``:
the file ``Sat.EphemerisName``, which the mission sequence may set; ``'SPK'``: the kernels
``Sat.OrbitSpiceKernelName`` for ``Sat.NAIFId``) through :mod:`missionseq.interp.ephem_sources`,
takes its first and last epoch (the first line of the first segment and the last line of the
last, for files) and converts the epochs to the requested format and the states to the
requested coordinate system.
"""
from __future__ import annotations

import numpy as np

from missionseq.lang.diagnostics import RunError
from missionseq.model.parameters import ParamRef


def get_ephem_states(ex, s, kind: str, sat: str, fmt: str, cs: str, e0: str, x0: str, e1: str, x1: str) -> None:
    from missionseq.interp import params
    from missionseq.interp.ephem_sources import load_source
    from missionseq.time import from_tdb

    try:
        source = load_source(ex, sat, kind, s.span)
    except RunError as exc:
        raise RunError("R112", f"GetEphemStates: {exc.message}", s.span) from exc
    for t, (eout, xout) in zip(source.span, ((e0, x0), (e1, x1))):
        rel = source.states(np.array([t]))
        if source.center != "Earth":
            rel = rel + ex.frames._origin_state(source.center, np.array([t]))
        state = np.asarray(ex.frames.from_internal(rel[0], t, cs), dtype=float)
        kind_out = "string" if fmt.endswith("Gregorian") else "variable"
        params.write(ParamRef(kind_out, eout, "String" if kind_out == "string" else "Variable"), from_tdb(t, fmt),
                     ex.world, ex.frames)
        params.write(ParamRef("array", xout, "Array"), state.reshape(6, 1), ex.world, ex.frames)
