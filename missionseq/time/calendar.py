"""Proleptic Gregorian calendar arithmetic and the epoch texts GMAT and CCSDS use.

* GMAT Gregorian: ``'DD Mon YYYY HH:MM:SS.sss'`` (e.g. ``'01 Jan 2000 11:59:28.000'``); parsed
  with any number of decimals (or none), written with 3 by default, as GMAT does.
* ISO 8601 (run.json, CCSDS OEM): ``'YYYY-MM-DDTHH:MM:SS.ffffff'`` (a trailing ``Z`` is accepted).

Days are standard Modified Julian Day numbers (JD - 2400000.5 at 00:00), integers; times of day
are seconds ``sod``. Nothing here knows about time scales; :mod:`missionseq.time.scales` does.
"""
from __future__ import annotations

import re

import numpy as np

from missionseq.time.errors import TimeFormatError

__all__ = [
    "MONTHS",
    "mjd_from_civil",
    "civil_from_mjd",
    "parse_gregorian",
    "parse_iso",
    "format_clock",
]

MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")
_MONTH_INDEX = {m.lower(): i + 1 for i, m in enumerate(MONTHS)}
_MJD_OF_1970 = 40587  # MJD of 1970-01-01

_GREG_RE = re.compile(
    r"^\s*(\d{1,2})\s+([A-Za-z]{3})\s+(\d{4})\s+(\d{1,2}):(\d{2}):(\d{2})(?:\.(\d*))?\s*$")
_ISO_RE = re.compile(
    r"^\s*(\d{4})-(\d{2})-(\d{2})[T ](\d{2}):(\d{2}):(\d{2})(?:\.(\d*))?Z?\s*$")


def mjd_from_civil(year, month, day):
    """Standard MJD of ``year-month-day`` 00:00 (proleptic Gregorian). Integer arrays broadcast.

    Uses H. Hinnant's ``days_from_civil`` algorithm (exact integer arithmetic).
    """
    y = np.asarray(year, dtype=np.int64) - (np.asarray(month) <= 2)
    m = np.asarray(month, dtype=np.int64)
    d = np.asarray(day, dtype=np.int64)
    era = np.floor_divide(y, 400)
    yoe = y - era * 400
    mp = (m + 9) % 12
    doy = (153 * mp + 2) // 5 + d - 1
    doe = yoe * 365 + yoe // 4 - yoe // 100 + doy
    days = era * 146097 + doe - 719468
    out = days + _MJD_OF_1970
    return int(out) if out.ndim == 0 else out


def civil_from_mjd(mjd):
    """``(year, month, day)`` of standard MJD day number(s) ``mjd`` (inverse of :func:`mjd_from_civil`)."""
    z = np.asarray(mjd, dtype=np.int64) - _MJD_OF_1970 + 719468
    era = np.floor_divide(z, 146097)
    doe = z - era * 146097
    yoe = (doe - doe // 1460 + doe // 36524 - doe // 146096) // 365
    y = yoe + era * 400
    doy = doe - (365 * yoe + yoe // 4 - yoe // 100)
    mp = (5 * doy + 2) // 153
    d = doy - (153 * mp + 2) // 5 + 1
    m = np.where(mp < 10, mp + 3, mp - 9)
    y = y + (m <= 2)
    if np.ndim(y) == 0:
        return int(y), int(m), int(d)
    return y, m, d


def _days_in_month(year: int, month: int) -> int:
    return mjd_from_civil(year + (month == 12), month % 12 + 1, 1) - mjd_from_civil(year, month, 1)


def _clock(text: str, y: int, mo: int, d: int, hh: str, mm: str, ss: str, frac: str | None):
    """Validate fields and return ``(mjd, sod)``; the caller checks ``sod`` against the day length."""
    h, mi, s = int(hh), int(mm), int(ss)
    if not 1 <= mo <= 12 or not 1 <= d <= _days_in_month(y, mo):
        raise TimeFormatError(f"'{text}': no such calendar date")
    if h > 23 or mi > 59 or s > 60 or (s == 60 and (h, mi) != (23, 59)):
        raise TimeFormatError(f"'{text}': time of day out of range (HH 0-23, MM 0-59, SS 0-59; "
                              "SS = 60 only at 23:59 of a leap-second day)")
    fraction = float("0." + frac) if frac else 0.0
    return mjd_from_civil(y, mo, d), h * 3600.0 + mi * 60.0 + s + fraction


def parse_gregorian(text: str) -> tuple[int, float]:
    """Parse GMAT's ``'DD Mon YYYY HH:MM:SS.sss'`` into ``(mjd, sod)``.

    The month is a three-letter English abbreviation (any case); the seconds may have any number
    of decimals or none. ``SS = 60`` is accepted at 23:59 (a leap second; whether the day really
    has one is checked by the UTC conversion).

    Raises
    ------
    TimeFormatError
        Text not in that format or not a calendar date.
    """
    m = _GREG_RE.match(text) if isinstance(text, str) else None
    if m is None:
        raise TimeFormatError(
            f"'{text}' is not a Gregorian epoch; expected 'DD Mon YYYY HH:MM:SS.sss', "
            "for example '01 Jan 2000 11:59:28.000'")
    dd, mon, yyyy, hh, mm, ss, frac = m.groups()
    month = _MONTH_INDEX.get(mon.lower())
    if month is None:
        raise TimeFormatError(f"'{text}': unknown month '{mon}' (use {', '.join(MONTHS)})")
    return _clock(text, int(yyyy), month, int(dd), hh, mm, ss, frac)


def parse_iso(text: str) -> tuple[int, float]:
    """Parse ISO 8601 ``'YYYY-MM-DDTHH:MM:SS[.f...][Z]'`` into ``(mjd, sod)``."""
    m = _ISO_RE.match(text) if isinstance(text, str) else None
    if m is None:
        raise TimeFormatError(f"'{text}' is not an ISO 8601 epoch 'YYYY-MM-DDTHH:MM:SS.ffffff'")
    yyyy, mo, dd, hh, mm, ss, frac = m.groups()
    return _clock(text, int(yyyy), int(mo), int(dd), hh, mm, ss, frac)


def format_clock(mjd: int, sod: float, day_length: float, decimals: int, iso: bool) -> str:
    """Write day ``mjd`` and seconds of day ``sod`` as GMAT Gregorian or ISO text.

    ``sod`` is rounded to ``decimals`` places (round half to even on the scaled value); a value
    that rounds up to the day's end carries into the next day. ``day_length`` is the day's length
    in seconds (86400, or 86401 for a UTC day ending in a leap second), so seconds past 86400
    print as ``23:59:60.x``.
    """
    if decimals < 0 or decimals > 9:
        raise ValueError("decimals must be in 0..9")
    scale = 10 ** decimals
    units = int(round(float(sod) * scale))
    day_units = int(round(day_length * scale))
    if units >= day_units:
        mjd, units = mjd + 1, units - day_units
    whole, frac = divmod(units, scale)
    if whole >= 86400:  # inside a leap second
        h, mi, s = 23, 59, 60 + (whole - 86400)
    else:
        h, rem = divmod(whole, 3600)
        mi, s = divmod(rem, 60)
    y, mo, d = civil_from_mjd(mjd)
    if not 0 <= y <= 9999:
        raise TimeFormatError(f"year {y} cannot be written as a four-digit Gregorian year")
    sec = f"{s:02d}" + (f".{frac:0{decimals}d}" if decimals else "")
    if iso:
        return f"{y:04d}-{mo:02d}-{d:02d}T{h:02d}:{mi:02d}:{sec}"
    return f"{d:02d} {MONTHS[mo - 1]} {y:04d} {h:02d}:{mi:02d}:{sec}"
