"""run.json: strict JSON (NaN -> null), numpy converted, schema order, atomic write."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from missionseq.io.runjson import (RUN_KEYS, SCHEMA, read_run_json, spacecraft_record,
                                   to_jsonable, write_run_json)


def _record():
    return {
        "status": "completed",
        "warnings": ["UpperLeft ignored"],
        "script": Path("missions/leo.script"),
        "variables": {"dv": np.float64(1.25), "n": np.int64(3), "bad": float("nan"),
                      "A": np.array([[1.0, np.inf], [-np.inf, 4.0]]), "S": "text",
                      "flag": np.bool_(True)},
        "spacecraft": {"Sat": spacecraft_record(
            epoch_utc="2026-01-05T12:00:00.000", epoch_tdb_mjd=32877.5, epoch_tdb_s=821_016_069.184,
            state=np.array([7000.0, 0, 0, 0, 7.5, 0]), total_mass_kg=1000.0,
            dry_mass_kg=850.0, tanks_kg={"Tank1": np.float64(150.0)})},
        "extra": {"z": 1, "a": 2},
    }


def test_written_file_is_strict_json_in_schema_order(tmp_path):
    path = write_run_json(tmp_path / "run.json", _record())
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict {c}"))
    assert list(data)[:len(RUN_KEYS)] == list(RUN_KEYS)
    assert list(data)[-1] == "extra" and list(data["extra"]) == ["z", "a"]   # insertion order
    assert data["schema"] == SCHEMA and data["script"] == "missions/leo.script"
    v = data["variables"]
    assert v["dv"] == 1.25 and v["n"] == 3 and isinstance(v["n"], int)
    assert v["bad"] is None and v["A"] == [[1.0, None], [None, 4.0]]
    assert v["flag"] is True and v["S"] == "text"
    sc = data["spacecraft"]["Sat"]
    assert sc == {"epoch_utc": "2026-01-05T12:00:00.000", "epoch_tdb_mjd": 32877.5,
                  "epoch_tdb_seconds_past_j2000": 821_016_069.184, "frame": "EarthMJ2000Eq",
                  "state": [7000.0, 0.0, 0.0, 0.0, 7.5, 0.0], "total_mass": 1000.0, "dry_mass": 850.0,
                  "tanks": {"Tank1": 150.0}}
    assert data["solvers"] == [] and data["analyses"] == [] and data["outputs"] == []
    assert read_run_json(path) == data
    assert [p.name for p in tmp_path.iterdir()] == ["run.json"]     # no temporary left


def test_full_precision_survives(tmp_path):
    x = 0.1 + 0.2
    path = write_run_json(tmp_path / "run.json", {"script": "s", "status": "failed",
                                                  "variables": {"x": x}})
    assert read_run_json(path)["variables"]["x"] == x


def test_conversion_rules():
    @dataclass
    class Result:
        x: np.ndarray
        success: bool

    assert to_jsonable(Result(np.arange(2.0), True)) == {"x": [0.0, 1.0], "success": True}
    assert to_jsonable({"s": {3, 1, 2}, "t": (1, 2)}) == {"s": [1, 2, 3], "t": [1, 2]}
    assert to_jsonable(np.float32(0.5)) == 0.5 and to_jsonable(np.array(2.5)) == 2.5
    with pytest.raises(TypeError):
        to_jsonable({1: "x"})
    with pytest.raises(TypeError):
        to_jsonable(object())


def test_bad_records_are_refused(tmp_path):
    with pytest.raises(ValueError):
        write_run_json(tmp_path / "run.json", {"status": "completed"})
    with pytest.raises(ValueError):
        write_run_json(tmp_path / "run.json", {"script": "s", "status": "ok"})
    with pytest.raises(ValueError):
        spacecraft_record(epoch_utc="", epoch_tdb_mjd=0, epoch_tdb_s=0, state=np.zeros(3), total_mass_kg=1,
                          dry_mass_kg=1)
    (tmp_path / "other.json").write_text("{}")
    with pytest.raises(ValueError):
        read_run_json(tmp_path / "other.json")


def test_failed_write_keeps_the_previous_record(tmp_path):
    path = write_run_json(tmp_path / "run.json", {"script": "s", "status": "completed"})
    before = path.read_text()
    with pytest.raises(TypeError):
        write_run_json(path, {"script": "s", "status": "failed", "variables": {"o": object()}})
    assert path.read_text() == before
