"""``ReportFile.Filename`` set in the mission sequence (GMAT's ephemeris-compare samples set it
from a String): the rows reported afterwards go to that file; the earlier ones stay where they were."""
from __future__ import annotations

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.parser import parse_text

SCRIPT = """Create Spacecraft Sat
Create ReportFile R
R.Filename = 'first.txt'
Create String name
Create Variable x
BeginMissionSequence
x = 1
Report R x
name = 'second.txt'
R.Filename = name
x = 2
Report R x
"""


def test_report_rows_follow_the_filename_set_in_the_mission(tmp_path):
    run_checked(check(parse_text(SCRIPT, "f.script")), tmp_path, quiet=True, progress=False)
    first = (tmp_path / "first.txt").read_text().split()
    second = (tmp_path / "second.txt").read_text().split()
    assert first[-1] == "1" and "2" not in first
    assert second[-1] == "2" and "1" not in second[1:]


def test_a_filename_must_be_text_of_a_report_file():
    import pytest

    from missionseq.lang.diagnostics import ScriptError

    with pytest.raises(ScriptError) as e:
        check(parse_text("Create Spacecraft Sat\nBeginMissionSequence\nSat.Filename = 'a.txt'\n", "g.script"))
    assert e.value.diagnostics[0].span.line == 3
