"""Fixture scripts: every valid one checks clean; every invalid one gives exactly the diagnostics
listed beside it (``NAME.expect``: one ``LINE:COL CODE`` per line)."""
from __future__ import annotations

from pathlib import Path

import pytest

from missionseq.lang.checker import check
from missionseq.lang.diagnostics import ScriptError, SourceCache
from missionseq.lang.parser import parse_file

FIXTURES = Path(__file__).parent / "fixtures"
VALID = sorted((FIXTURES / "valid").glob("*.mission"))
INVALID = sorted((FIXTURES / "invalid").glob("*.mission"))
EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "missions").rglob("*.mission"))


@pytest.mark.parametrize("path", VALID + EXAMPLES, ids=lambda p: p.name)
def test_valid_scripts_check_clean(path):
    checked = check(parse_file(path))
    assert checked.script.mission or checked.script.resources


def _expected(path: Path) -> list[tuple[int, int, str]]:
    out = []
    for line in path.with_suffix(".expect").read_text().split("\n"):
        if line.strip() and not line.startswith("#"):
            pos, code = line.split()
            ln, col = pos.split(":")
            out.append((int(ln), int(col), code))
    return sorted(out)


@pytest.mark.parametrize("path", INVALID, ids=lambda p: p.name)
def test_invalid_scripts_give_the_listed_diagnostics(path):
    with pytest.raises(ScriptError) as info:
        check(parse_file(path))
    got = sorted((d.span.line, d.span.col, d.code) for d in info.value.diagnostics)
    assert got == _expected(path)
    for d in info.value.diagnostics:
        assert d.span.file.endswith(path.name) or d.span.file.endswith(".mission")


def test_did_you_mean_for_near_misses():
    path = FIXTURES / "invalid" / "check_names.mission"
    with pytest.raises(ScriptError) as info:
        check(parse_file(path))
    hints = {d.code: d.hint for d in info.value.diagnostics if d.hint}
    rendered = info.value.render(SourceCache())
    assert "did you mean 'SMA'?" in rendered
    assert "did you mean 'TOI'?" in rendered
    assert "did you mean 'RungeKutta89'?" in rendered
    assert hints
    # the caret underline sits under the offending name
    lines = rendered.splitlines()
    i = next(k for k, ln in enumerate(lines) if "no field 'SMAA'" in ln)
    assert lines[i + 1].endswith("Sat.SMAA = 7000;")
    assert lines[i + 2].index("^") == lines[i + 1].index("SMAA")


def test_the_papers_printed_covariance_is_rejected_with_its_smallest_eigenvalue(tmp_path):
    p = tmp_path / "paper_cov.mission"
    p.write_text(
        "Create Spacecraft Sat\n"
        "Sat.OrbitErrorCovariance = [0.4 .07 0.6 9e-6 3e-6 7e-6; .07 0.2 -1 -3e-6 7e-6 -1e-5; "
        "0.6 -1 20 1e-4 -4e-5 2e-4; 9e-6 -3e-6 1e-4 6e-10 -1e-10 9e-10; "
        "3e-6 7e-6 -4e-5 -1e-10 2e-10 -3e-10; 7e-6 -1e-5 2e-4 9e-10 -3e-10 2e-9]\n"
        "BeginMissionSequence\n")
    with pytest.raises(ScriptError) as info:
        check(parse_file(p))
    (d,) = info.value.diagnostics
    assert d.code == "E106" and (d.span.line, d.span.col) == (2, 28)
    import numpy as np

    rows = [[0.4, .07, 0.6, 9e-6, 3e-6, 7e-6], [.07, 0.2, -1, -3e-6, 7e-6, -1e-5], [0.6, -1, 20, 1e-4, -4e-5, 2e-4],
            [9e-6, -3e-6, 1e-4, 6e-10, -1e-10, 9e-10], [3e-6, 7e-6, -4e-5, -1e-10, 2e-10, -3e-10],
            [7e-6, -1e-5, 2e-4, 9e-10, -3e-10, 2e-9]]
    smallest = np.linalg.eigvalsh(np.array(rows))[0]
    assert f"{smallest:.6g}" in d.message
    # opting in to the repair turns it into a warning
    p.write_text(p.read_text().replace("BeginMissionSequence", "Sat.CovarianceRepair = NearestPSD\nBeginMissionSequence"))
    checked = check(parse_file(p))
    assert any(w.code == "W206" for w in checked.warnings)
