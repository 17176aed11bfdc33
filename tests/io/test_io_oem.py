"""CCSDS OEM 2.0 writer and reader.

Outside truth: the keyword order of CCSDS 502.0-B-2 (header: CCSDS_OEM_VERS, COMMENT,
CREATION_DATE, ORIGINATOR; metadata: OBJECT_NAME, OBJECT_ID, CENTER_NAME, REF_FRAME,
[REF_FRAME_EPOCH], TIME_SYSTEM, START_TIME, [USEABLE_START_TIME, USEABLE_STOP_TIME], STOP_TIME,
[INTERPOLATION, INTERPOLATION_DEGREE]); an OEM written by GMAT (nasa/GMAT R2026a,
``application/data/vehicle/ephem/ccsds/DemoLEO-1.oem``, header and first two lines quoted
below); and the independent ``oem`` package (PyPI ``oem``, a validating OEM parser), when
installed.
"""
from __future__ import annotations

import numpy as np
import pytest

from missionseq.io.oem import (OEMSegment, gmat_center_name, gmat_ref_frame, read_oem,
                               read_oem_file, write_oem)

EPOCHS = ["2026-01-05T12:00:00.000", "2026-01-05T12:01:00.000", "2026-01-05T12:02:00.000",
          "2026-01-05T12:03:00.000"]


def _states(n, seed=1):
    rng = np.random.default_rng(seed)
    s = rng.normal(size=(n, 6)) * np.array([7000, 7000, 7000, 7, 7, 7])
    s[0, 0] = 1.0 / 3.0                 # needs all 17 digits to round-trip
    s[1, 1] = -5e-300                   # tiny, negative
    return s


def _write(path, **kw):
    args = dict(object_name="Sat", object_id="2026-001A", center_name="Earth",
                ref_frame="EME2000", time_system="UTC",
                segments=[OEMSegment(EPOCHS, _states(4), interpolation="LAGRANGE", degree=7,
                                     comments=["data comment"])],
                comments=["written by a test"], creation_date="2026-12-12T10:00:00.000")
    args.update(kw)
    return write_oem(path, **args)


def test_round_trip_is_exact(tmp_path):
    path = _write(tmp_path / "a.oem")
    (seg,) = read_oem(path)
    assert seg.epochs == EPOCHS
    assert np.array_equal(seg.states, _states(4))          # bit for bit
    assert seg.interpolation == "LAGRANGE" and seg.degree == 3   # clipped to n - 1
    assert list(seg.comments) == ["data comment"]
    assert seg.metadata["OBJECT_ID"] == "2026-001A"
    whole = read_oem_file(path)
    assert whole.header == {"CCSDS_OEM_VERS": "2.0", "CREATION_DATE": "2026-12-12T10:00:00.000",
                            "ORIGINATOR": "missionseq"}
    assert whole.comments == ["written by a test"]


def test_keywords_in_the_order_of_the_standard(tmp_path):
    path = _write(tmp_path / "a.oem")
    lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    keys = [ln.split("=")[0].split()[0] for ln in lines[:21]]
    assert keys == ["CCSDS_OEM_VERS", "COMMENT", "CREATION_DATE", "ORIGINATOR", "META_START",
                    "OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "TIME_SYSTEM",
                    "START_TIME", "USEABLE_START_TIME", "USEABLE_STOP_TIME", "STOP_TIME",
                    "INTERPOLATION", "INTERPOLATION_DEGREE", "META_STOP", "COMMENT",
                    EPOCHS[0], EPOCHS[1], EPOCHS[2]]
    assert lines[0].split("=")[1].strip() == "2.0"
    first = lines[18].split()
    assert len(first) == 7 and all(len(f.split("e")[0].lstrip("-")) == 18 for f in first[1:])


def test_segments_comments_and_overrides(tmp_path):
    s1 = OEMSegment(EPOCHS[:2], _states(2, 2), degree=1)
    s2 = OEMSegment(EPOCHS[2:], _states(2, 3), metadata={"CENTER_NAME": "Moon",
                                                         "REF_FRAME": "ICRF"})
    path = _write(tmp_path / "b.oem", segments=[s1, s2], comments=["line one\nline two"])
    a, b = read_oem(path)
    assert a.metadata["CENTER_NAME"] == "Earth" and b.metadata["CENTER_NAME"] == "Moon"
    assert b.metadata["REF_FRAME"] == "ICRF"
    assert a.metadata["STOP_TIME"] == EPOCHS[1] and b.metadata["START_TIME"] == EPOCHS[2]
    assert np.array_equal(b.states, _states(2, 3))
    assert read_oem_file(path).comments == ["line one", "line two"]


def test_day_of_year_epochs_and_other_time_systems(tmp_path):
    epochs = ["2026-005T12:00:00.000", "2026-005T12:00:30.5"]
    path = _write(tmp_path / "c.oem", time_system="TDB",
                  segments=[OEMSegment(epochs, _states(2))])
    (seg,) = read_oem(path)
    assert seg.epochs == epochs and seg.metadata["TIME_SYSTEM"] == "TDB"


@pytest.mark.parametrize("bad", [
    dict(segments=[]),
    dict(time_system="GMT"),
    dict(segments=[OEMSegment(EPOCHS[::-1], _states(4))]),
    dict(segments=[OEMSegment(["2026-01-05 12:00:00", EPOCHS[1]], _states(2))]),
    dict(segments=[OEMSegment(EPOCHS[:2], np.full((2, 6), np.nan))]),
    dict(segments=[OEMSegment(EPOCHS[:2], _states(2), interpolation="SPLINE")]),
    dict(segments=[OEMSegment(EPOCHS[:2], _states(2), metadata={"COLOR": "red"})]),
    dict(object_name=""),
])
def test_invalid_input_is_refused(tmp_path, bad):
    with pytest.raises(ValueError):
        _write(tmp_path / "x.oem", **bad)


def test_segment_shapes_are_checked():
    with pytest.raises(ValueError):
        OEMSegment(EPOCHS, np.zeros((4, 3)))
    with pytest.raises(ValueError):
        OEMSegment(EPOCHS[:3], np.zeros((4, 6)))


# Header and first two lines of GMAT's DemoLEO-1.oem (GMAT's OEM 1.0 layout, % 1.15e numbers).
GMAT_OEM = """CCSDS_OEM_VERS = 1.0
CREATION_DATE  = 2026-02-27T13:18:38
ORIGINATOR     = GMAT USER
META_START
OBJECT_NAME          = Code500Sat
OBJECT_ID            = SatId
CENTER_NAME          = Earth
REF_FRAME            = EME2000
TIME_SYSTEM          = UTC
START_TIME           = 2015-04-28T00:00:00.000
USEABLE_START_TIME   = 2015-04-28T00:00:00.000
USEABLE_STOP_TIME    = 2015-04-30T00:00:00.000
STOP_TIME            = 2015-04-30T00:00:00.000
INTERPOLATION        = LAGRANGE
INTERPOLATION_DEGREE = 7 
META_STOP

2015-04-28T00:00:00.000   1.173563755000000e+03  -7.719814299999999e+01  -6.842178628000000e+03   4.353342486000003e+00  -6.135460188000003e+00   7.921165923000023e-01
2015-04-28T00:05:00.000   2.409014171134349e+03  -1.895710585792204e+03  -6.270604653515418e+03   3.727586837538447e+00  -5.807767516565109e+00   3.164502401218698e+00
"""


def test_reads_an_oem_written_by_gmat(tmp_path):
    path = tmp_path / "DemoLEO-1.oem"
    path.write_text(GMAT_OEM)
    (seg,) = read_oem(path)
    assert seg.metadata["OBJECT_NAME"] == "Code500Sat" and seg.degree == 7
    assert seg.epochs[1] == "2015-04-28T00:05:00.000"
    assert seg.states[0, 0] == 1173.563755 and seg.states[1, 5] == 3.164502401218698


def test_an_independent_parser_accepts_our_file(tmp_path):
    oem = pytest.importorskip("oem")
    path = _write(tmp_path / "a.oem")
    msg = oem.OrbitEphemerisMessage.open(str(path))
    assert str(msg.version) == "2.0"
    (segment,) = list(msg)
    assert segment.metadata["OBJECT_NAME"] == "Sat"
    assert segment.metadata["REF_FRAME"] == "EME2000"
    states = list(segment.states)
    assert len(states) == 4
    got = np.array([np.r_[s.position, s.velocity] for s in states])
    assert np.array_equal(got, _states(4))


def test_gmat_frame_and_centre_names():
    assert gmat_ref_frame("MJ2000Eq", "Luna") == "EME2000"
    assert gmat_ref_frame("BodyFixed", "Earth") == "TDR"
    assert gmat_ref_frame("TODEq", "Earth") == "TOD"
    assert gmat_ref_frame("ICRF", "Earth") == "ICRF"
    with pytest.raises(ValueError):
        gmat_ref_frame("BodyFixed", "Luna")
    assert gmat_center_name("Luna") == "Moon" and gmat_center_name("Earth") == "Earth"


def test_streaming_writer_matches_write_oem_and_flushes_segments(tmp_path):
    from missionseq.io.oem import OEMWriter
    kw = dict(object_name="Sat", object_id="2026-001A", center_name="Earth",
              ref_frame="EME2000", time_system="UTC", comments=["written by a test"],
              creation_date="2026-12-12T10:00:00.000")
    s = _states(4)
    w = OEMWriter(tmp_path / "s.oem", interpolation="LAGRANGE", degree=7, **kw)
    w.new_segment(comments=["data comment"])
    w.add(EPOCHS[0], s[0])
    w.add(EPOCHS[1], s[1])
    assert not (tmp_path / "s.oem").exists()
    w.new_segment(comments=["after the burn"])           # first segment is on disk now
    assert len(read_oem(tmp_path / "s.oem")) == 1
    w.add(EPOCHS[2], s[2])
    w.add(EPOCHS[3], s[3])
    w.close()
    w.close()
    ref = write_oem(tmp_path / "r.oem", segments=[
        OEMSegment(EPOCHS[:2], s[:2], "LAGRANGE", 7, ["data comment"]),
        OEMSegment(EPOCHS[2:], s[2:], "LAGRANGE", 7, ["after the burn"])], **kw)
    assert (tmp_path / "s.oem").read_text() == ref.read_text()
    with pytest.raises(ValueError):
        w.add(EPOCHS[3], s[3])
    empty = OEMWriter(tmp_path / "e.oem", **kw)
    empty.close()
    assert not (tmp_path / "e.oem").exists()
    with pytest.raises(ValueError):
        OEMWriter(tmp_path / "x.oem", **{**kw, "time_system": "GMT"})
