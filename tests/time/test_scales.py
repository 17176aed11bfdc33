"""Time scales and GMAT epoch formats against published values and ERFA."""
from __future__ import annotations

import erfa
import numpy as np
import pytest

from missionseq.time import (
    EPOCH_FORMATS, TimeFormatError, TimeRangeError, convert, from_tdb, from_utc_iso, jd_tdb_split,
    parse_format, tdb_minus_tt, to_tdb, utc_iso,
)

RNG = np.random.default_rng(20240601)
# random TDB epochs 1961-02 .. 2050-12 (s past J2000)
T_RANDOM = RNG.uniform(-38.9 * 365.25 * 86400, 50.9 * 365.25 * 86400, 400)


def test_gmat_reference_epoch():
    # GMAT: TAIModJulian 21545.0 is '01 Jan 2000 12:00:00.000' TAI (ModJulian = JD - 2430000, JD
    # 2451545.0), and TAI - UTC = 32 s in 2000, so UTC 11:59:28.000; A1 = TAI + 0.0343817 s gives
    # A1ModJulian 21545.00000039794 (the value GMAT shows for its default spacecraft epoch).
    t = to_tdb("01 Jan 2000 11:59:28.000", "UTCGregorian")
    assert from_tdb(t, "TAIModJulian") == pytest.approx(21545.0, abs=1e-11)
    assert from_tdb(t, "TAIGregorian") == "01 Jan 2000 12:00:00.000"
    assert from_tdb(t, "A1ModJulian") == pytest.approx(21545.00000039794, abs=1e-11)
    assert from_tdb(t, "TTGregorian") == "01 Jan 2000 12:00:32.184"
    assert from_tdb(to_tdb(21545.0, "A1ModJulian"), "UTCGregorian", decimals=7) == "01 Jan 2000 11:59:27.9656183"


def test_tdb_zero_is_j2000_tdb():
    assert from_tdb(0.0, "TDBModJulian") == 21545.0
    assert from_tdb(0.0, "TDBGregorian") == "01 Jan 2000 12:00:00.000"
    # TDB J2000 in UTC: TT - 32.184 - 32 s, TDB-TT ~ -0.1 ms at J2000
    assert from_tdb(0.0, "UTCGregorian") == "01 Jan 2000 11:58:55.816"
    assert jd_tdb_split(0.0) == (2451545.0, 0.0)


def test_utc_to_tt_offset_2020_and_1999():
    for text, offset in (("15 Jun 2020 03:00:00.000", 69.184), ("15 Jun 1999 03:00:00.000", 64.184)):
        t = to_tdb(text, "UTCGregorian")
        tt = to_tdb(convert(text, "UTCGregorian", "TTGregorian", decimals=9), "TTGregorian")
        assert tt == pytest.approx(t, abs=1e-6)
        utc_mjd = to_tdb(text, "UTCGregorian")
        assert (from_tdb(utc_mjd, "TTModJulian") - from_tdb(utc_mjd, "UTCModJulian")) * 86400 == \
            pytest.approx(offset, abs=2e-6)


def test_a1_minus_tai():
    t = T_RANDOM[:50]
    d = (from_tdb(t, "A1ModJulian") - from_tdb(t, "TAIModJulian")) * 86400.0
    assert np.allclose(d, 0.0343817, atol=1e-6)


def test_tdb_minus_tt_bounded_and_equals_erfa():
    dt = np.array(tdb_minus_tt(T_RANDOM))
    assert np.max(np.abs(dt)) < 1.7e-3 and np.max(np.abs(dt)) > 1.5e-3
    jd0, frac = jd_tdb_split(T_RANDOM)
    assert np.allclose(dt, erfa.dtdb(jd0, frac, 0.0, 0.0, 0.0, 0.0), atol=1e-12)


@pytest.mark.filterwarnings("ignore::erfa.ErfaWarning")  # "dubious year" after ERFA's table ends
def test_utc_to_tdb_matches_erfa_chain():
    # independent: ERFA's own leap seconds (utctai), taitt, tttdb with dtdb
    for t in T_RANDOM[:150]:
        text = from_tdb(t, "UTCGregorian", decimals=6)
        mjd_part = text.split()
        y, mon, d = int(mjd_part[2]), ["Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep",
                                       "Oct", "Nov", "Dec"].index(mjd_part[1]) + 1, int(mjd_part[0])
        hh, mm, ss = mjd_part[3].split(":")
        u1, u2 = erfa.dtf2d("UTC", y, mon, d, int(hh), int(mm), float(ss))
        a1, a2 = erfa.utctai(u1, u2)
        t1, t2 = erfa.taitt(a1, a2)
        dtr = erfa.dtdb(t1, t2, 0.0, 0.0, 0.0, 0.0)
        b1, b2 = erfa.tttdb(t1, t2, dtr)
        t_erfa = ((b1 - 2451545.0) + b2) * 86400.0
        assert to_tdb(text, "UTCGregorian") == pytest.approx(t_erfa, abs=2e-6)  # erfa's 2-part JD ~1 us


@pytest.mark.parametrize("fmt", EPOCH_FORMATS)
def test_round_trip_every_format_to_one_microsecond(fmt):
    decimals = 6 if fmt.endswith("Gregorian") else 3
    values = from_tdb(T_RANDOM, fmt, decimals=decimals)
    back = to_tdb(values, fmt)
    assert np.max(np.abs(back - T_RANDOM)) < 1e-6
    if fmt.endswith("ModJulian"):  # and the value itself survives the other way
        assert np.max(np.abs(from_tdb(back, fmt) - values)) * 86400 < 1e-6
        assert to_tdb(repr(float(values[0])), fmt) == pytest.approx(back[0], abs=1e-6)


@pytest.mark.parametrize("fmt", [f for f in EPOCH_FORMATS if f.endswith("Gregorian")])
def test_gmat_text_survives_exactly(fmt):
    texts = from_tdb(T_RANDOM[:100], fmt)
    assert all(len(s) == 24 for s in texts)
    assert from_tdb(to_tdb(texts, fmt), fmt) == texts


def test_scalar_and_array_agree():
    arr = to_tdb(from_tdb(T_RANDOM[:20], "UTCModJulian"), "UTCModJulian")
    one = [to_tdb(float(v), "UTCModJulian") for v in from_tdb(T_RANDOM[:20], "UTCModJulian")]
    assert np.array_equal(arr, np.array(one))


def test_leap_second_edge():
    before = to_tdb("31 Dec 2016 23:59:59.000", "UTCGregorian")
    leap = to_tdb("31 Dec 2016 23:59:60.000", "UTCGregorian")
    after = to_tdb("01 Jan 2017 00:00:00.000", "UTCGregorian")
    assert leap - before == pytest.approx(1.0, abs=1e-6)
    assert after - leap == pytest.approx(1.0, abs=1e-6)
    assert from_tdb(leap + 0.5, "UTCGregorian") == "31 Dec 2016 23:59:60.500"
    assert utc_iso(leap + 0.25) == "2016-12-31T23:59:60.250000"
    with pytest.raises(TimeFormatError):
        to_tdb("30 Dec 2016 23:59:60.000", "UTCGregorian")   # no leap second that day
    with pytest.raises(TimeFormatError):
        to_tdb("31 Dec 2016 23:59:60.000", "TAIGregorian")   # TAI has no leap seconds


def test_utc_before_1961_is_range_error_naming_epoch():
    with pytest.raises(TimeRangeError, match="1960-06-01"):
        to_tdb("01 Jun 1960 00:00:00.000", "UTCGregorian")
    t = to_tdb("01 Jun 1960 00:00:00.000", "TAIGregorian")  # uniform scales need no table
    with pytest.raises(TimeRangeError):
        from_tdb(t, "UTCModJulian")


def test_iso_helpers():
    t = to_tdb("16 Nov 2022 08:30:00.000", "UTCGregorian")
    assert utc_iso(t) == "2022-11-16T08:30:00.000000"
    assert from_utc_iso("2022-11-16T08:30:00.000000") == pytest.approx(t, abs=1e-9)
    assert np.allclose(from_utc_iso(utc_iso(T_RANDOM[:30])), T_RANDOM[:30], atol=1e-6)


def test_bad_formats_and_values():
    assert parse_format("TDBModJulian") == ("TDB", "ModJulian")
    for bad in ("UTCJulian", "GPSModJulian", "Gregorian", ""):
        with pytest.raises(TimeFormatError):
            parse_format(bad)
    with pytest.raises(TimeFormatError):
        to_tdb("soon", "UTCModJulian")
    with pytest.raises(TimeFormatError):
        to_tdb(21545.0, "UTCGregorian")


def test_jd_split_keeps_precision():
    jd0, frac = jd_tdb_split(T_RANDOM)
    assert np.all((frac >= 0) & (frac < 1)) and np.all(jd0 == np.round(jd0))
    assert np.max(np.abs(((jd0 - 2451545.0) + frac) * 86400.0 - T_RANDOM)) < 1e-6
