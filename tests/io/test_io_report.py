"""ReportFile layout against a real GMAT report and against GMAT's source.

Outside truth used here:

* A report written by GMAT itself: nasa/GMAT (R2026a) ``prototype/Auto-NGC/OutputFiles/
  reportTruthStateData.txt`` (header and first two records quoted below), written with the
  settings in ``prototype/Auto-NGC/ConfigurationFiles/GMAT_Objects_ReportFiles.script``
  (Precision 16, WriteHeaders true, LeftJustify On, ZeroFill Off, FixedWidth true,
  ColumnWidth 23): a 26-character column = ColumnWidth + 3, trailing blanks kept.
* The C library's ``printf`` (through ctypes), which GMAT's ``GmatRealUtil::ToString`` uses via
  C++ streams: ``%.{p}g``, and ``%#.{p}g`` for ZeroFill's showpoint.
* Rules read in GMAT's source where no sample output exists (line numbers in nasa/GMAT R2026a):
  ``src/base/subscriber/ReportFile.cpp`` 421-435 (data column width: longer of name and
  ColumnWidth when headers are written, >= 24 for Gregorian names, +3 with headers or from
  Report), 604-636 (fixed width vs delimiter, blank cells of shorter columns), 1666-1720
  (Add-list header), 1739-1788 (matrix rows); ``src/base/command/Report.cpp`` 970-979 and
  1026-1054 (Report header: name padded to ColumnWidth + 3 blanks, once per command);
  ``src/gmatutil/util/Rmatrix.cpp`` ``ToRowString`` (``%1.{p}g`` plus a blank per element).
"""
from __future__ import annotations

import ctypes
import ctypes.util
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from missionseq.io.report import (ReportFileWriter, format_array_rows, format_value,
                                  parse_delimiter)

GMAT_NAMES = ["truthSat.TAIModJulian", "truthSat.X", "truthSat.Y", "truthSat.Z",
              "truthSat.VX", "truthSat.VY", "truthSat.VZ"]
GMAT_ROWS = [
    [28620.1360030787, -6448.864371636204, 747.7544136727006, 1188.701666972282,
     -0.702769761770622, -7.672808142074697, 1.01397041104505],
    [28620.13600363425, -6448.898093881553, 747.3861219520011, 1188.750335081831,
     -0.7023400671442279, -7.672857939818136, 1.013890971659236],
]
# Verbatim from GMAT's reportTruthStateData.txt (lines 1-3), trailing blanks included.
GMAT_TEXT = (
    "truthSat.TAIModJulian     truthSat.X                truthSat.Y                "
    "truthSat.Z                truthSat.VX               truthSat.VY               "
    "truthSat.VZ               \n"
    "28620.1360030787          -6448.864371636204        747.7544136727006         "
    "1188.701666972282         -0.702769761770622        -7.672808142074697        "
    "1.01397041104505          \n"
    "28620.13600363425         -6448.898093881553        747.3861219520011         "
    "1188.750335081831         -0.7023400671442279       -7.672857939818136        "
    "1.013890971659236         \n"
)


def _libc_format(fmt: str, x: float) -> str:
    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    buf = ctypes.create_string_buffer(128)
    libc.snprintf(buf, 128, fmt.encode(), ctypes.c_double(x))
    return buf.value.decode()


def test_reproduces_a_real_gmat_report(tmp_path):
    path = tmp_path / "reportTruthStateData.txt"
    with ReportFileWriter(path) as rep:
        for row in GMAT_ROWS:
            rep.write_row(row, names=GMAT_NAMES)
    assert path.read_text() == GMAT_TEXT


@settings(max_examples=300, deadline=None)
@given(x=st.floats(allow_nan=False, allow_infinity=False, width=64),
       p=st.integers(min_value=1, max_value=17), zero=st.booleans())
def test_numbers_match_c_printf(x, p, zero):
    fmt = f"%#.{p}g" if zero else f"%.{p}g"
    assert format_value(x, p, zero_fill=zero) == _libc_format(fmt, x)


def test_special_values_and_types():
    assert format_value(float("nan")) == "NaN"            # ReportFile.cpp: IsNotANumber -> NaN
    assert format_value(float("inf")) == _libc_format("%.16g", math.inf)
    assert format_value(True) == "true" and format_value(False) == "false"
    assert format_value("01 Jan 2000 11:59:28.000") == "01 Jan 2000 11:59:28.000"
    assert format_value(np.float64(7000.0)) == "7000"
    assert format_value(3) == "3"
    assert format_value(0.1, 16, zero_fill=True) == "0.1000000000000000"


def test_matrix_rows_match_rmatrix_to_row_string():
    m = np.array([[1.0, 2.5], [-3.0, 1e-20]])
    assert format_array_rows(m, 16) == [
        _libc_format("%1.16g", 1.0) + " " + _libc_format("%1.16g", 2.5) + " ",
        _libc_format("%1.16g", -3.0) + " " + _libc_format("%1.16g", 1e-20) + " "]
    assert format_array_rows(m, 5, zero_fill=True)[0] == (
        _libc_format("%9.5e", 1.0) + " " + _libc_format("%9.5e", 2.5) + " ")
    assert format_array_rows([1, 2, 3]) == ["1 2 3 "]      # an Rvector is one row


def test_column_width_follows_long_names_and_gregorian(tmp_path):
    path = tmp_path / "r.txt"
    long = "Sat.EarthMJ2000Eq.VX_with_a_long_name"        # 37 > 23 characters
    with ReportFileWriter(path) as rep:
        rep.write_row(["01 Jan 2000 11:59:28.000", 1.5, 2.0],
                      names=["Sat.UTCGregorian", long, "Sat.X"])
    header, data = path.read_text().splitlines()
    # Add-list header and data: Gregorian column >= 24 + 3, long name len + 3, others 23 + 3.
    assert header == "Sat.UTCGregorian".ljust(27) + long.ljust(40) + "Sat.X".ljust(26)
    assert data == "01 Jan 2000 11:59:28.000".ljust(27) + "1.5".ljust(40) + "2".ljust(26)


def test_without_headers_columns_are_column_width(tmp_path):
    path = tmp_path / "r.txt"
    with ReportFileWriter(path, write_headers=False, column_width=10) as rep:
        rep.write_row([1.25, -2.0], names=["a_very_long_name_indeed", "b"])
    assert path.read_text() == "1.25".ljust(10) + "-2".ljust(10) + "\n"


def test_right_justify_precision_and_zero_fill(tmp_path):
    path = tmp_path / "r.txt"
    with ReportFileWriter(path, left_justify=False, precision=6, zero_fill=True,
                          column_width=12) as rep:
        rep.write_row([3.14159265358979, 2.0], names=["pi", "two"])
    header, data = path.read_text().splitlines()
    assert header == "pi".rjust(15) + "two".rjust(15)
    assert data == _libc_format("%#.6g", math.pi).rjust(15) + "2.00000".rjust(15)


def test_delimited_when_not_fixed_width(tmp_path):
    path = tmp_path / "r.txt"
    with ReportFileWriter(path, fixed_width=False, delimiter=parse_delimiter("Comma")) as rep:
        rep.write_row([1.0, "x", 0.5], names=["A", "S", "B"])
        rep.report(["A", "B"], [2.0, 0.25])
    lines = path.read_text().splitlines()
    assert lines[0] == "A,S,B"
    assert lines[1] == "1,x,0.5"
    # Report's own header ignores FixedWidth (Report.cpp 1036-1041); its data uses the delimiter.
    assert lines[2] == "A".ljust(23) + "   " + "B".ljust(23) + "   "
    assert lines[3] == "2,0.25"


def test_parse_delimiter():
    assert parse_delimiter("Comma") == ","
    assert parse_delimiter("SemiColon") == ";"
    assert parse_delimiter("Tab") == "\t"
    assert parse_delimiter("Space") == " "
    assert parse_delimiter("'|'") == "|"
    assert parse_delimiter("") == " "


def test_report_command_header_once_per_command(tmp_path):
    path = tmp_path / "r.txt"
    rep = ReportFileWriter(path)
    names = ["aSat.UTCGregorian", "aSat.Earth.SMA"]
    rep.report(names, ["01 Jan 2000 11:59:28.000", 7000.0], command=("s", 10))
    rep.report(names, ["02 Jan 2000 11:59:28.000", 7100.0], command=("s", 10))
    rep.report(["aVar"], [100.0], command=("s", 12))
    rep.close()
    lines = path.read_text().splitlines()
    # Report::WriteHeaders pads each name to ColumnWidth and adds 3 blanks (no Gregorian rule).
    hdr = "aSat.UTCGregorian".ljust(23) + "   " + "aSat.Earth.SMA".ljust(23) + "   "
    # Data from Report: widths as in WriteData with calledByReport (Gregorian >= 24, +3).
    assert lines == [
        hdr,
        "01 Jan 2000 11:59:28.000".ljust(27) + "7000".ljust(26),
        "02 Jan 2000 11:59:28.000".ljust(27) + "7100".ljust(26),
        "aVar".ljust(23) + "   ",
        "100".ljust(26),
    ]


def test_report_headers_off_and_reset(tmp_path):
    path = tmp_path / "r.txt"
    rep = ReportFileWriter(path, write_headers=False, column_width=8)
    rep.report(["x_long_name_here"], [1.0], command=1)
    rep.set_write_headers(True)           # `R.WriteHeaders = true` in the mission sequence
    rep.report(["x"], [2.0], command=1)
    rep.report(["x"], [3.0], command=1)
    rep.close()
    assert path.read_text().splitlines() == [
        "1".ljust(11),                 # no headers: ColumnWidth + 3 (called by Report)
        "x".ljust(8) + "   ",
        "2".ljust(11),
        "3".ljust(11),
    ]


def test_whole_array_spans_several_lines(tmp_path):
    path = tmp_path / "r.txt"
    with ReportFileWriter(path) as rep:
        rep.report(["t", "A"], [1.0, np.array([[1.0, 2.0], [3.0, 4.5]])])
    lines = path.read_text().splitlines()
    assert lines[1] == "1".ljust(26) + "1 2 ".ljust(26)
    assert lines[2] == "  ".ljust(26) + "3 4.5 ".ljust(26)
    assert len(lines) == 3


def test_wide_array_widens_its_column(tmp_path):
    path = tmp_path / "r.txt"
    third = 1.0 / 3.0
    with ReportFileWriter(path) as rep:
        rep.report(["A", "t"], [np.full(3, third), 2.0])
    row = (_libc_format("%1.16g", third) + " ") * 3          # 57 characters
    assert path.read_text().splitlines()[1] == row.ljust(len(row) + 3) + "2".ljust(26)


def test_lines_are_flushed_and_old_file_replaced(tmp_path):
    path = tmp_path / "r.txt"
    path.write_text("old contents\n")
    rep = ReportFileWriter(path, column_width=5)
    assert not path.exists() and not rep.opened     # GMAT removes it at initialisation
    rep.write_row([1.0], names=["a"])
    assert path.read_text() == "a".ljust(8) + "\n" + "1".ljust(8) + "\n"   # before close()
    rep.close()
    with ReportFileWriter(path, column_width=5, append=True, write_headers=False) as rep2:
        rep2.write_row([2.0], names=["a"])
    assert path.read_text().splitlines()[-1] == "2".ljust(5)
    with pytest.raises(ValueError):
        rep2.write_row([3.0])


def test_bad_settings_and_mismatched_rows(tmp_path):
    with pytest.raises(ValueError):
        ReportFileWriter(tmp_path / "r.txt", precision=0)
    with pytest.raises(ValueError):
        ReportFileWriter(tmp_path / "r.txt", column_width=0)
    rep = ReportFileWriter(tmp_path / "r.txt")
    with pytest.raises(ValueError):
        rep.write_row([1.0])                         # names never given
    with pytest.raises(ValueError):
        rep.write_row([1.0, 2.0], names=["a"])
    assert not rep.opened                            # nothing half-written
    with pytest.raises(ValueError):
        rep.report(["a"], [np.zeros((2, 2, 2))])
    rep.close()
