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
