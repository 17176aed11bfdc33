"""Epoch literals the checker can judge without numerics: pure-Python calendar arithmetic.

``missionseq check`` must reject every epoch that ``missionseq run`` would reject, but the
language front end imports no numerics (an import-linter contract), so this module repeats the
calendar rules of :mod:`missionseq.time.calendar` with the standard library:

* a ``*Gregorian`` epoch is the text ``'DD Mon YYYY HH:MM:SS.sss'`` (any number of decimals or
  none, month a three-letter English abbreviation in any case), a real calendar date, HH 0-23,
  MM 0-59, SS 0-59, and SS = 60 only at 23:59 of a day that ends with a leap second (read from
  the project's leap-second table ``missionseq/data/tai-utc.dat``);
* a ``*ModJulian`` epoch is a finite number (GMAT's Modified Julian Date, JD - 2430000);
* a UTC epoch is not before 1961-01-01, the first entry of the leap-second table (UTC is not
  defined before it).

``tests/lang/test_epoch_literals.py`` checks these rules against :func:`missionseq.time.to_tdb`.
"""
from __future__ import annotations

import calendar
import math
import re
from functools import lru_cache
from importlib import resources

__all__ = ["epoch_problem", "gregorian_problem"]

_MONTHS = ("jan", "feb", "mar", "apr", "may", "jun", "jul", "aug", "sep", "oct", "nov", "dec")
_GREG_RE = re.compile(
    r"^\s*(\d{1,2})\s+([A-Za-z]{3})\s+(\d{4})\s+(\d{1,2}):(\d{2}):(\d{2})(?:\.(\d*))?\s*$")
#: First day of the leap-second table (standard MJD of 1961-01-01); GMAT ModJulian = MJD - 29999.5.
_UTC_FIRST_MJD = 37300
_GMAT_MJD_MINUS_MJD = -29999.5


def _mjd(year: int, month: int, day: int) -> int:
    """Standard MJD of a proleptic Gregorian date (H. Hinnant's days_from_civil, as the run uses)."""
    y = year - (month <= 2)
    era = y // 400
    yoe = y - era * 400
    doy = (153 * ((month + 9) % 12) + 2) // 5 + day - 1
    doe = yoe * 365 + yoe // 4 - yoe // 100 + doy
    return era * 146097 + doe - 719468 + 40587


def _days_in_month(year: int, month: int) -> int:
    if month == 2:
        return 29 if calendar.isleap(year) else 28
    return 30 if month in (4, 6, 9, 11) else 31


@lru_cache(maxsize=1)
def _leap_second_days() -> frozenset[int]:
    """Standard MJDs of the days that end with a leap second (each row from 1972-07-01 on starts
    the day after one)."""
    text = resources.files("missionseq").joinpath("data", "tai-utc.dat").read_text(encoding="utf-8")
    days = set()
    for line in text.splitlines():
        cols = line.split()
        if not cols or line.lstrip().startswith("#"):
            continue
        mjd = int(cols[1])
        if mjd > 41317:  # after 1972-01-01, where UTC steps by whole leap seconds
            days.add(mjd - 1)
    return frozenset(days)


def gregorian_problem(text: str, scale: str = "") -> str | None:
    """Why ``text`` is not a valid GMAT Gregorian epoch in ``scale`` (``"UTC"``, ``"TAI"``, ...), or None."""
    m = _GREG_RE.match(text)
    if m is None:
        return (f"'{text}' is not a Gregorian epoch; expected 'DD Mon YYYY HH:MM:SS.sss', "
                "for example '01 Jan 2000 11:59:28.000'")
    dd, mon, yyyy, hh, mi, ss, _frac = m.groups()
    if mon.lower() not in _MONTHS:
        return f"'{text}': unknown month '{mon}' (use {', '.join(x.capitalize() for x in _MONTHS)})"
    y, mo, d, h, minute, s = int(yyyy), _MONTHS.index(mon.lower()) + 1, int(dd), int(hh), int(mi), int(ss)
    if not 1 <= d <= _days_in_month(y, mo):
        return f"'{text}': no such calendar date"
    if h > 23 or minute > 59 or s > 60 or (s == 60 and (h, minute) != (23, 59)):
        return (f"'{text}': time of day out of range (HH 0-23, MM 0-59, SS 0-59; "
                "SS = 60 only at 23:59 of a leap-second day)")
    mjd = _mjd(y, mo, d)
    if scale == "UTC":
        if mjd < _UTC_FIRST_MJD:
            return f"'{text}': UTC is not defined before 1961-01-01 (the start of the leap-second table)"
        if s == 60 and mjd not in _leap_second_days():
            return f"'{text}': this UTC day has no leap second (no such second)"
    elif s == 60:
        return f"'{text}': only a UTC day can have a 61st second"
    return None


def epoch_problem(value: object, fmt: str) -> str | None:
    """Why the literal ``value`` (a ``str`` or a ``float``) is not an epoch in format ``fmt``
    (``'UTCGregorian'``, ``'TAIModJulian'``, ...), or None if it is one."""
    scale = fmt[:3] if fmt[:3] in ("UTC", "TAI", "TDB") else fmt[:2]
    if fmt.endswith("Gregorian"):
        if not isinstance(value, str):
            return f"a {fmt} epoch is a quoted date like '01 Jan 2000 11:59:28.000', not a number"
        return gregorian_problem(value, scale)
    if isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            return f"a {fmt} epoch is a number (days), not '{value}'"
    else:
        number = float(value)
    if not math.isfinite(number):
        return f"a {fmt} epoch must be a finite number, not {value}"
    if scale == "UTC" and number - _GMAT_MJD_MINUS_MJD < _UTC_FIRST_MJD:
        return (f"UTCModJulian {value} is before 1961-01-01 ({_UTC_FIRST_MJD + _GMAT_MJD_MINUS_MJD:g}), "
                "where UTC is not defined")
    return None
