"""GMAT's text functions, diag, and its seeded random numbers (SetSeed, rand, randn).

Expected values: the semantics of GMAT's own sources (src/base/math/Strfind.cpp: 1-based index or
-1; Strcmp.cpp: 1 or 0; Strcat.cpp: plain concatenation; Sprintf.cpp: C format specs, as many as
the arguments) and, for the random numbers, the output of this C++ program compiled with g++ 12
(libstdc++), which repeats GMAT's RandomNumber.cpp::

    std::mt19937 g; g.seed(1u);
    std::uniform_real_distribution<> white(0.0, 1.0);
    for (int i = 0; i < 3; ++i) printf("rand %.17g\\n", white(g));
    for (int i = 0; i < 3; ++i) { std::normal_distribution<double> n(0.0, 1.0); printf("randn %.17g\\n", n(g)); }
    g.seed(42u); printf("rand42 %.17g\\n", white(g));
    { std::normal_distribution<double> n(0.0, 1.0); printf("randn42 %.17g\\n", n(g)); }
"""
from __future__ import annotations

import numpy as np
import pytest

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.diagnostics import RunError, ScriptError
from missionseq.lang.parser import parse_text

GPP_SEED1_RAND = [0.99718480823026556, 0.93255736136816547, 0.128124447772306]
GPP_SEED1_RANDN_AFTER = [-1.6017209952909703, 0.48349582262647411, -0.4646863210155972]
GPP_SEED42 = (0.79654298428784598, 0.5437431567537151)


def run(text, tmp_path):
    return run_checked(check(parse_text(text, "builtins.mission")), tmp_path, quiet=True, progress=False)


def test_text_functions_follow_gmat(tmp_path):
    text = """Create String s f c n
Create Variable same differ at missing
BeginMissionSequence
s = sprintf('%10s|%10.7f|%-4s|%e', 'dV', 1.2345678901, 'km', 12345.678)
c = strcat('Put these strings', ' together ', 'now')
same = strcmp('the same', 'the same')
differ = strcmp('the same', 'not the same')
at = strfind('GMAT is Awesome', 'Awesome')
missing = strfind('GMAT is Awesome', 'awesome')
"""
    v = run(text, tmp_path)["variables"]
    assert v["s"] == "        dV| 1.2345679|km  |1.234568e+04"
    assert v["c"] == "Put these strings together now"
    assert (v["same"], v["differ"]) == (1.0, 0.0)
    assert (v["at"], v["missing"]) == (9.0, -1.0)


def test_sprintf_needs_one_argument_per_spec(tmp_path):
    with pytest.raises(RunError) as e:
        run("Create String s\nBeginMissionSequence\ns = sprintf('%f %f', 1)\n", tmp_path)
    assert e.value.code == "R105" and e.value.span.line == 3


def test_diag_builds_and_extracts_diagonals(tmp_path):
    text = """Create Array D[3,3] d[3,1]
BeginMissionSequence
D = diag([1 2 3])
d = diag([1 2 3; 4 5 6; 7 8 9])
"""
    v = run(text, tmp_path)["variables"]
    assert v["D"] == [[1, 0, 0], [0, 2, 0], [0, 0, 3]]
    assert v["d"] == [[1], [5], [9]]


def test_seeded_random_numbers_repeat_gmats_generator(tmp_path):
    text = """Create Variable u1 u2 u3 n1 n2 n3 v1 m1
BeginMissionSequence
SetSeed(1)
u1 = rand()
u2 = rand()
u3 = rand()
n1 = randn()
n2 = randn()
n3 = randn()
SetSeed(42.0)
v1 = rand()
m1 = randn()
"""
    v = run(text, tmp_path)["variables"]
    assert [v["u1"], v["u2"], v["u3"]] == GPP_SEED1_RAND
    assert [v["n1"], v["n2"], v["n3"]] == GPP_SEED1_RANDN_AFTER
    assert (v["v1"], v["m1"]) == GPP_SEED42


def test_unseeded_rand_is_uniform_on_0_1(tmp_path):
    from missionseq.interp.gmat_random import GmatRandom

    g = GmatRandom()
    u = np.array([g.uniform() for _ in range(4000)])
    n = np.array([g.gaussian() for _ in range(4000)])
    assert u.min() >= 0.0 and u.max() < 1.0 and abs(u.mean() - 0.5) < 0.03
    assert abs(n.mean()) < 0.08 and abs(n.std() - 1.0) < 0.05


@pytest.mark.parametrize("line,code", [("x = rand(2)", "E112"), ("x = strcmp('a')", "E112"),
                                       ("s = sprintf()", "E112"), ("SetSeed(x)", "E112")])
def test_wrong_calls_are_positioned_errors(line, code):
    with pytest.raises(ScriptError) as e:
        check(parse_text(f"Create Variable x\nCreate String s\nBeginMissionSequence\n{line}\n", "bad.mission"))
    assert e.value.diagnostics[0].code == code and e.value.diagnostics[0].span.line == 4


OEM = """CCSDS_OEM_VERS = 1.0
CREATION_DATE  = 2026-02-27T13:18:38
ORIGINATOR     = GMAT USER
META_START
OBJECT_NAME          = Sat
OBJECT_ID            = SatId
CENTER_NAME          = Earth
REF_FRAME            = EME2000
TIME_SYSTEM          = UTC
START_TIME           = 2015-04-28T00:00:00.000
STOP_TIME            = 2015-04-30T00:00:00.000
META_STOP

2015-04-28T00:00:00.000   1.173563755000000e+03  -7.719814299999999e+01  -6.842178628000000e+03   4.353342486000003e+00  -6.135460188000003e+00   7.921165923000023e-01
2015-04-30T00:00:00.000   2.818026062406464e+03  -2.328848785603303e+03  -5.914383058728857e+03   3.609161987456618e+00  -5.419093360712725e+00   3.833536629662883e+00
"""


def _ephem_script(fmt, outs="e0 x0 e1 x1", kind="CCSDS-OEM"):
    epoch_type = "String" if fmt.endswith("Gregorian") else "Variable"
    return f"""Create Spacecraft Sat
Sat.EphemerisName = 'demo.oem'
Create {epoch_type} e0 e1
Create Array x0[6,1] x1[6,1]
BeginMissionSequence
[{', '.join(outs.split())}] = GetEphemStates('{kind}', Sat, '{fmt}', EarthMJ2000Eq)
"""


def test_get_ephem_states_returns_the_first_and_last_oem_lines(tmp_path):
    from missionseq.lang.parser import parse_file

    (tmp_path / "demo.oem").write_text(OEM)
    for fmt in ("UTCGregorian", "UTCModJulian"):
        p = tmp_path / f"{fmt}.script"
        p.write_text(_ephem_script(fmt))
        v = run_checked(check(parse_file(p)), tmp_path / fmt, quiet=True, progress=False)["variables"]
        if fmt == "UTCGregorian":
            assert (v["e0"], v["e1"]) == ("28 Apr 2015 00:00:00.000", "30 Apr 2015 00:00:00.000")
        else:  # GMAT ModJulian = MJD - 29999.5; 2015-04-28 is MJD 57140
            assert v["e0"] == pytest.approx(57140.0 - 29999.5, abs=1e-9)
            assert v["e1"] == pytest.approx(57142.0 - 29999.5, abs=1e-9)
        assert np.allclose(np.ravel(v["x0"]), [1173.563755, -77.19814299999999, -6842.178628, 4.353342486000003,
                                               -6.135460188000003, 0.7921165923000023], rtol=0, atol=1e-9)
        assert np.ravel(v["x1"])[0] == pytest.approx(2818.026062406464, abs=1e-9)


def test_get_ephem_states_problems_are_positioned_errors(tmp_path):
    from missionseq.lang.parser import parse_file

    for text, code in ((_ephem_script("UTCGregorian", kind="Code500"), "E114"),
                       (_ephem_script("UTCGregorian", outs="e0 x0 e1"), "E112"),
                       (_ephem_script("UTCGregorian", outs="x0 e0 e1 x1"), "E108")):
        p = tmp_path / "bad.script"
        p.write_text(text)
        with pytest.raises(ScriptError) as e:
            check(parse_file(p))
        assert e.value.diagnostics[0].code == code and e.value.diagnostics[0].span.line == 6
    p = tmp_path / "missing.script"
    p.write_text(_ephem_script("UTCGregorian"))
    with pytest.raises(RunError) as e:
        run_checked(check(parse_file(p)), tmp_path / "m", quiet=True, progress=False)
    assert e.value.code == "R112" and e.value.span.line == 6
