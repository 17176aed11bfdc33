from __future__ import annotations

import numpy as np
import pytest

from missionseq.ephem import DE421Ephemeris


@pytest.fixture(scope="session")
def de421():
    return DE421Ephemeris()


@pytest.fixture(scope="session")
def jpl():
    """jplephem's own evaluator: the outside truth."""
    from jplephem.ephem import Ephemeris
    import de421

    return Ephemeris(de421)


@pytest.fixture(scope="session")
def lattice():
    """The :func:`lattice_epochs` helper as a fixture."""
    return lattice_epochs


def lattice_epochs(eph, n, seed, lo_day=0.0, hi_day=None):
    """Random epochs whose offset from DE421's start is an exact multiple of 2**-24 day, so that
    jplephem's internal ``(jd - jalpha) + frac`` and our TDB seconds are both exact floats.
    Returns (t_tdb_s, jd_whole, jd_frac)."""
    rng = np.random.default_rng(seed)
    span_days = (eph.span_tdb[1] - eph.span_tdb[0]) / 86400.0
    hi_day = span_days if hi_day is None else hi_day
    k = rng.integers(int(lo_day * 2**24), int(hi_day * 2**24), n)
    days = k / 2**24
    whole = np.floor(days)
    t = eph.span_tdb[0] + k * (86400.0 / 2**24)
    return t, eph.jalpha + whole, days - whole
