"""The leap-second table (TAI - UTC) and the UTC <-> TAI conversion it drives.

The table is the project's own copy, ``missionseq/data/tai-utc.dat`` (source: USNO
``tai-utc.dat`` as distributed with NASA GMAT). ERFA's built-in table (``erfa.dat``) is *not*
used for conversions; ``tests/time/test_leapseconds.py`` checks that both agree.

UTC is represented on the calendar as ``(mjd, sod)``: the standard Modified Julian Day number
(integer, JD - 2400000.5 at 00:00 UTC) and the seconds of that UTC day, ``0 <= sod < day_length``.
A day that ends with a leap second has 86401 s (``sod`` in [86400, 86401) is ``23:59:60.x``);
before 1972 the day lengths are not whole seconds (rate terms and 0.05-0.1 s steps).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np

from missionseq.time.errors import TimeRangeError

__all__ = ["LeapSecondTable", "default_leap_seconds"]

SECONDS_PER_DAY = 86400.0
_DATA_FILE = "tai-utc.dat"


@dataclass(frozen=True, eq=False)
class LeapSecondTable:
    """TAI - UTC as a step function (with the pre-1972 linear rates).

    Attributes
    ----------
    mjd_start : int64[n]
        Standard MJD (UTC) of 00:00 UTC of the first day each row applies to, increasing.
    offset_s : float64[n]
        Constant term of TAI - UTC [s].
    mjd_ref : float64[n]
        Reference MJD of the rate term [day].
    rate_s_per_day : float64[n]
        Rate term [s/day]; zero from 1972 on.
    source : str
        Where the table came from (the file header's first source line).
    """

    mjd_start: np.ndarray
    offset_s: np.ndarray
    mjd_ref: np.ndarray
    rate_s_per_day: np.ndarray
    source: str = ""

    @classmethod
    def from_text(cls, text: str, source: str = "") -> "LeapSecondTable":
        """Parse the project format (``date mjd_start offset_s mjd_ref rate`` rows, ``#`` comments)."""
        rows = []
        for line in text.splitlines():
            line = line.strip()
            if not line or line.startswith("#"):
                if not source and line.lower().startswith("# source:"):
                    source = line[2:].strip()
                continue
            parts = line.split()
            rows.append((int(parts[1]), float(parts[2]), float(parts[3]), float(parts[4])))
        if not rows:
            raise ValueError("leap-second table has no rows")
        arr = list(zip(*rows))
        mjd = np.array(arr[0], dtype=np.int64)
        if np.any(np.diff(mjd) <= 0):
            raise ValueError("leap-second table rows are not in increasing date order")
        fields = [mjd] + [np.array(a, dtype=np.float64) for a in arr[1:]]
        for f in fields:
            f.setflags(write=False)
        return cls(*fields, source=source)

    # ------------------------------------------------------------------ lookups
    @property
    def first_mjd(self) -> int:
        """First UTC day (standard MJD) the table covers."""
        return int(self.mjd_start[0])

    def _row(self, mjd: np.ndarray) -> np.ndarray:
        idx = np.searchsorted(self.mjd_start, mjd, side="right") - 1
        if np.any(idx < 0):
            bad = np.asarray(mjd)[idx < 0].ravel()[0]
            raise TimeRangeError(
                f"UTC epoch at MJD {int(bad)} ({_mjd_text(int(bad))}) is before the first entry of the "
                f"leap-second table ({_mjd_text(self.first_mjd)}); UTC is not defined there")
        return idx

    def tai_minus_utc(self, mjd, sod=0.0):
        """TAI - UTC [s] at UTC day ``mjd`` (standard MJD, integer) and seconds of day ``sod``.

        Broadcasts over arrays. Raises :class:`TimeRangeError` before 1961-01-01.
        """
        mjd = np.asarray(mjd, dtype=np.int64)
        sod = np.asarray(sod, dtype=np.float64)
        i = self._row(mjd)
        return self.offset_s[i] + ((mjd - self.mjd_ref[i]) + sod / SECONDS_PER_DAY) * self.rate_s_per_day[i]

    def day_length(self, mjd):
        """Length [s] of UTC day ``mjd``: 86400 plus the step at its end (86401 for a leap second)."""
        mjd = np.asarray(mjd, dtype=np.int64)
        at_end = self.tai_minus_utc(mjd, SECONDS_PER_DAY)   # raises first for a day before the table
        return SECONDS_PER_DAY + self.tai_minus_utc(mjd + 1, 0.0) - at_end

    # -------------------------------------------------------------- conversions
    def utc_to_tai(self, mjd, sod):
        """UTC ``(mjd, sod)`` -> TAI ``(mjd, sod_tai)`` with ``sod_tai = sod + (TAI - UTC)``.

        The TAI seconds are counted from 00:00 TAI of the same day number and may exceed 86400;
        callers normalise. Arrays broadcast.
        """
        mjd = np.asarray(mjd, dtype=np.int64)
        sod = np.asarray(sod, dtype=np.float64)
        return mjd, sod + self.tai_minus_utc(mjd, sod)

    def tai_to_utc(self, mjd_tai, sec_tai):
        """TAI (day number ``mjd_tai``, seconds ``sec_tai`` from its 00:00 TAI) -> UTC ``(mjd, sod)``.

        Returns the unique UTC day and seconds with ``0 <= sod < day_length(mjd)`` (seconds of a
        leap second come out as ``sod >= 86400``). Arrays broadcast.
        """
        mjd_tai = np.asarray(mjd_tai, dtype=np.int64)
        sec_tai = np.asarray(sec_tai, dtype=np.float64)
        carry = np.floor(sec_tai / SECONDS_PER_DAY).astype(np.int64)
        base_day = mjd_tai + carry
        base_sec = sec_tai - carry * SECONDS_PER_DAY           # exact; in [0, 86400)
        shape = np.broadcast(base_day, base_sec).shape
        out_day = np.broadcast_to(base_day, shape).copy()
        out_sod = np.full(shape, np.nan)
        found = np.zeros(shape, dtype=bool)
        first = self.first_mjd
        for shift in (0, -1, 1):
            d_true = base_day + shift
            d = np.maximum(d_true, first)                       # rows before the table: masked
            x = base_sec - shift * SECONDS_PER_DAY               # TAI seconds from 00:00 of day d
            sod = x - self.tai_minus_utc(d, x)
            for _ in range(2):                                   # pre-1972 rate terms: fixed point
                sod = x - self.tai_minus_utc(d, sod)
            ok = (~found) & (d_true >= first) & (sod >= 0.0) & (sod < self.day_length(d))
            out_day = np.where(ok, d, out_day)
            out_sod = np.where(ok, sod, out_sod)
            found |= ok
        if not np.all(found):
            bad = np.broadcast_to(base_day, shape)[~found].ravel()[0]
            raise TimeRangeError(
                f"TAI epoch on MJD {int(bad)} ({_mjd_text(int(bad))}) is before the first entry of the "
                f"leap-second table ({_mjd_text(first)}); UTC is not defined there")
        return out_day, out_sod


def _mjd_text(mjd: int) -> str:
    from missionseq.time.calendar import civil_from_mjd

    y, m, d = civil_from_mjd(mjd)
    return f"{int(y):04d}-{int(m):02d}-{int(d):02d}"


@lru_cache(maxsize=1)
def default_leap_seconds() -> LeapSecondTable:
    """The project's leap-second table (``missionseq/data/tai-utc.dat``), read once (immutable)."""
    text = resources.files("missionseq").joinpath("data", _DATA_FILE).read_text(encoding="utf-8")
    return LeapSecondTable.from_text(text)
