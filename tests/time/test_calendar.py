"""Calendar arithmetic and epoch texts."""
from __future__ import annotations

import datetime as dt

import erfa
import numpy as np
import pytest

from missionseq.time import TimeFormatError
from missionseq.time.calendar import civil_from_mjd, format_clock, mjd_from_civil, parse_gregorian, parse_iso


def test_mjd_from_civil_matches_erfa_and_inverse():
    rng = np.random.default_rng(2)
    for mjd in rng.integers(-100000, 150000, 300):
        y, m, d = civil_from_mjd(int(mjd))
        j1, j2 = erfa.cal2jd(y, m, d)
        assert j1 + j2 - 2400000.5 == mjd
        assert mjd_from_civil(y, m, d) == mjd


def test_mjd_from_civil_vectorized_matches_datetime():
    days = np.arange(0, 40000, 37)
    base = dt.date(1950, 1, 1)
    dates = [base + dt.timedelta(days=int(k)) for k in days]
    y, m, d = (np.array([getattr(x, a) for x in dates]) for a in ("year", "month", "day"))
    assert np.array_equal(mjd_from_civil(y, m, d), days + 33282)  # MJD of 1950-01-01 = 33282


@pytest.mark.parametrize("text, sod", [
    ("01 Jan 2000 11:59:28.000", 43168.0),
    ("01 Jan 2000 11:59:28", 43168.0),
    ("1 Jan 2000 11:59:28.5", 43168.5),
    ("01 jan 2000 11:59:28.123456789", 43168.123456789),
])
def test_parse_gregorian_accepts_gmat_text(text, sod):
    mjd, s = parse_gregorian(text)
    assert mjd == 51544
    assert s == pytest.approx(sod, abs=1e-12)


@pytest.mark.parametrize("text", [
    "2000-01-01 11:59:28", "01 Jan 00 11:59:28.000", "32 Jan 2000 00:00:00.000",
    "29 Feb 2001 00:00:00.000", "01 Foo 2000 00:00:00.000", "01 Jan 2000 24:00:00.000",
    "01 Jan 2000 12:60:00.000", "01 Jan 2000 12:00:60.000", "",
])
def test_parse_gregorian_rejects_bad_text(text):
    with pytest.raises(TimeFormatError):
        parse_gregorian(text)


def test_leap_year_rules():
    assert parse_gregorian("29 Feb 2000 00:00:00.000")[0] == mjd_from_civil(2000, 3, 1) - 1
    with pytest.raises(TimeFormatError):
        parse_gregorian("29 Feb 1900 00:00:00.000")


def test_format_rounds_and_carries():
    assert format_clock(51544, 43168.0004999, 86400.0, 3, iso=False) == "01 Jan 2000 11:59:28.000"
    assert format_clock(51544, 86399.9996, 86400.0, 3, iso=False) == "02 Jan 2000 00:00:00.000"
    assert format_clock(57753, 86400.25, 86401.0, 3, iso=False) == "31 Dec 2016 23:59:60.250"
    assert format_clock(57753, 86400.9996, 86401.0, 3, iso=True) == "2017-01-01T00:00:00.000"


def test_parse_iso():
    assert parse_iso("2022-11-16T08:30:00.000000") == (mjd_from_civil(2022, 11, 16), 30600.0)
    assert parse_iso("2022-11-16T08:30:00Z")[1] == 30600.0
    with pytest.raises(TimeFormatError):
        parse_iso("16 Nov 2022 08:30:00")
