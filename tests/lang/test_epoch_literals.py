"""``missionseq check`` judges epoch literals as ``missionseq run`` does (issue 12, item 9).

On main ``check`` passed '31 Foo 2025 25:61:00.000' and '30 Feb 2025 ...', which run rejected. The
checker's pure-Python rules (:mod:`missionseq.lang.epochs`) are compared here with the run's
conversion :func:`missionseq.time.to_tdb` (numpy, erfa, the leap-second table) on chosen and random
literals: both accept or both reject.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from missionseq.lang.checker import check
from missionseq.lang.diagnostics import ScriptError
from missionseq.lang.epochs import epoch_problem
from missionseq.lang.parser import parse_text
from missionseq.time import TimeError, to_tdb

ROOT = Path(__file__).resolve().parents[2]
FORMATS = ("UTCGregorian", "TAIGregorian", "TDBGregorian", "A1Gregorian", "TTGregorian",
           "UTCModJulian", "TAIModJulian", "A1ModJulian")


def _run_accepts(value, fmt) -> bool:
    try:
        to_tdb(value if isinstance(value, str) and fmt.endswith("Gregorian") else float(value), fmt)
    except (TimeError, ValueError, TypeError):
        return False
    return True


CASES = [
    "31 Foo 2025 25:61:00.000", "30 Feb 2025 12:00:00.000", "29 Feb 2024 12:00:00.000", "29 Feb 2100 00:00:00",
    "29 Feb 2000 00:00:00", "31 Apr 2025 00:00:00.000", "01 Jan 2025 24:00:00.000", "01 Jan 2025 23:60:00",
    "31 Dec 2016 23:59:60.500", "30 Dec 2016 23:59:60.500", "30 Jun 2015 23:59:60", "31 Dec 2016 23:58:60",
    "31 Dec 1960 23:59:59.999", "01 Jan 1961 00:00:00.000", "1 jan 2000 1:02:03", "01 Jan 2000 11:59:28.",
    "01 Jan 0000 00:00:00", "2025-01-01T00:00:00", "01 Jan 2025", "00 Jan 2025 00:00:00", "21545",
    "", "01 Jan 2025 12:00:00.000 UTC",
]


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("text", CASES)
def test_checker_and_run_agree_on_chosen_epoch_texts(text, fmt):
    assert (epoch_problem(text, fmt) is None) == _run_accepts(text, fmt), (text, fmt, epoch_problem(text, fmt))


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("number", [21545.0, 7300.5, 7300.4999, 0.0, -1e6, 1e7, float("inf"), float("nan")])
def test_checker_and_run_agree_on_numbers(number, fmt):
    assert (epoch_problem(number, fmt) is None) == _run_accepts(number, fmt), (number, fmt)


@settings(max_examples=300, deadline=None)
@given(d=st.integers(0, 32), mon=st.sampled_from(["Jan", "Feb", "Mar", "Apr", "Jun", "Sep", "Dec", "FEB", "Foo"]),
       y=st.integers(1950, 2500), h=st.integers(0, 25), mi=st.integers(0, 61), s=st.integers(0, 61),
       frac=st.sampled_from(["", ".", ".000", ".5", ".999999"]), fmt=st.sampled_from(FORMATS[:3]))
def test_checker_and_run_agree_on_random_gregorian_texts(d, mon, y, h, mi, s, frac, fmt):
    text = f"{d:02d} {mon} {y} {h:02d}:{mi:02d}:{s:02d}{frac}"
    assert (epoch_problem(text, fmt) is None) == _run_accepts(text, fmt), (text, fmt)


def test_check_rejects_the_issue_epochs_with_positions():
    text = ("Create Spacecraft Sat Sat2\nSat.DateFormat = UTCGregorian\nSat.Epoch = '31 Foo 2025 25:61:00.000'\n"
            "Sat2.DateFormat = UTCGregorian\nSat2.Epoch = '30 Feb 2025 12:00:00.000'\nCreate Propagator P\n"
            "BeginMissionSequence\nPropagate P(Sat) {Sat.UTCGregorian = '31 Apr 2025 00:00:00.000'}\n"
            "Sat.TAIGregorian = '01 Jan 2025 24:00:00'\n")
    with pytest.raises(ScriptError) as err:
        check(parse_text(text, "ep.mission"))
    got = [(d.code, d.span.line, d.span.col) for d in err.value.diagnostics]
    assert got == [("E105", 3, 13), ("E105", 5, 14), ("E105", 8, 38), ("E105", 9, 20)]
    assert "unknown month 'Foo'" in err.value.diagnostics[0].message


def test_a_date_format_without_an_epoch_starts_at_gmats_default_epoch(tmp_path):
    # main: DateFormat = UTCGregorian with no Epoch failed ('21545' is not a Gregorian epoch);
    # GMAT's default epoch is 21545 TAIModJulian (2000-01-01 12:00:00 TAI = 11:59:28 UTC) in any format
    import missionseq

    script = tmp_path / "d.mission"
    script.write_text("Create Spacecraft Sat\nSat.DateFormat = UTCGregorian\nBeginMissionSequence\n")
    r = missionseq.load(script).run(out=tmp_path / "o")
    assert r["spacecraft"]["Sat"]["epoch_utc"] == "2000-01-01T11:59:28.000000"


def test_check_still_imports_no_numerics(tmp_path):
    script = tmp_path / "e.mission"
    script.write_text("Create Spacecraft Sat\nSat.DateFormat = UTCGregorian\nSat.Epoch = '30 Jun 2015 23:59:60.000'\n"
                      "BeginMissionSequence\n")
    code = ("import sys, missionseq.cli as c; rc = c.main(['check', sys.argv[1]]); "
            "print(rc, 'numpy' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code, str(script)], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.stdout.strip().endswith("0 False"), r.stdout + r.stderr
