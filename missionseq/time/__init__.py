"""Time scales and epoch formats.

Internal epoch: TDB seconds past J2000 (2000-01-01 12:00:00 TDB = JD 2451545.0 TDB), a float.
See :mod:`missionseq.time.scales` for the definitions (UTC from the project's leap-second table,
A1 = TAI + 0.0343817 s, TT = TAI + 32.184 s, TDB = TT + erfa.dtdb).
"""
from missionseq.time.errors import TimeError, TimeFormatError, TimeRangeError
from missionseq.time.leapseconds import LeapSecondTable, default_leap_seconds
from missionseq.time.scales import (
    A1_MINUS_TAI,
    EPOCH_FORMATS,
    GMAT_MJD_OFFSET,
    J2000_JD,
    REPRESENTATIONS,
    SCALES,
    TT_MINUS_TAI,
    convert,
    from_tdb,
    from_utc_iso,
    jd_tdb_split,
    parse_format,
    tdb_from_tt_seconds,
    tdb_minus_tt,
    tt_seconds,
    to_tdb,
    utc_iso,
)

__all__ = [
    "A1_MINUS_TAI", "EPOCH_FORMATS", "GMAT_MJD_OFFSET", "J2000_JD", "REPRESENTATIONS", "SCALES",
    "TT_MINUS_TAI", "LeapSecondTable", "TimeError", "TimeFormatError", "TimeRangeError",
    "convert", "default_leap_seconds", "from_tdb", "from_utc_iso", "jd_tdb_split", "parse_format",
    "tdb_from_tt_seconds", "tdb_minus_tt", "tt_seconds", "to_tdb", "utc_iso",
]
