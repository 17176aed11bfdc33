"""GMAT functions (.gmf files) called from the mission sequence: expanded in place, inputs by value,
outputs copied back, Global objects shared. The cross product is checked against numpy.cross."""
from __future__ import annotations

import numpy as np
import pytest

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.diagnostics import ScriptError
from missionseq.lang.parser import parse_file

CROSS = """% GMAT's own userfunctions/gmat/cross.gmf
function [crossProd] = cross(vec1,vec2)
Create Array crossProd[3,1]
BeginMissionSequence
crossProd(1,1) =   vec1(2,1)*vec2(3,1) - vec2(2,1)*vec1(3,1)
crossProd(2,1) = -(vec1(1,1)*vec2(3,1) - vec2(1,1)*vec1(3,1))
crossProd(3,1) =   vec1(1,1)*vec2(2,1) - vec2(1,1)*vec1(2,1)
"""
SCALE = """function [y, twice] = Scale(x, k)
Create Variable y twice
BeginMissionSequence
Global counter
x = x * k
y = x
[twice] = Double(y)
counter = counter + 1
"""
DOUBLE = """function [d] = Double(v)
Create Variable d
BeginMissionSequence
d = 2 * v
"""


def write(tmp_path, name, text):
    (tmp_path / name).write_text(text)


def run_script(tmp_path, text):
    p = tmp_path / "main.script"
    p.write_text(text)
    return run_checked(check(parse_file(p)), tmp_path / "out", quiet=True, progress=False)


def test_a_function_returns_its_output_and_leaves_the_caller_names_alone(tmp_path):
    write(tmp_path, "cross.gmf", CROSS)
    a, b = np.array([0.5, -0.5, 0.75]), np.array([1.5, -5.5, 7.75])
    text = f"""Create GmatFunction cross
Create Array crossProd[3,1] vec1[3,1] vec2[3,1] other[3,1]
BeginMissionSequence
vec1 = [{a[0]}; {a[1]}; {a[2]}]
vec2 = [{b[0]}; {b[1]}; {b[2]}]
[crossProd] = cross(vec1, vec2)
[other] = cross(vec2, vec1)
"""
    v = run_script(tmp_path, text)["variables"]
    assert np.allclose(np.ravel(v["crossProd"]), np.cross(a, b), rtol=0, atol=1e-15)
    assert np.allclose(np.ravel(v["other"]), np.cross(b, a), rtol=0, atol=1e-15)
    assert np.ravel(v["vec1"]).tolist() == a.tolist()  # the function's vec1 is its own copy


def test_inputs_by_value_outputs_back_globals_shared_and_nested_calls(tmp_path):
    write(tmp_path, "Scale.gmf", SCALE)
    write(tmp_path, "Double.gmf", DOUBLE)
    text = """Create GmatFunction Scale Double
Create Variable x r t counter
BeginMissionSequence
Global counter
x = 3
[r, t] = Scale(x, 5)
[r] = Scale(r, 2)
"""
    v = run_script(tmp_path, text)["variables"]
    assert v["x"] == 3.0  # Scale changed its own copy of x
    assert (v["r"], v["t"], v["counter"]) == (30.0, 30.0, 2.0)  # second call: 15 * 2; t from the first


@pytest.mark.parametrize("files,mission,code,where", [
    ({}, "[r] = Scale(x, 5)", "E112", "main.script"),
    ({"Scale.gmf": SCALE, "Double.gmf": DOUBLE}, "[r] = Scale(x)", "E112", "main.script"),
    ({"Scale.gmf": SCALE, "Double.gmf": DOUBLE}, "[r] = Scale(Sat, 5)", "E114", "main.script"),
    # counter is not Global in the script nor in this function: GMAT would not let the function see it
    ({"Scale.gmf": SCALE.replace("Global counter\n", ""), "Double.gmf": DOUBLE}, "[r] = Scale(x, 5)", "E102",
     "Scale.gmf"),
    ({"Scale.gmf": "function [y] = Other(x)\n", "Double.gmf": DOUBLE}, "[r] = Scale(x, 5)", "E112", "Scale.gmf"),
])
def test_function_problems_are_positioned_errors(tmp_path, files, mission, code, where):
    for name, text in files.items():
        write(tmp_path, name, text)
    p = tmp_path / "main.script"
    p.write_text(f"Create Spacecraft Sat\nCreate GmatFunction Scale Double\nCreate Variable x r counter\n"
                 f"BeginMissionSequence\n{mission}\n")
    with pytest.raises(ScriptError) as e:
        check(parse_file(p))
    d = e.value.diagnostics[0]
    assert d.code == code and d.span.file.endswith(where)


def test_functions_are_found_on_the_gmat_function_path(tmp_path, monkeypatch):
    lib = tmp_path / "userfunctions"
    lib.mkdir()
    write(lib, "cross.gmf", CROSS)
    monkeypatch.setenv("MISSIONSEQ_GMAT_FUNCTION_PATH", str(lib))
    text = """Create GmatFunction cross
Create Array c[3,1] a[3,1] b[3,1]
BeginMissionSequence
a = [1; 0; 0]
b = [0; 1; 0]
[c] = cross(a, b)
"""
    assert np.ravel(run_script(tmp_path, text)["variables"]["c"]).tolist() == [0.0, 0.0, 1.0]
