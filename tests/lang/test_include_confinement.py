"""``#Include`` reads only inside the main script's folder tree and the include path (issue 12, item 8).

On main ``#Include '/etc/passwd'`` (or ``'../../secret'``) read any file on the machine and echoed its
lines in the syntax errors it caused.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from missionseq.lang.diagnostics import ScriptError, SourceCache
from missionseq.lang.parser import parse_file, parse_text

ROOT = Path(__file__).resolve().parents[2]
SECRET = "TOP-SECRET-LINE root:x:0:0"


@pytest.fixture
def tree(tmp_path):
    (tmp_path / "secret.txt").write_text(SECRET + "\n")
    proj = tmp_path / "proj"
    (proj / "sub").mkdir(parents=True)
    (proj / "sub" / "res.inc").write_text("Create Spacecraft Sat\n")
    return tmp_path, proj


def _errors(main: Path, **kw):
    with pytest.raises(ScriptError) as info:
        parse_file(main, **kw)
    return info.value


@pytest.mark.parametrize("target", ["'/etc/passwd'", "'../secret.txt'", "'sub/../../secret.txt'", "ABS"])
def test_an_include_outside_the_tree_is_a_positioned_error_showing_nothing_of_the_file(tree, target):
    tmp, proj = tree
    target = target.replace("ABS", f"'{tmp / 'secret.txt'}'")
    main = proj / "main.mission"
    main.write_text(f"Create Spacecraft A\n#Include {target}\nBeginMissionSequence\n")
    err = _errors(main)
    (d,) = err.diagnostics
    assert (d.code, Path(d.span.file), d.span.line, d.span.col) == ("E010", main, 2, 1)
    text = err.render(SourceCache())
    assert "--include-path" in text
    assert SECRET not in text and "root:x" not in text


def test_a_symbolic_link_out_of_the_tree_is_refused_too(tree):
    tmp, proj = tree
    os.symlink(tmp / "secret.txt", proj / "link.inc")
    main = proj / "main.mission"
    main.write_text("#Include 'link.inc'\n")
    (d,) = _errors(main).diagnostics
    assert d.code == "E010" and SECRET not in d.message


def test_an_include_path_folder_is_allowed_and_the_tree_below_the_script_is(tree):
    tmp, proj = tree
    (tmp / "shared").mkdir()
    (tmp / "shared" / "more.inc").write_text("Sat.SMA = 7000\n")
    main = proj / "main.mission"
    main.write_text("#Include 'sub/res.inc'\n#Include '../shared/more.inc'\nBeginMissionSequence\n")
    assert _errors(main).diagnostics[0].code == "E010"
    s = parse_file(main, include_path=[tmp / "shared"])
    assert [type(r).__name__ for r in s.resources] == ["Create", "FieldAssign"]
    # nested includes are confined the same way: an allowed file cannot reach out either
    (proj / "sub" / "res.inc").write_text("Create Spacecraft Sat\n#Include '../../secret.txt'\n")
    (d,) = _errors(main, include_path=[tmp / "shared"]).diagnostics
    assert d.code == "E010" and Path(d.span.file).name == "res.inc" and d.span.line == 2


def test_parse_text_confines_to_its_include_root(tree):
    tmp, proj = tree
    with pytest.raises(ScriptError) as info:
        parse_text("#Include '../secret.txt'\n", "x.mission", include_root=proj)
    assert info.value.diagnostics[0].code == "E010"


def test_cli_include_path_and_every_shipped_mission_still_checks(tree):
    tmp, proj = tree
    (tmp / "shared").mkdir()
    (tmp / "shared" / "more.inc").write_text("Create Spacecraft Sat\n")
    main = proj / "main.mission"
    main.write_text("#Include '../shared/more.inc'\nBeginMissionSequence\n")
    cli = [sys.executable, "-m", "missionseq.cli", "check", "-q"]
    r = subprocess.run([*cli, str(main)], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 1 and "E010" in r.stderr
    r = subprocess.run([*cli, "--include-path", str(tmp / "shared"), str(main)], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    missions = sorted(str(p) for p in (ROOT / "missions").rglob("*.mission"))
    r = subprocess.run([*cli, *missions], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
