"""GMAT's ``Set`` command from a ``FileInterface`` (TVHF_ASCII): the first record's epoch (UTC),
J2000 Cartesian state and Cr configure the spacecraft; ``Data = {...}`` picks some of them. The
file below follows the layout of the TCOPS Vector Hold File report (GMAT's
Resource_FileInterface documentation lists the keywords and their source lines)."""
from __future__ import annotations

import numpy as np
import pytest

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.diagnostics import RunError, ScriptError
from missionseq.lang.parser import parse_file

TVHF = """     TCOPS VECTOR HOLD FILE DUMP PROGRAM VERSION 95.01
1           LONG REPORT OF THE TCOPS VECTOR HOLD FILE                      RUN  1
  SATELLITE ID:    523401                 SIC/VIC:   0234/01
                                          YY MM DD HH MM SS.SSS
  EPOCH TIME FOR ELEMENTS:                12 08 20 06 30 15.250
  REFERENCE COORDINATE SYSTEM:            J2000
  CENTRAL BODY:                           EARTH
  CARTESIAN COORDINATES:
    X        .70000000000000D+04 KM       XDOT      -.10000000000000D+01 KM/S
    Y        .10000000000000D+04 KM       YDOT       .72000000000000D+01 KM/S
    Z        .20000000000000D+03 KM       ZDOT       .11000000000000D+01 KM/S
  SOLAR RADIATION PRESSURE COEFFICIENTS:    MODELING IS ON
    CSUBR    .14000000000000D+01
"""

SCRIPT = """Create Spacecraft Sat
Sat.Cr = 1.8
Create FileInterface FI
FI.Filename = '{file}'
FI.Format = 'TVHF_ASCII'
Create Variable x vy cr
Create String e
BeginMissionSequence
Set 'Read the vector' Sat FI {data}
x = Sat.X
vy = Sat.VY
cr = Sat.Cr
e = Sat.UTCGregorian
"""


def _run(tmp_path, data="", file="v.sv"):
    (tmp_path / "v.sv").write_text(TVHF)
    p = tmp_path / "s.script"
    p.write_text(SCRIPT.format(file=file, data=data))
    return run_checked(check(parse_file(p)), tmp_path / "out", quiet=True, progress=False)["variables"]


def test_set_reads_epoch_state_and_cr(tmp_path):
    v = _run(tmp_path)
    assert v["e"] == "20 Aug 2012 06:30:15.250"
    assert (v["x"], v["vy"], v["cr"]) == (7000.0, 7.2, 1.4)


def test_set_with_data_takes_only_those(tmp_path):
    v = _run(tmp_path, "(Data = {CartesianState})")
    assert (v["x"], v["cr"]) == (7000.0, 1.8) and v["e"] != "20 Aug 2012 06:30:15.250"


def test_set_problems_are_positioned(tmp_path):
    with pytest.raises(ScriptError) as e:
        _run(tmp_path, "(Data = {Mass})")
    assert e.value.diagnostics[0].code == "E104" and e.value.diagnostics[0].span.line == 9
    with pytest.raises(RunError) as e:
        _run(tmp_path, file="missing.sv")
    assert e.value.code == "R113" and e.value.span.line == 9 and np.isfinite(e.value.span.col)
