"""Time scales (UTC, TAI, A1, TT, TDB) and GMAT's epoch formats.

The engine's internal epoch is **TDB seconds past J2000** (2000-01-01 12:00:00 TDB,
JD 2451545.0 TDB), a float. This module converts it to and from every Spacecraft epoch format
``<scale><representation>`` with scale in {A1, TAI, UTC, TT, TDB} and representation in
{ModJulian, Gregorian}, e.g. ``'UTCGregorian'`` or ``'TDBModJulian'``.

Definitions
-----------
* UTC <-> TAI: the project's leap-second table (:mod:`missionseq.time.leapseconds`), including
  the pre-1972 rate terms; UTC before 1961-01-01 raises :class:`TimeRangeError`.
* A1 = TAI + 0.0343817 s (GMAT ``GmatTimeConstants::A1_TAI_OFFSET``).
* TT = TAI + 32.184 s.
* TDB = TT + ``erfa.dtdb`` (Fairhead & Bretagnon series, observer at the geocentre; |TDB-TT| <
  1.7 ms). The inverse iterates ``TT = TDB - dtdb(TT)`` to round-off. GMAT itself uses a
  two-term approximation; the two differ by tens of microseconds (see docs).
* GMAT ModJulian = JD - 2430000.0 (so 21545.0 is 2000-01-01 12:00:00 of the scale).

Precision: epochs are carried internally as (whole days, seconds) pairs so that the only
rounding is the final float; round trips are far below 1 microsecond (see the tests).
"""
from __future__ import annotations

from typing import Sequence

import erfa
import numpy as np

from missionseq.time.calendar import format_clock, parse_gregorian, parse_iso
from missionseq.time.errors import TimeFormatError
from missionseq.time.leapseconds import LeapSecondTable, default_leap_seconds

__all__ = [
    "SCALES",
    "REPRESENTATIONS",
    "EPOCH_FORMATS",
    "J2000_JD",
    "GMAT_MJD_OFFSET",
    "A1_MINUS_TAI",
    "TT_MINUS_TAI",
    "parse_format",
    "to_tdb",
    "from_tdb",
    "convert",
    "jd_tdb_split",
    "tdb_minus_tt",
    "utc_iso",
    "from_utc_iso",
]

SCALES = ("A1", "TAI", "UTC", "TT", "TDB")
REPRESENTATIONS = ("ModJulian", "Gregorian")
EPOCH_FORMATS = tuple(s + r for s in SCALES for r in REPRESENTATIONS)

J2000_JD = 2451545.0          #: JD of J2000 (12:00 of 2000-01-01) in any scale
GMAT_MJD_OFFSET = 2430000.0   #: GMAT ModJulian = JD - 2430000.0
A1_MINUS_TAI = 0.0343817      #: s, GMAT's A1 - TAI
TT_MINUS_TAI = 32.184         #: s
DAY = 86400.0
_MJD_J2000_DAY = 51544        #: standard MJD of the calendar day of J2000 (J2000 = MJD 51544.5)
_GMAT_MJD_J2000 = 21545       #: GMAT ModJulian of J2000


# ----------------------------------------------------------------------------- formats
def parse_format(fmt: str) -> tuple[str, str]:
    """Split a GMAT epoch format name into ``(scale, representation)``.

    >>> parse_format('UTCGregorian')
    ('UTC', 'Gregorian')

    Raises
    ------
    TimeFormatError
        Unknown name; the message lists the valid ones.
    """
    for rep in REPRESENTATIONS:
        if isinstance(fmt, str) and fmt.endswith(rep) and fmt[: -len(rep)] in SCALES:
            return fmt[: -len(rep)], rep
    raise TimeFormatError(f"'{fmt}' is not an epoch format; valid formats: {', '.join(EPOCH_FORMATS)}")


# ---------------------------------------------------------------- (day, sec) helpers
# An epoch in a scale S is held as (day, sec): J2000_S + day*86400 s + sec, day an integer array.

def _split(t) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=np.float64)
    day = np.floor(t / DAY)
    sec = t - day * DAY              # exact
    return day.astype(np.int64), sec


def _join(day, sec) -> np.ndarray:
    return np.asarray(day, dtype=np.float64) * DAY + sec


def _tt_to_tdb(day, sec):
    return day, sec + erfa.dtdb(J2000_JD + np.asarray(day, dtype=np.float64), sec / DAY, 0.0, 0.0, 0.0, 0.0)


def _tdb_to_tt(day, sec):
    tt = sec
    for _ in range(3):  # contraction factor ~3e-10 per iteration
        tt = sec - erfa.dtdb(J2000_JD + np.asarray(day, dtype=np.float64), tt / DAY, 0.0, 0.0, 0.0, 0.0)
    return day, tt


def _tai_to_scale(day, sec, scale: str, leap: LeapSecondTable):
    """TAI (day, sec) -> (day, sec) in ``scale``; for UTC returns calendar ``(mjd, sod)``."""
    if scale == "TAI":
        return day, sec
    if scale == "A1":
        return day, sec + A1_MINUS_TAI
    if scale == "TT":
        return day, sec + TT_MINUS_TAI
    if scale == "TDB":
        return _tt_to_tdb(day, sec + TT_MINUS_TAI)
    if scale == "UTC":
        return leap.tai_to_utc(np.asarray(day) + _MJD_J2000_DAY, sec + 43200.0)
    raise TimeFormatError(f"unknown time scale '{scale}'")


def _scale_to_tai(a, b, scale: str, leap: LeapSecondTable):
    """Inverse of :func:`_tai_to_scale` (UTC input as calendar ``(mjd, sod)``)."""
    if scale == "TAI":
        return a, b
    if scale == "A1":
        return a, b - A1_MINUS_TAI
    if scale == "TT":
        return a, b - TT_MINUS_TAI
    if scale == "TDB":
        day, tt = _tdb_to_tt(a, b)
        return day, tt - TT_MINUS_TAI
    if scale == "UTC":
        mjd, sod_tai = leap.utc_to_tai(a, b)
        return mjd - _MJD_J2000_DAY, sod_tai - 43200.0
    raise TimeFormatError(f"unknown time scale '{scale}'")


def _rescale(a, b, src: str, dst: str, leap: LeapSecondTable):
    """(day, sec) in ``src`` -> the same instant in ``dst``, through TAI; the identity when the
    scales are equal (no round trip: TDB's TT inversion costs three series)."""
    if src == dst:
        return a, b
    day, sec = _scale_to_tai(a, b, src, leap)
    return _tai_to_scale(day, sec, dst, leap)


def _to_calendar(day, sec):
    """(day, sec) from J2000 -> calendar (mjd, sod) of a uniform (86400 s/day) scale."""
    x = np.asarray(sec, dtype=np.float64) + 43200.0
    carry = np.floor(x / DAY).astype(np.int64)
    return np.asarray(day, dtype=np.int64) + _MJD_J2000_DAY + carry, x - carry * DAY


def _from_calendar(mjd, sod):
    return np.asarray(mjd, dtype=np.int64) - _MJD_J2000_DAY, np.asarray(sod, dtype=np.float64) - 43200.0


def _mjd_to_pair(value, utc: bool):
    """GMAT ModJulian value(s) -> (day, sec) from J2000, or calendar (mjd, sod) for UTC."""
    v = np.asarray(value, dtype=np.float64)
    vi = np.floor(v)
    vf = v - vi                                        # exact, [0, 1)
    if utc:
        # MJD_std = v + 29999.5 ; GMAT days start at noon
        upper = vf >= 0.5
        mjd = vi.astype(np.int64) + 29999 + upper
        sod = np.where(upper, vf - 0.5, vf + 0.5) * DAY
        return mjd, sod
    return vi.astype(np.int64) - _GMAT_MJD_J2000, vf * DAY


def _pair_to_mjd(a, b, utc: bool):
    if utc:  # calendar (mjd, sod) -> GMAT ModJulian
        return (np.asarray(a, dtype=np.float64) - 30000.0) + (np.asarray(b) / DAY + 0.5)
    return (np.asarray(a, dtype=np.float64) + _GMAT_MJD_J2000) + np.asarray(b) / DAY


def _parse_mjd_text(text: str):
    """Parse a ModJulian given as text, keeping the integer and fraction parts apart."""
    s = text.strip()
    try:
        value = float(s)
    except ValueError:
        raise TimeFormatError(f"'{text}' is not a ModJulian epoch (a number of days)") from None
    if not np.isfinite(value):
        raise TimeFormatError(f"'{text}' is not a finite ModJulian epoch")
    return value


def _check_utc_day(mjd, sod, leap: LeapSecondTable, text) -> None:
    length = leap.day_length(mjd)
    if np.any(sod >= length):
        raise TimeFormatError(f"'{text}': this UTC day has no such second (day length {float(np.max(length)):.6f} s)")


def _is_strings(value) -> bool:
    return isinstance(value, str) or (
        isinstance(value, (list, tuple, np.ndarray)) and len(value) > 0
        and all(isinstance(v, (str, np.str_)) for v in np.ravel(np.asarray(value, dtype=object))))


# ------------------------------------------------------------------------------ API
#: Results of scalar conversions with the default leap-second table, by (value, format[, decimals]):
#: a solver pass converts the same stopping epochs (``T0 + 9``) every time, and one conversion
#: costs four ``erfa.dtdb`` series. The functions are pure, so a hit returns the same float.
_MEMO_TO: dict = {}
_MEMO_FROM: dict = {}
_MEMO_SIZE = 4096


def _memo_key(value, fmt, *extra):
    """Key of a memoizable scalar call (a finite float; None otherwise)."""
    if isinstance(value, float) and value == value and abs(value) != float("inf") and isinstance(fmt, str):
        return (float(value), fmt) + extra
    return None


def _remember(memo: dict, key, result):
    if len(memo) >= _MEMO_SIZE:
        memo.clear()
    memo[key] = result
    return result


def to_tdb(value, fmt: str, leap: LeapSecondTable | None = None):
    """Convert an epoch in GMAT format ``fmt`` to TDB seconds past J2000.

    Parameters
    ----------
    value : float, str, or sequence/array of them
        ModJulian day number(s) (float or numeric text) or Gregorian text(s)
        ``'DD Mon YYYY HH:MM:SS.sss'``.
    fmt : str
        One of :data:`EPOCH_FORMATS`, e.g. ``'UTCGregorian'``, ``'A1ModJulian'``.
    leap : LeapSecondTable, optional
        Leap-second table; the project's own by default.

    Returns
    -------
    float or ndarray
        TDB seconds past J2000 [s] (array shaped like ``value`` for array input).

    Raises
    ------
    TimeFormatError
        Unknown format or unreadable value.
    TimeRangeError
        UTC epoch before 1961-01-01 (start of the leap-second table).
    """
    key = _memo_key(value, fmt) if leap is None else None
    if key is not None:
        hit = _MEMO_TO.get(key)
        if hit is not None:
            return hit
        return _remember(_MEMO_TO, key, _to_tdb(value, fmt, None))
    return _to_tdb(value, fmt, leap)


def _to_tdb(value, fmt: str, leap: LeapSecondTable | None):
    leap = leap or default_leap_seconds()
    scale, rep = parse_format(fmt)
    scalar = np.ndim(value) == 0
    if rep == "Gregorian":
        texts = [value] if scalar else list(np.ravel(np.asarray(value, dtype=object)))
        pairs = [parse_gregorian(str(s)) if isinstance(s, (str, np.str_)) else _bad_greg(s) for s in texts]
        mjd = np.array([p[0] for p in pairs], dtype=np.int64)
        sod = np.array([p[1] for p in pairs], dtype=np.float64)
        if scale == "UTC":
            _check_utc_day(mjd, sod, leap, value)
            a, b = mjd, sod
        else:
            if np.any(sod >= DAY):
                raise TimeFormatError(f"'{value}': second 60 exists only in UTC (leap second)")
            a, b = _from_calendar(mjd, sod)
        shape = () if scalar else np.shape(value)
    else:
        if scalar and isinstance(value, (str, np.str_)):
            v = _parse_mjd_text(str(value))
        elif _is_strings(value):
            v = np.array([_parse_mjd_text(str(s)) for s in np.ravel(np.asarray(value, dtype=object))])
        else:
            v = np.asarray(value, dtype=np.float64)
            if not np.all(np.isfinite(v)):
                raise TimeFormatError("ModJulian epoch is not finite")
        a, b = _mjd_to_pair(v, utc=(scale == "UTC"))
        shape = np.shape(value)
    day, sec = _rescale(a, b, scale, "TDB", leap)
    t = _join(day, sec).reshape(shape)
    return float(t) if scalar else t


def _bad_greg(value):
    raise TimeFormatError(f"{value!r} is not a Gregorian epoch text")


def from_tdb(t, fmt: str, decimals: int = 3, leap: LeapSecondTable | None = None):
    """Convert TDB seconds past J2000 to GMAT epoch format ``fmt``.

    Parameters
    ----------
    t : float or array_like
        TDB seconds past J2000 [s].
    fmt : str
        One of :data:`EPOCH_FORMATS`.
    decimals : int
        Decimals of the seconds in Gregorian text (GMAT writes 3; use 6 or more for a round trip
        to 1 microsecond). Ignored for ModJulian.
    leap : LeapSecondTable, optional
        Leap-second table; the project's own by default.

    Returns
    -------
    float, str, ndarray or list of str
        ModJulian value(s) (GMAT: JD - 2430000.0) or Gregorian text(s).
    """
    key = _memo_key(t, fmt, decimals) if leap is None else None
    if key is not None:
        hit = _MEMO_FROM.get(key)
        if hit is not None:
            return hit
        return _remember(_MEMO_FROM, key, _from_tdb(t, fmt, decimals, None))
    return _from_tdb(t, fmt, decimals, leap)


def _from_tdb(t, fmt: str, decimals: int, leap: LeapSecondTable | None):
    leap = leap or default_leap_seconds()
    scale, rep = parse_format(fmt)
    scalar = np.ndim(t) == 0
    day, sec = _split(np.asarray(t, dtype=np.float64))
    a, b = _rescale(day, sec, "TDB", scale, leap)
    if rep == "ModJulian":
        v = _pair_to_mjd(a, b, utc=(scale == "UTC"))
        return float(v) if scalar else v
    if scale == "UTC":
        texts = _format_utc(a, b, decimals, leap, iso=False)
    else:
        mjd, sod = _to_calendar(a, b)
        texts = [format_clock(int(m), float(s), DAY, decimals, iso=False)
                 for m, s in zip(np.ravel(mjd), np.ravel(sod))]
    return texts[0] if scalar else texts


def _format_utc(mjd, sod, decimals: int, leap: LeapSecondTable, iso: bool) -> list[str]:
    mjd = np.ravel(mjd)
    length = np.ravel(np.broadcast_to(leap.day_length(mjd), mjd.shape))
    return [format_clock(int(m), float(s), float(L), decimals, iso=iso)
            for m, s, L in zip(mjd, np.ravel(sod), length)]


def convert(value, from_fmt: str, to_fmt: str, decimals: int = 3, leap: LeapSecondTable | None = None):
    """Convert an epoch between two GMAT formats (through TDB seconds past J2000)."""
    return from_tdb(to_tdb(value, from_fmt, leap), to_fmt, decimals, leap)


def jd_tdb_split(t) -> tuple:
    """Two-float TDB Julian date ``(jd0, frac)`` of TDB seconds past J2000 (for jplephem/erfa).

    ``jd0 = 2451545.0 + n`` (whole days from J2000, i.e. a TDB noon) and ``frac`` in [0, 1) day;
    ``(jd0, frac)`` carries the full precision of ``t`` (a single float JD would lose ~40 us,
    about a metre on the Earth's heliocentric position). Arrays broadcast.
    """
    day, sec = _split(t)
    jd0 = J2000_JD + day.astype(np.float64)
    frac = sec / DAY
    if np.ndim(t) == 0:
        return float(jd0), float(frac)
    return jd0, frac


def tdb_minus_tt(t):
    """TDB - TT [s] at TDB seconds past J2000 ``t`` (``erfa.dtdb``, geocentre)."""
    day, sec = _split(t)
    _, tt = _tdb_to_tt(day, sec)
    out = sec - tt
    return float(out) if np.ndim(t) == 0 else out


def tt_seconds(t):
    """TT seconds past J2000 (a uniform scale, the rate of TAI and GMAT's A.1) at TDB seconds ``t``."""
    day, sec = _split(t)
    d, tt = _tdb_to_tt(day, sec)
    out = _join(d, tt)
    return float(out) if np.ndim(t) == 0 else out


def tdb_from_tt_seconds(tt):
    """TDB seconds past J2000 at TT seconds past J2000 ``tt`` (inverse of :func:`tt_seconds`)."""
    day, sec = _split(tt)
    d, tdb = _tt_to_tdb(day, sec)
    out = _join(d, tdb)
    return float(out) if np.ndim(tt) == 0 else out


def utc_iso(t, decimals: int = 6, leap: LeapSecondTable | None = None):
    """UTC ISO 8601 text ``'2022-11-16T08:30:00.000000'`` of TDB seconds past J2000 (run.json, OEM)."""
    leap = leap or default_leap_seconds()
    scalar = np.ndim(t) == 0
    day, sec = _split(np.asarray(t, dtype=np.float64))
    mjd, sod = _rescale(day, sec, "TDB", "UTC", leap)
    texts = _format_utc(mjd, sod, decimals, leap, iso=True)
    return texts[0] if scalar else texts


def from_utc_iso(text: str | Sequence[str], leap: LeapSecondTable | None = None):
    """TDB seconds past J2000 of UTC ISO 8601 text(s) (inverse of :func:`utc_iso`)."""
    leap = leap or default_leap_seconds()
    scalar = isinstance(text, str)
    texts = [text] if scalar else list(text)
    pairs = [parse_iso(s) for s in texts]
    mjd = np.array([p[0] for p in pairs], dtype=np.int64)
    sod = np.array([p[1] for p in pairs], dtype=np.float64)
    _check_utc_day(mjd, sod, leap, text)
    day, sec = _rescale(mjd, sod, "UTC", "TDB", leap)
    t = _join(day, sec)
    return float(t[0]) if scalar else t
