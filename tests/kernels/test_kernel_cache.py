"""numba's on-disk cache of the kernels must go stale when any kernel source changes.

A cached function holds the machine code of every kernel it calls, including those in other
files (``moon_rotation`` in orientation.py calls ``cheb_posvel`` in chebyshev.py). numba's own
index key is the function's own file only, so editing a helper in another file used to leave the
caller's stale code in use (issue 8, item 8: it gave false results twice).

The test works on a copy of the package in a temporary folder: a fresh process runs
``moon_rotation`` (writing the caches), the helper in the other file is edited (the derivative
scale of the Chebyshev series doubled), and a second fresh process must see the edit. The truth
is a third process that runs the edited sources with every cache removed.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import missionseq

PKG = Path(missionseq.__file__).resolve().parent

PROBE = r"""
import json, sys
import numpy as np
from missionseq.kernels.orientation import moon_rotation
rng = np.random.default_rng(3)
coef = rng.normal(size=(4, 3, 8)) * 1e-2
R, Rd = np.empty((3, 3)), np.empty((3, 3))
moon_rotation(coef, 0.0, 345600.0, 5.0e5, R, Rd)
print(json.dumps({"R": R.tolist(), "Rd": Rd.tolist(), "file": moon_rotation.py_func.__code__.co_filename}))
"""

OLD = "    scale = 2.0 / seg_len\n"
NEW = "    scale = 4.0 / seg_len\n"


def _probe(root: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["PYTHONPATH"] = str(root)
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=root, env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert Path(res["file"]).resolve().is_relative_to(root.resolve())  # the copy ran, not the installed package
    return res


def _caches(root: Path) -> list[Path]:
    return sorted(p for p in (root / "missionseq").rglob("*") if p.suffix in (".nbi", ".nbc"))


@pytest.fixture()
def pkg_copy(tmp_path):
    shutil.copytree(PKG, tmp_path / "missionseq", ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "data"))
    (tmp_path / "missionseq" / "data").mkdir()
    return tmp_path


def test_editing_a_helper_in_another_kernel_file_invalidates_the_callers_cache(pkg_copy):
    cheb = pkg_copy / "missionseq" / "kernels" / "chebyshev.py"
    assert cheb.read_text().count(OLD) == 1  # the helper line the test edits (cheb_posvel)
    first = _probe(pkg_copy)
    assert _caches(pkg_copy), "the probe wrote no numba cache: the test would not test the cache"
    cheb.write_text(cheb.read_text().replace(OLD, NEW))
    second = _probe(pkg_copy)  # caches from the first run are on disk
    for p in _caches(pkg_copy):
        p.unlink()
    truth = _probe(pkg_copy)  # compiled afresh from the edited sources
    assert second == truth
    assert second["Rd"] != first["Rd"]  # the edit matters (rates double), so a stale cache is seen
    assert second["R"] == first["R"]  # angles do not use the edited scale
