"""The corrector's conditioning record in run.json and the DifferentialCorrector RankTolerance field."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import missionseq
from missionseq.lang.diagnostics import MissionseqError

ROOT = Path(__file__).resolve().parents[2]
HOHMANN = ROOT / "missions" / "examples" / "target_hohmann.mission"


def run_with(tmp_path: Path, extra: str) -> dict:
    text = HOHMANN.read_text()
    anchor = "DC.Algorithm = NewtonRaphson;"
    assert anchor in text
    path = tmp_path / HOHMANN.name
    path.write_text(text.replace(anchor, anchor + "\n" + extra))
    return missionseq.load(path).run(out=tmp_path / "out")


def test_run_json_records_the_conditioning_of_the_last_newton_step(tmp_path):
    results = run_with(tmp_path, "DC.RankTolerance = 1e-12;")
    (entry,) = results["solvers"]
    assert entry["converged"] is True
    cond = entry["conditioning"]
    assert cond["method"] == "dense-svd" and cond["rank_tolerance"] == 1e-12
    assert cond["rank"] == 2 and cond["truncated"] == 0 and cond["shape"] == [2, 2]
    assert 0.0 < cond["sigma_min"] <= cond["sigma_max"]
    assert cond["ratio"] == pytest.approx(cond["sigma_min"] / cond["sigma_max"], rel=1e-12)
    # a 2 x 2 equilibrated matrix: sigma_max^2 + sigma_min^2 = |A|_F^2 = 2 (unit columns)
    assert cond["sigma_max"] ** 2 + cond["sigma_min"] ** 2 == pytest.approx(2.0, rel=1e-12)
    # and what was written to disk is the same record
    on_disk = json.loads(next((tmp_path / "out").rglob("run.json")).read_text())
    assert on_disk["solvers"][0]["conditioning"] == cond
    assert np.isfinite(cond["sigma_max"])


def test_rank_tolerance_out_of_range_is_a_positioned_error(tmp_path):
    with pytest.raises(MissionseqError, match="RankTolerance must be > 0"):
        run_with(tmp_path, "DC.RankTolerance = 0;")
    with pytest.raises(MissionseqError, match="RankTolerance"):
        run_with(tmp_path, "DC.RankTolerance = 2;")
