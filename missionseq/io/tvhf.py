"""TCOPS Vector Hold Files (TVHF, ASCII report form of NASA GSFC's Flight Dynamics Facility), as
GMAT's ``FileInterface`` (``Format = TVHF_ASCII``) reads them for the ``Set`` command.

Only the first record is read (as in GMAT): its ``EPOCH TIME FOR ELEMENTS`` (``YY MM DD HH MM
SS.SSS``, UTC; two-digit years 50-99 are 19YY, 00-49 20YY), ``CARTESIAN COORDINATES`` (km, km/s,
Fortran ``D`` exponents), ``CSUBR``, ``REFERENCE COORDINATE SYSTEM`` (J2000 only, as GMAT) and
``CENTRAL BODY`` (EARTH).
"""
from __future__ import annotations

import re
from pathlib import Path

__all__ = ["read_tvhf"]

_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")
_NUM = r"([-+]?\d*\.\d*(?:[DdEe][-+]?\d+)?)"


def _real(text: str) -> float:
    return float(text.replace("D", "E").replace("d", "e"))


def read_tvhf(path: str | Path) -> dict:
    """``{'epoch_utc': 'DD Mon YYYY hh:mm:ss.sss', 'state': [x, y, z, vx, vy, vz], 'cr': float}``.

    Raises
    ------
    ValueError
        For a file without those entries, or in another frame than J2000 or about another body.
    """
    text = Path(path).read_text(encoding="utf-8", errors="replace")
    first = text.split("LONG REPORT OF THE TCOPS VECTOR HOLD FILE")
    body = first[1] if len(first) > 1 else text
    m = re.search(r"EPOCH TIME FOR ELEMENTS:\s*(\d{2})\s+(\d{2})\s+(\d{2})\s+(\d{2})\s+(\d{2})\s+(\d{2}(?:\.\d*)?)",
                  body)
    if m is None:
        raise ValueError(f"{path}: no 'EPOCH TIME FOR ELEMENTS' line")
    yy, mo, dd, hh, mi, ss = m.groups()
    year = int(yy) + (1900 if int(yy) >= 50 else 2000)
    sec = float(ss)
    epoch = f"{int(dd):02d} {_MONTHS[int(mo) - 1]} {year} {int(hh):02d}:{int(mi):02d}:{sec:06.3f}"
    frame = re.search(r"REFERENCE COORDINATE SYSTEM:\s*(\S+)", body)
    if frame is None or frame.group(1).upper() != "J2000":
        raise ValueError(f"{path}: only the J2000 coordinate system is read (as GMAT), got "
                         f"{frame.group(1) if frame else 'none'}")
    center = re.search(r"CENTRAL BODY:\s*(\S+)", body)
    if center is not None and center.group(1).upper() != "EARTH":
        raise ValueError(f"{path}: only Earth-centred vectors are read, got {center.group(1)}")
    state = []
    for key in ("X", "Y", "Z", "XDOT", "YDOT", "ZDOT"):
        v = re.search(rf"(?<![A-Z]){key}\s+{_NUM}\s*KM", body)
        if v is None:
            raise ValueError(f"{path}: no {key} in CARTESIAN COORDINATES")
        state.append(_real(v.group(1)))
    cr = re.search(rf"CSUBR\s+{_NUM}", body)
    return {"epoch_utc": epoch, "state": state, "cr": _real(cr.group(1)) if cr else None}
