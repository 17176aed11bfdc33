"""The code shown in docs/ runs (issue 12: "every script/code block shown in docs/").

* Every ``python`` block that is a complete program is executed in a fresh process (the
  scripts it names are reached through a ``missions`` link in a scratch folder, so its outputs
  land there); the blocks that are API sketches (they use names defined in the prose around them)
  are listed in ``SKETCHES`` by file and first line, so a new block must be classified here.
* Every ``missionseq check|run <script>`` command shown names a shipped script that checks.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = sorted((ROOT / "docs").glob("*.md"))

#: python blocks that are signatures or fragments of a longer explanation, not programs
SKETCHES = {
    ("covariance.md", "import numpy as np"),                           # f, P defined in the prose
    ("covariance.md", "from missionseq.covariance import Execution, ResultsStore, ProgressBar, open_executor"),
    ("dynamics.md", "from missionseq.propagation import (Propagator, PropagatorSpec, IntegratorSpec, ForceModelSpec,"),
    ("dynamics_time_ephem.md", "from missionseq.ephem import DE421Ephemeris"),  # t from the previous block
    ("outputs.md", "from missionseq.io.report import ReportFileWriter, parse_delimiter, format_value, format_array_rows"),
    ("solvers.md", "VarySpec(name, x0, perturbation=1e-4, lower=-inf, upper=inf, max_step=inf,"),
    ("solvers.md", "solve(residual, variables, tolerances, *, goal_names=(), algorithm=\"NewtonRaphson\","),
    ("solvers.md", "optimize(evaluate, variables, constraint_kinds, constraint_values, *, constraint_names=(),"),
}


def _blocks(lang: str):
    for doc in DOCS:
        text = doc.read_text(encoding="utf-8")
        for m in re.finditer(rf"^```{lang}\n(.*?)^```", text, re.M | re.S):
            body = m.group(1)
            yield doc.name, text[:m.start()].count("\n") + 1, body


PROGRAMS = [(d, ln, b) for d, ln, b in _blocks("python") if (d, b.strip().splitlines()[0]) not in SKETCHES]


def test_every_python_block_is_a_program_or_a_listed_sketch():
    firsts = {(d, b.strip().splitlines()[0]) for d, _, b in _blocks("python")}
    assert SKETCHES <= firsts, f"listed sketches no longer in the docs: {SKETCHES - firsts}"
    assert len(PROGRAMS) >= 4


@pytest.mark.parametrize("doc, line, body", PROGRAMS, ids=[f"{d}:{ln}" for d, ln, _ in PROGRAMS])
def test_python_block_runs(doc, line, body, tmp_path):
    (tmp_path / "missions").symlink_to(ROOT / "missions")
    script = tmp_path / "block.py"
    script.write_text(body)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600,
                       env=env)
    assert r.returncode == 0, f"docs/{doc}:{line}: {r.stderr[-2000:]}"


COMMANDS = sorted({m.group(1) for doc in DOCS for m in
                   re.finditer(r"missionseq(?:\.cli)? (?:check|run) (missions/\S+\.mission)", doc.read_text())})


def test_every_script_a_doc_command_names_exists_and_checks():
    assert len(COMMANDS) >= 5
    missing = [c for c in COMMANDS if not (ROOT / c).exists()]
    assert not missing, missing
    r = subprocess.run([sys.executable, "-m", "missionseq.cli", "check", "-q", *COMMANDS], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
