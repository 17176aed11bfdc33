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


def read_stk_ephemeris(path: str | Path) -> dict:
    """Read an STK ``.e`` file with ``EphemerisTimePosVel`` data.

    Returns a dict with ``scenario_epoch`` (text, UTC), ``central_body``, ``coordinate_system``,
    ``interpolation`` (method, default ``Lagrange``), ``order`` (default 5, STK's), ``segments``
    (list of (seconds (k,), states (k, 6) km, km/s)), split where a time repeats (the
    ``SegmentBoundaryTimes``).

    Raises
    ------
    ValueError
        With the line number, for anything that is not such a file.
    """
    keys: dict[str, str] = {}
    rows: list[list[float]] = []
    boundaries: list[float] = []
    section = "header"
    text = Path(path).read_text(encoding="utf-8", errors="replace")
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        word = line.split(None, 1)[0]
        low = word.lower()
        if section == "data":
            if low == "end":
                section = "done"
                continue
            fields = line.split()
            if len(fields) != 7:
                raise ValueError(f"{path}:{number}: an EphemerisTimePosVel line has a time and 6 numbers, "
                                 f"got {len(fields)} fields")
            try:
                rows.append([float(x) for x in fields])
            except ValueError as exc:
                raise ValueError(f"{path}:{number}: {exc}") from exc
        elif section == "boundaries":
            if low == "end":
                section = "header"
            else:
                try:
                    boundaries.append(float(line))
                except ValueError as exc:
                    raise ValueError(f"{path}:{number}: {exc}") from exc
        elif low == "ephemeristimeposvel":
            section = "data"
        elif low == "begin" and "segmentboundarytimes" in line.lower():
            section = "boundaries"
        elif low in ("begin", "end") or low.startswith("stk.v."):
            continue
        elif low.startswith("ephemeris") and low != "ephemeristimeposvel":
            raise ValueError(f"{path}:{number}: {word} data are not read (only EphemerisTimePosVel)")
        else:
            parts = line.split(None, 1)
            keys[low] = parts[1].strip() if len(parts) > 1 else ""
    if "scenarioepoch" not in keys:
        raise ValueError(f"{path}: no ScenarioEpoch")
    if not rows:
        raise ValueError(f"{path}: no EphemerisTimePosVel data")
    data = np.array(rows)
    unit = keys.get("distanceunit", "Kilometers").lower()
    if unit not in ("kilometers", "meters"):
        raise ValueError(f"{path}: DistanceUnit {keys['distanceunit']} (Kilometers or Meters)")
    if unit == "meters":
        data[:, 1:] /= 1000.0
    # segments: a repeated time starts a new one (GMAT repeats the boundary times it lists)
    cuts = [0] + [i for i in range(1, len(data)) if data[i, 0] == data[i - 1, 0]]
    cuts.append(len(data))
    segments = [(data[a:b, 0].copy(), data[a:b, 1:].copy()) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
    return {"scenario_epoch": keys["scenarioepoch"], "central_body": keys.get("centralbody", "Earth"),
            "coordinate_system": keys.get("coordinatesystem", "J2000"),
            "interpolation": keys.get("interpolationmethod", "Lagrange"),
            "order": int(keys.get("interpolationorder", "5")), "segments": segments}
