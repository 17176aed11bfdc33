"""Leap-second table: the project's copy against the USNO file and against ERFA's own table."""
from __future__ import annotations

import re
from pathlib import Path

import erfa
import numpy as np
import pytest

from missionseq.time import TimeRangeError, default_leap_seconds
from missionseq.time.calendar import civil_from_mjd, mjd_from_civil

USNO = Path(__file__).resolve().parents[3] / "shared" / "data" / "tai-utc.dat"
_MONTHS = "JAN FEB MAR APR MAY JUN JUL AUG SEP OCT NOV DEC".split()


@pytest.mark.skipif(not USNO.exists(), reason="USNO tai-utc.dat (shared/data) not present")
def test_project_table_reproduces_usno_file_row_by_row():
    rx = re.compile(r"(\d{4})\s+([A-Z]{3})\s+(\d+)\s*=JD\s*([\d.]+)\s+TAI-UTC=\s*([\d.]+)\s*S"
                    r"\s*\+\s*\(MJD\s*-\s*([\d.]+)\s*\)\s*X\s*([\d.]+)")
    rows = [rx.search(line).groups() for line in USNO.read_text().splitlines() if line.strip()]
    table = default_leap_seconds()
    assert len(rows) == len(table.mjd_start)
    for i, (y, mon, d, jd, a, ref, rate) in enumerate(rows):
        assert table.mjd_start[i] == round(float(jd) - 2400000.5)
        assert table.mjd_start[i] == mjd_from_civil(int(y), _MONTHS.index(mon) + 1, int(d))
        assert table.offset_s[i] == float(a)
        assert table.mjd_ref[i] == float(ref)
        assert table.rate_s_per_day[i] == float(rate)


@pytest.mark.parametrize("date, expected", [
    ((1972, 1, 1), 10.0), ((1999, 1, 1), 32.0), ((1998, 12, 31), 31.0), ((2006, 1, 1), 33.0),
    ((2012, 7, 1), 35.0), ((2017, 1, 1), 37.0), ((2020, 6, 15), 37.0),
])
def test_known_tai_minus_utc(date, expected):
    # IERS Bulletin C values
    assert default_leap_seconds().tai_minus_utc(mjd_from_civil(*date), 0.0) == expected


def test_agrees_with_erfa_builtin_table_at_every_step_1961_2017():
    table = default_leap_seconds()
    for mjd in table.mjd_start:
        for day in (int(mjd) - 1, int(mjd)):
            if day < table.first_mjd:
                continue
            y, m, d = civil_from_mjd(day)
            for fd in (0.0, 0.5, 0.999):
                ours = float(table.tai_minus_utc(day, fd * 86400.0))
                assert ours == pytest.approx(erfa.dat(y, m, d, fd), abs=1e-9), (y, m, d, fd)


def test_leap_second_days_have_86401_seconds():
    table = default_leap_seconds()
    assert table.day_length(mjd_from_civil(2016, 12, 31)) == 86401.0
    assert table.day_length(mjd_from_civil(2015, 6, 30)) == 86401.0
    assert table.day_length(mjd_from_civil(2016, 12, 30)) == 86400.0
    # 1972-01-01 step after the last rate interval: 10 - (4.2131700 + 2191 * 0.002592) s
    assert table.day_length(mjd_from_civil(1971, 12, 31)) == pytest.approx(86400.0 + 0.107758, abs=1e-6)


def test_utc_before_table_is_a_range_error_naming_the_epoch():
    with pytest.raises(TimeRangeError, match="1960-12-31"):
        default_leap_seconds().tai_minus_utc(mjd_from_civil(1960, 12, 31))


def test_tai_to_utc_inverts_utc_to_tai_across_steps():
    table = default_leap_seconds()
    rng = np.random.default_rng(1)
    mjd = rng.integers(37300, 62000, 5000)
    sod = rng.uniform(0.0, 86400.0, mjd.size)
    d_tai, s_tai = table.utc_to_tai(mjd, sod)
    back_d, back_s = table.tai_to_utc(d_tai, s_tai)
    assert np.array_equal(back_d, mjd)
    assert np.max(np.abs(back_s - sod)) < 1e-9
