"""Two-line element files as GMAT's TLE propagator reads them (``TLEReader.cpp``).

A file holds element sets of two lines (``1 ...``, ``2 ...``), each optionally preceded by a
title line. A set is found by the spacecraft's ``Id``: the title line (exactly, case
sensitive, as in GMAT) or the catalogue number of line 1.
"""
from __future__ import annotations

from pathlib import Path

__all__ = ["find_tle", "tle_checksum_ok"]


def tle_checksum_ok(line: str) -> bool:
    """Modulo-10 checksum of a TLE line (digits, '-' counts 1) against its column 69."""
    total = sum(int(c) if c.isdigit() else 1 if c == "-" else 0 for c in line[:68])
    return len(line) >= 69 and line[68].isdigit() and total % 10 == int(line[68])


def find_tle(path: str | Path, ident: str) -> tuple[str, str]:
    """The two data lines of the element set named ``ident`` in ``path``.

    Raises
    ------
    ValueError
        If no set has that title or catalogue number, or its lines are not 69 characters.
    """
    lines = [ln.rstrip("\r\n") for ln in Path(path).read_text(encoding="utf-8", errors="replace").splitlines()]
    lines = [ln.rstrip() if len(ln.rstrip()) >= 69 else ln.rstrip() for ln in lines if ln.strip()]
    for i in range(len(lines) - 1):
        l1, l2 = lines[i], lines[i + 1]
        if not (l1.startswith("1 ") and l2.startswith("2 ")):
            continue
        title = lines[i - 1].strip() if i > 0 and not lines[i - 1].startswith(("1 ", "2 ")) else ""
        if title.removeprefix("0 ") == ident or l1[2:7].strip() == ident.strip():
            for n, ln in ((1, l1), (2, l2)):
                if len(ln) != 69:
                    raise ValueError(f"{path}: line {n} of the element set {ident!r} has {len(ln)} characters, "
                                     "not the 69 of the TLE standard")
            return l1, l2
    raise ValueError(f"{path}: no element set with the title or catalogue number {ident!r} (titles are case "
                     "sensitive, as in GMAT)")
