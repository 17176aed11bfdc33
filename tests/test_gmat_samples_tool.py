"""tools/gmat_samples.py: finds the samples of a GMAT tree, checks each, writes the table between
its markers and keeps the hand-written text around it."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("gmat_samples", ROOT / "tools" / "gmat_samples.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_check_table_and_markers(tmp_path):
    samples = tmp_path / "gmat" / "application" / "samples"
    (samples / "Sub").mkdir(parents=True)
    (samples / "Good.script").write_text("Create Spacecraft Sat\nCreate Propagator P\nBeginMissionSequence\n"
                                         "Propagate P(Sat) {Sat.ElapsedSecs = 60}\n")
    (samples / "Sub" / "Bad.script").write_text("Create Spacecraft Sat\nBeginMissionSequence\nSat.Foo = 1\n")
    out = tmp_path / "compat.md"
    out.write_text("# Title\n\nkept text\n\n<!-- BEGIN GENERATED: samples -->\nold\n<!-- END GENERATED: samples -->\n"
                   "\nkept tail\n")
    tool = _tool()
    assert tool.main([str(tmp_path / "gmat"), "--out", str(out), "--json", str(tmp_path / "r.json")]) == 0
    text = out.read_text()
    assert text.startswith("# Title\n\nkept text\n") and text.rstrip().endswith("kept tail")
    assert "old" not in text and "check clean: **1 / 2 (50 %)**" in text
    assert "| `Good.script` | ok |" in text
    assert "| `Sub/Bad.script` | error | E107 (line 3): Spacecraft 'Sat' has no parameter 'Foo' |" in text
    raw = json.loads((tmp_path / "r.json").read_text())
    assert raw["Sub/Bad.script"]["errors"][0]["code"] == "E107" and raw["Good.script"]["check"] == "ok"
