"""docs/language.md stays true to the code.

(1) the generated tables are what ``tools/gen_language_tables.py`` renders from the code now;
(2) every resource type and field, command, parameter, function and diagnostic code of the code
appears in the page (found independently of the generator where possible);
(3) docs/index.md links every page in docs/.
"""
from __future__ import annotations

import importlib.util
import re
import typing
from pathlib import Path

import pytest

from missionseq.lang import ast as A
from missionseq.lang import checker as C
from missionseq.model import parameters as P
from missionseq.model import schema as S

ROOT = Path(__file__).resolve().parents[2]
DOC_PATH = ROOT / "docs" / "language.md"
DOC = DOC_PATH.read_text(encoding="utf-8")


def _generator():
    spec = importlib.util.spec_from_file_location("gen_language_tables", ROOT / "tools" / "gen_language_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


GEN = _generator()


def _section(text: str, name: str) -> str:
    begin, end = f"<!-- BEGIN GENERATED: {name} -->", f"<!-- END GENERATED: {name} -->"
    assert begin in text and end in text, f"markers for {name} missing"
    return text[text.index(begin) + len(begin): text.index(end)]


# ------------------------------------------------------------------------------- (1) up to date


@pytest.mark.parametrize("name", GEN.SECTIONS)
def test_generated_section_is_up_to_date(name):
    fresh = GEN.render_document(DOC)
    assert _section(fresh, name) == _section(DOC, name), (
        f"the generated '{name}' tables in docs/language.md are stale: run python tools/gen_language_tables.py")


def test_whole_document_is_up_to_date():
    assert GEN.render_document(DOC) == DOC


def test_generator_rejects_a_document_without_markers():
    with pytest.raises(ValueError):
        GEN.render_document("# no markers here\n")


# ------------------------------------------------------------------------------- (2) coverage


def _type_block(type_name: str) -> str:
    """The generated block of one resource type: from its heading to the next heading."""
    res = _section(DOC, "resources")
    m = re.search(rf"^#### `{re.escape(type_name)}`$(.*?)(?=^#{{2,4}} |\Z)", res, re.M | re.S)
    assert m, f"resource type {type_name} has no section in docs/language.md"
    return m.group(1)


@pytest.mark.parametrize("type_name", [t.name for t in S.TYPES.values() if not t.unmodelled])
def test_every_resource_field_is_documented(type_name):
    block = _type_block(type_name)
    spec = S.TYPES[type_name]
    for field, fs in spec.fields.items():
        assert f"`{field}`" in block, f"{type_name}.{field} missing from docs/language.md"
        if fs.kind not in ("gui", "unmodelled"):  # listed in a sentence after the table
            row = next((ln for ln in block.splitlines() if ln.startswith(f"| `{field}` |")), None)
            assert row is not None, f"{type_name}.{field} has no table row"
            assert f"| {fs.kind} |" in row
            for choice in fs.choices:
                if choice:
                    assert f"`{choice}`" in row, f"{type_name}.{field}: choice {choice} not listed"
    for prefix, group in spec.nested.items():
        for field in group:
            assert re.search(rf"`{re.escape(prefix)}\.(<Body>\.)?{re.escape(field)}`", block), \
                f"{type_name}.{prefix}...{field} missing"


def test_every_resource_type_is_described_in_prose_too():
    prose = DOC.replace(_section(DOC, "resources"), "")
    for name, spec in S.TYPES.items():
        if spec.unmodelled:
            assert f"`{name}`" in _section(DOC, "resources")
        else:
            assert re.search(rf"\b{name}\b", prose), f"resource type {name} is not described outside the tables"


def test_builtin_objects_and_body_fields_are_documented():
    res = _section(DOC, "resources")
    for name in [*S.BUILTIN_OBJECTS, *S.BODY_FIELDS, *S.SOLAR_SYSTEM_FIELDS, *S.INTEGRATOR_TYPES, *S.EPOCH_FORMATS]:
        assert f"`{name}`" in res, name


#: keyword(s) users write for each mission-sequence node class
COMMAND_KEYWORDS = {
    A.Assign: ("=",), A.Propagate: ("Propagate", "BackProp", "Synchronized"), A.Maneuver: ("Maneuver",),
    A.FiniteBurnToggle: ("BeginFiniteBurn", "EndFiniteBurn"), A.Vary: ("Vary",), A.Achieve: ("Achieve",),
    A.Minimize: ("Minimize",), A.NonlinearConstraint: ("NonlinearConstraint",), A.Report: ("Report",),
    A.Toggle: ("Toggle",), A.Stop: ("Stop",), A.OtherCommand: C.PLOT_ONLY_COMMANDS,
    A.IfBlock: ("If", "Else", "EndIf"), A.WhileBlock: ("While", "EndWhile"), A.ForBlock: ("For", "EndFor"),
    A.SolverBlock: ("Target", "EndTarget", "Optimize", "EndOptimize"), A.ScriptBlock: ("BeginScript", "EndScript"),
    A.AnalyzeBlock: ("Analyze", "EndAnalyze"), A.RunCovarianceAnalysis: ("RunCovarianceAnalysis",),
    A.RunSimulator: ("RunSimulator",), A.RunEstimator: ("RunEstimator",),
}


def test_every_command_class_is_documented():
    classes = typing.get_args(A.Stmt)
    assert set(classes) == set(COMMAND_KEYWORDS), "a command class was added or removed: update this test and the doc"
    commands = DOC[DOC.index("\n## Commands"):DOC.index("\n## Diagnostics")]
    headings = [ln for ln in commands.splitlines() if ln.startswith("### ")]
    for cls in classes:
        assert any(f"`{cls.__name__}`" in h for h in headings), f"no command heading names {cls.__name__}"
        for kw in COMMAND_KEYWORDS[cls]:
            assert re.search(rf"(?<![A-Za-z]){re.escape(kw)}(?![A-Za-z])", commands), \
                f"{kw} ({cls.__name__}) not documented"


def test_every_grammar_keyword_is_documented():
    grammar = (ROOT / "grammar" / "missionseq.lark").read_text(encoding="utf-8")
    keywords = re.findall(r'^[A-Z_]+: "([A-Za-z#]+)"$', grammar, re.M)
    assert "Propagate" in keywords and "#Include" in keywords
    for kw in keywords:
        assert re.search(rf"(?<![A-Za-z]){re.escape(kw)}(?![A-Za-z])", DOC), f"grammar keyword {kw} not documented"


def test_every_parameter_is_documented():
    params = _section(DOC, "parameters")
    for name in P.SPACECRAFT_PARAMETERS:
        assert f"`Sat.{name}`" in params, name
    for name in P.TANK_PARAMETERS:
        assert f"`Sat.Tank1.{name}`" in params, name
    for name in P.BURN_PARAMETERS:
        assert f"`Burn.{name}`" in params, name
    for name in P.BODY_OR_FRAME:
        assert f"`{name}`" in params


def test_every_function_constant_and_option_is_documented():
    funcs = _section(DOC, "functions")
    for name in [*C.FUNCTIONS, *C.CONSTANTS, *C.VARY_OPTIONS, *C.ACHIEVE_OPTIONS, *C.SOLVER_BLOCK_OPTIONS,
                 *C.SOLVE_MODES, *C.EXIT_MODES, *C.PROPAGATE_OPTIONS, *C.ANALYZE_OPTIONS, *C.PLOT_ONLY_COMMANDS]:
        assert f"`{name}`" in funcs, name


_CODE_IN_SOURCE = re.compile(r"""(?:["'\[])([ERW]\d{3})(?:["'\]])""")


def _codes_in_source() -> set[str]:
    codes: set[str] = set()
    for path in (ROOT / "missionseq").rglob("*.py"):
        codes |= set(_CODE_IN_SOURCE.findall(path.read_text(encoding="utf-8")))
    for mod in ("parser.py", "checker.py"):  # the docstring tables
        text = (ROOT / "missionseq" / "lang" / mod).read_text(encoding="utf-8")
        codes |= set(re.findall(r"^([EW]\d{3})\s", text, re.M))
    return codes


def test_every_diagnostic_code_in_the_source_is_documented():
    codes = _codes_in_source()
    # the scan must see the families it is meant to see
    assert {"E001", "E101", "W201", "R100"} <= codes
    table = _section(DOC, "codes")
    for code in sorted(codes):
        assert re.search(rf"^\| {code} \|", table, re.M), f"diagnostic code {code} missing from docs/language.md"


def test_documented_run_time_codes_exist_in_the_source():
    """No stale rows: every R/W code row of the run-time table is still raised somewhere."""
    codes = _codes_in_source()
    table = _section(DOC, "codes")
    for code in re.findall(r"^\| ([ERW]\d{3}) \|", table, re.M):
        assert code in codes, f"docs/language.md lists {code}, which the source no longer uses"


def test_cli_options_and_exit_codes_are_documented():
    from missionseq.cli import _parser

    parser = _parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        assert f"missionseq {name}" in DOC
        for action in p._actions:
            for opt in action.option_strings:
                if opt not in ("-h", "--help"):
                    assert opt in DOC, f"CLI option {opt} of {name} not documented"
    for code in ("**0**", "**1**", "**2**", "**3**"):
        assert code in DOC


# ------------------------------------------------------------------------------- (3) index


def test_index_links_every_page():
    docs = ROOT / "docs"
    index = (docs / "index.md").read_text(encoding="utf-8")
    links = set(re.findall(r"\]\(([^)#]+\.md)", index))
    pages = {p.name for p in docs.glob("*.md") if p.name != "index.md"}
    assert pages <= links, f"docs/index.md does not link {sorted(pages - links)}"
    for link in links:
        assert (docs / link).exists(), f"docs/index.md links a missing page {link}"


def test_language_doc_links_resolve():
    for link in set(re.findall(r"\]\(([^)#:]+\.md)(#[^)]*)?\)", DOC)):
        assert (ROOT / "docs" / link[0]).exists(), link
