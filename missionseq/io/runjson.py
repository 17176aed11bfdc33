"""``run.json``: the machine-readable record every run writes to its output folder.

Schema (version 1; the keys of ``RUN_KEYS`` are always present, in this order; then the
interpreter's keys)::

    {
      "schema": "missionseq.run/1",
      "script": "path/to/mission.script",
      "status": "completed" | "stopped" | "failed" | "interrupted",
      "variables": {"dv": 1.23, "A": [[1.0, 2.0], [3.0, 4.0]], "Name": "text", ...},
      "spacecraft": {
        "Sat": {"epoch_utc": "2026-01-05T12:00:00.000000", "epoch_tdb_mjd": 30321.5,
                "epoch_tdb_seconds_past_j2000": 8.2e8, "frame": "EarthMJ2000Eq",
                "state": [x, y, z, vx, vy, vz],                   # km, km/s, in "frame"
                "total_mass": 1000.0, "dry_mass": 850.0, "tanks": {"Tank1": 150.0}},
        ...
      },
      "solvers": [{"label": "...", "solver": "DC", "kind": "Target", "converged": true, ...}],
      "analyses": [{"label": "...", "method": "UnscentedTransform", ...}],
      "outputs": ["out/Rpt.txt", ..., "out/run.json"],        # paths of the files written
      "warnings": ["file:line:col: warning[W205]: ...", ...],
      "wall_s": 1.2, "estimation": [...], "unconverged": ["Target label", ...],
      "error": {"code": "R201", "message": "...", "where": "file:line:col"}   # failed runs only
    }

Conversion rules (:func:`to_jsonable`): numpy scalars become Python numbers, arrays nested lists,
tuples and sets lists (sets sorted), paths strings, dataclasses dicts. JSON has no NaN or
infinity: **NaN, +inf and -inf are written as ``null``** (strict JSON that every reader accepts;
a reader cannot tell a NaN from a missing number, so a producer that needs the difference must
say so in another field). Keys must be strings.

The file is written atomically (a temporary file in the same folder, then renamed), so a reader
never sees half a record.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path, PurePath
from typing import Any

import numpy as np

__all__ = ["SCHEMA", "RUN_KEYS", "to_jsonable", "write_run_json", "read_run_json",
           "spacecraft_record"]

SCHEMA = "missionseq.run/1"
#: Top-level keys, in the order they are written.
RUN_KEYS = ("schema", "script", "status", "variables", "spacecraft", "solvers", "analyses",
            "outputs", "warnings")
_STATUSES = ("completed", "stopped", "failed", "interrupted")
_DEFAULTS: dict[str, Any] = {"variables": {}, "spacecraft": {}, "solvers": [],
                             "analyses": [], "outputs": [], "warnings": []}


def to_jsonable(obj: Any) -> Any:
    """Convert ``obj`` to plain JSON types (see the module notes; NaN and infinities -> None).

    Raises
    ------
    TypeError
        For a value with no JSON form, or a mapping key that is not a string.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()] if obj.ndim else to_jsonable(obj.item())
    if isinstance(obj, PurePath):
        return str(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return to_jsonable({f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)})
    if isinstance(obj, Mapping):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise TypeError(f"run.json keys must be strings, got {k!r}")
            out[k] = to_jsonable(v)
        return out
    if isinstance(obj, (set, frozenset)):
        return [to_jsonable(v) for v in sorted(obj)]
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    raise TypeError(f"no JSON form for {type(obj).__name__}: {obj!r}")


def spacecraft_record(*, epoch_utc: str | None, epoch_tdb_mjd: float, epoch_tdb_s: float, state: np.ndarray,
                      total_mass_kg: float, dry_mass_kg: float, tanks_kg: Mapping[str, float] | None = None,
                      frame: str = "EarthMJ2000Eq") -> dict[str, Any]:
    """One entry of ``run.json["spacecraft"]`` (what every run writes for each spacecraft).

    Parameters
    ----------
    epoch_utc : str or None
        Final epoch, UTC, ISO 8601 (``'2026-01-05T12:00:00.000000'``); None before 1961 (no UTC).
    epoch_tdb_mjd : float
        Final epoch, TDB, GMAT's Modified Julian Date (JD - 2430000).
    epoch_tdb_s : float
        Final epoch, TDB seconds past J2000 (key ``epoch_tdb_seconds_past_j2000``).
    state : ndarray, shape (6,)
        Final state in ``frame``, km and km/s.
    total_mass_kg, dry_mass_kg : float
        Masses, kg.
    tanks_kg : mapping, optional
        Fuel mass per tank, kg.
    frame : str
        The state's coordinate system (the run writes EarthMJ2000Eq).
    """
    s = np.asarray(state, dtype=float).ravel()
    if s.shape != (6,):
        raise ValueError(f"state must have 6 elements, got {s.shape}")
    return {"epoch_utc": epoch_utc, "epoch_tdb_mjd": float(epoch_tdb_mjd),
            "epoch_tdb_seconds_past_j2000": float(epoch_tdb_s), "frame": frame, "state": s.tolist(),
            "total_mass": float(total_mass_kg), "dry_mass": float(dry_mass_kg),
            "tanks": {k: float(v) for k, v in (tanks_kg or {}).items()}}


def _ordered(data: Mapping[str, Any]) -> dict[str, Any]:
    missing = [k for k in ("script", "status") if k not in data]
    if missing:
        raise ValueError(f"run.json needs {missing}")
    if data["status"] not in _STATUSES:
        raise ValueError(f"run.json status must be one of {_STATUSES}, got {data['status']!r}")
    out: dict[str, Any] = {"schema": SCHEMA}
    for key in RUN_KEYS[1:]:
        out[key] = data.get(key, _DEFAULTS.get(key))
    for key, value in data.items():
        if key not in out:
            out[key] = value
    return out


def write_run_json(path: Path | str, data: Mapping[str, Any]) -> Path:
    """Write the run record.

    Parameters
    ----------
    path : Path or str
        Usually ``<output folder>/run.json``.
    data : mapping
        Must hold ``script`` and ``status`` (``'completed'``, ``'stopped'`` or ``'failed'``);
        missing list/dict sections are written empty. Values are converted by
        :func:`to_jsonable`. Nested mappings keep their insertion order.

    Returns
    -------
    Path
        ``path``.
    """
    record = to_jsonable(_ordered(data))
    text = json.dumps(record, indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".run.", suffix=".json.tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    return out


def read_run_json(path: Path | str) -> dict[str, Any]:
    """Read a run record written by :func:`write_run_json` (``null`` stays ``None``).

    Raises
    ------
    ValueError
        If the file is not a ``missionseq.run/1`` record.
    """
    data = json.loads(Path(path).read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise ValueError(f"{path} is not a {SCHEMA} record")
    return data
