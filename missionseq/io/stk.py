"""STK ephemeris files (``.e``, ``EphemerisTimePosVel``) as GMAT's ``EphemerisFile`` writes them
with ``FileFormat = STK-TimePosVel`` (GMAT R2026a ``EphemWriterSTK.cpp``, ``STKEphemerisFile.cpp``)::

    stk.v.10.0
    # WrittenBy    missionseq
    BEGIN Ephemeris
    NumberOfEphemerisPoints 3
    ScenarioEpoch           01 Jan 2000 11:59:28.000
    InterpolationMethod     Lagrange
    InterpolationOrder      7
    CentralBody             Earth
    CoordinateSystem        J2000
    DistanceUnit            Kilometers
    BEGIN SegmentBoundaryTimes          (only with several segments)
    ...
    END SegmentBoundaryTimes

    EphemerisTimePosVel

    <seconds from ScenarioEpoch>  x y z vx vy vz
    ...
    END Ephemeris

Times are seconds from ``ScenarioEpoch`` (UTC, the first point), states in ``DistanceUnit``
(``Kilometers``, GMAT's default, or ``Meters``) and per second, written with GMAT's
``%1.15e  % 1.15e ...``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

#: GMAT's STK names of a coordinate system's axes (EphemWriterSTK::CreateSTKEphemerisFile)
STK_AXES = {"MJ2000Eq": "J2000", "BodyFixed": "Fixed", "ICRF": "ICRF", "MJ2000Ec": "J2000_Ecliptic",
            "ObjectReferenced": "ObjectReferenced", "TODEq": "TrueOfDate"}


def stk_coordinate_system(axes: str, origin: str) -> str:
    """GMAT's ``CoordinateSystem`` keyword for ``axes``; ValueError for axes GMAT refuses in STK files."""
    if axes not in STK_AXES or (axes == "TODEq" and origin != "Earth"):
        raise ValueError(f"{axes} axes about {origin} are not permitted in an STK ephemeris file (as in GMAT)")
    return STK_AXES[axes]


def write_stk_ephemeris(path: str | Path, *, scenario_epoch: str, seconds: list[np.ndarray],
                        states: list[np.ndarray], central_body: str, coordinate_system: str,
                        interpolation: str = "Lagrange", order: int = 7, distance_unit: str = "Kilometers") -> None:
    """Write segments (``seconds[i]`` (k,) from ``scenario_epoch``, ``states[i]`` (k, 6) km, km/s)."""
    if distance_unit not in ("Kilometers", "Meters"):
        raise ValueError(f"DistanceUnit must be Kilometers or Meters, not {distance_unit!r}")
    scale = 1000.0 if distance_unit == "Meters" else 1.0
    n = sum(len(t) for t in seconds)
    lines = ["stk.v.10.0", "# WrittenBy    missionseq", "BEGIN Ephemeris",
             f"NumberOfEphemerisPoints {n}", f"ScenarioEpoch           {scenario_epoch}",
             f"InterpolationMethod     {interpolation}",
             f"InterpolationOrder      {1 if n == 1 else min(order, n - 1)}",
             f"CentralBody             {'Moon' if central_body == 'Luna' else central_body}",
             f"CoordinateSystem        {coordinate_system}", f"DistanceUnit            {distance_unit}"]
    if len(seconds) > 1:
        lines.append("BEGIN SegmentBoundaryTimes")
        lines += [f"   {t[0]:1.15e}" for t in seconds[1:]]
        lines.append("END SegmentBoundaryTimes")
    lines += ["", "EphemerisTimePosVel", ""]
    for t, s in zip(seconds, states):
        for ti, row in zip(t, np.asarray(s, dtype=float) * scale):
            lines.append(f"{ti:1.15e}  " + "  ".join(f"{x: 1.15e}" for x in row))
    lines += ["", "END Ephemeris", ""]
    Path(path).write_text("\n".join(lines), encoding="ascii")
