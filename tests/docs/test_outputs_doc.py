"""docs/outputs.md's run.json section describes the file a run really writes (issue 12: the page
documented keys -- ``state_EarthMJ2000Eq``, ``mass_kg``, ``epoch_tdb_s``, outputs as objects -- that
the file no longer had)."""
from __future__ import annotations

import json
import re
from pathlib import Path

import missionseq
from missionseq.io.runjson import RUN_KEYS

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "outputs.md").read_text(encoding="utf-8")
SECTION = DOC[DOC.index("## run.json"):DOC.index("## Progress bar")]


def _table_keys() -> list[str]:
    return re.findall(r"^\| `(\w+)` \|", SECTION, re.M)


def _example() -> dict:
    block = SECTION[SECTION.index("```json") + len("```json"):]
    return json.loads(block[:block.index("```")])


def test_the_documented_keys_are_those_of_a_real_run(tmp_path):
    script = tmp_path / "s.mission"
    script.write_text((ROOT / "missions" / "examples" / "finite_burn_apogee.mission").read_text())
    missionseq.load(script).run(out=tmp_path / "o")
    record = json.loads((tmp_path / "o" / "run.json").read_text())
    keys = _table_keys()
    # error: failed runs only; od: runs whose estimators name a Strategy only
    assert set(record) <= set(keys) and set(keys) - set(record) == {"error", "od"}
    assert list(record)[:len(RUN_KEYS)] == list(RUN_KEYS) == keys[:len(RUN_KEYS)]
    example = _example()
    assert list(example) == list(record)
    assert list(example["spacecraft"]["Sat"]) == list(record["spacecraft"]["Sat"])
    row = next(ln for ln in SECTION.splitlines() if ln.startswith("| `spacecraft` |"))
    for k in record["spacecraft"]["Sat"]:
        assert f"`{k}`" in row
    # the example is the record of that script: same final state, to the last digit
    assert example["spacecraft"]["Sat"]["state"] == record["spacecraft"]["Sat"]["state"]
    assert example["variables"] == record["variables"]


def test_a_failed_run_has_the_documented_error_object(tmp_path):
    import pytest

    from missionseq.lang.diagnostics import RunError

    script = tmp_path / "f.mission"
    script.write_text("Create Spacecraft Sat\nSat.SMA = 7000\nSat.ECC = 0.5\nCreate Propagator P\n"
                      "BeginMissionSequence\nPropagate P(Sat) {Sat.ElapsedDays = 1}\n")
    with pytest.raises(RunError):
        missionseq.load(script).run(out=tmp_path / "o")
    record = json.loads((tmp_path / "o" / "run.json").read_text())
    assert record["status"] == "failed" and set(record["error"]) == {"code", "message", "where"}
    assert record["error"]["where"].endswith(":6:1")
