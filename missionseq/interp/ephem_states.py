"""GMAT's built-in ``GetEphemStates`` for CCSDS OEM files: the first and last epoch and state.

``[initialEpoch, initialState, finalEpoch, finalState] = GetEphemStates('CCSDS-OEM', Sat,
'UTCGregorian', EarthMJ2000Eq)`` reads the OEM named by ``Sat.EphemerisName`` (relative to the
working folder, else to the script's folder, as GMAT resolves it from its ``bin`` folder), takes
the first line of the first segment and the last line of the last segment, converts the epochs
from the file's ``TIME_SYSTEM`` to the requested format and the states from its ``CENTER_NAME`` /
``REF_FRAME`` to the requested coordinate system.
"""
from __future__ import annotations

import datetime as _dt
import re
from pathlib import Path

import numpy as np

from missionseq.lang.diagnostics import RunError
from missionseq.model.parameters import ParamRef

_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")
_ISO = re.compile(r"^(\d{4})-(?:(\d{2})-(\d{2})|(\d{3}))T(\d{2}:\d{2}:\d{2}(?:\.\d*)?)Z?$")
#: OEM REF_FRAME values that are the engine's internal axes (Earth-centred ICRF ~ EarthMJ2000Eq)
_INTERNAL_FRAMES = ("EME2000", "ICRF", "GCRF")


def _gregorian(iso: str) -> str:
    m = _ISO.match(iso.strip())
    if m is None:
        raise RunError("R112", f"GetEphemStates: cannot read the OEM epoch {iso!r}")
    year = int(m.group(1))
    date = (_dt.date(year, int(m.group(2)), int(m.group(3))) if m.group(4) is None
            else _dt.date(year, 1, 1) + _dt.timedelta(days=int(m.group(4)) - 1))
    clock = m.group(5) if "." in m.group(5) else m.group(5) + ".000"
    return f"{date.day:02d} {_MONTHS[date.month - 1]} {date.year} {clock}"


def get_ephem_states(ex, s, path: str, fmt: str, cs: str, e0: str, x0: str, e1: str, x1: str) -> None:
    from missionseq.interp import params
    from missionseq.io.oem import read_oem_file
    from missionseq.time import from_tdb, to_tdb

    cands = [Path(path), Path(s.span.file).parent / path]
    file = next((c for c in cands if c.is_file()), None)
    if file is None:
        raise RunError("R112", f"GetEphemStates: no OEM file {path!r} (looked in the working folder and "
                               "beside the script)", s.span)
    try:
        segments = read_oem_file(file).segments
    except (OSError, ValueError) as exc:
        raise RunError("R112", f"GetEphemStates: cannot read {file}: {exc}", s.span) from exc
    if not segments:
        raise RunError("R112", f"GetEphemStates: {file} holds no ephemeris", s.span)
    ends = ((segments[0], 0), (segments[-1], -1))
    for (seg, i), (eout, xout) in zip(ends, ((e0, x0), (e1, x1))):
        meta = seg.metadata
        scale, center, frame = meta.get("TIME_SYSTEM", "UTC"), meta.get("CENTER_NAME", ""), meta.get("REF_FRAME", "")
        if scale not in ("UTC", "TAI", "TT", "TDB") or center != "Earth" or frame not in _INTERNAL_FRAMES:
            raise RunError("R112", f"GetEphemStates: {file}: only Earth-centred EME2000/ICRF ephemerides in UTC, "
                                   f"TAI, TT or TDB are read here (got {center} {frame} {scale})", s.span)
        t = float(to_tdb(_gregorian(seg.epochs[i]), f"{scale}Gregorian"))
        state = np.asarray(ex.frames.from_internal(np.asarray(seg.states[i], dtype=float), t, cs), dtype=float)
        kind = "string" if fmt.endswith("Gregorian") else "variable"
        params.write(ParamRef(kind, eout, "String" if kind == "string" else "Variable"), from_tdb(t, fmt),
                     ex.world, ex.frames)
        params.write(ParamRef("array", xout, "Array"), state.reshape(6, 1), ex.world, ex.frames)
