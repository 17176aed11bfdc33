"""Parsing one top-level statement at a time, with cached parses of repeated terminal sequences
(issue 12, item 11: ``check`` of a 5 MB script took 77 s and 1.9 GB), gives the very AST of the
whole-file parse it replaced."""
from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import missionseq.lang.parser as P

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = sorted([*ROOT.glob("missions/**/*.mission"), *ROOT.glob("tests/lang/fixtures/valid/*.mission"),
                  *ROOT.glob("tests/interp/fixtures/*.mission")])


def _whole_file(monkeypatch, path: Path):
    monkeypatch.setattr(P._Session, "_by_statement", lambda self, prepared, builder: None)
    return P.parse_file(path)


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_statement_by_statement_parse_equals_the_whole_file_parse(path, monkeypatch):
    text = path.read_text(encoding="utf-8")
    if "EXIT_MODE" in text:
        return
    fast = P.parse_file(path)
    again = P.parse_file(path)  # now from the cache
    with monkeypatch.context() as m:
        slow = _whole_file(m, path)
    assert fast == slow and again == slow


def test_repeated_statements_with_different_values_keep_their_own_values_and_spans():
    text = ("Create Spacecraft A B\nA.SMA = 7000\nB.SMA = 8000.5\nBeginMissionSequence\n"
            "If A.SMA > 1\n  Propagate P(A) {A.ElapsedSecs = 60}\nEndIf\n"
            "If B.SMA > 2\n  Propagate P(B) {B.ElapsedSecs = 90}\nEndIf\n")
    s = P.parse_text(text, "r.mission")
    a, b = s.resources[1], s.resources[2]
    assert (a.target.dotted, a.value.value, a.span.line) == ("A.SMA", 7000.0, 2)
    assert (b.target.dotted, b.value.value, b.span.line, b.value.span.col) == ("B.SMA", 8000.5, 3, 9)
    first, second = s.mission
    assert second.condition.right.value == 2.0 and second.span.line == 8
    assert second.body[0].stops[0].value.value == 90.0 and second.body[0].span.line == 9
    assert first.body[0].groups[0].spacecraft[0].dotted == "A"


def _tokens(lines):
    return [[(t.type, str(t), t.start_pos, t.line, t.column, t.end_line, t.end_column, t.end_pos) for t in ln]
            for ln in lines]


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_fast_lexer_gives_lark_s_tokens(path):
    from missionseq.lang.diagnostics import DiagnosticBag

    text = path.read_text(encoding="utf-8").replace("\r\n", "\n")
    bag = DiagnosticBag()
    careful = P._lex(text, str(path), bag)
    assert not bag.errors
    assert _tokens(P._fast_lines(text)) == _tokens(ln.tokens for ln in careful)


def test_a_bad_character_falls_back_to_the_careful_path_with_its_diagnostics():
    from missionseq.lang.diagnostics import ScriptError

    text = "Create Spacecraft Sat\nSat.SMA = 7000\nSat.ECC = 0.1 $\nBeginMissionSequence\n"
    with pytest.raises(P._LexFailure):
        list(P._fast_lines(text))
    with pytest.raises(ScriptError) as err:
        P.parse_text(text, "bad.mission")
    (d,) = err.value.diagnostics
    assert (d.code, d.span.line, d.span.col) == ("E001", 3, 15)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from(["Create", "Spacecraft", "Sat", ".", "SMA", "=", "7000", "1e-3", "'a b'",
                                 "\n", " ", "\t", "%c\n", "If", "EndIf", "<", "(", ")", "{", "}", ",", ";",
                                 "...\n", "BeginMissionSequence", "Propagate", "[", "]", "GMAT", "~=", "^"]),
                max_size=40))
def test_fast_and_careful_lexers_agree_on_random_token_soup(parts):
    from missionseq.lang.diagnostics import DiagnosticBag

    text = " ".join(parts)
    bag = DiagnosticBag()
    careful = P._lex(text, "f", bag)
    try:
        fast = _tokens(P._fast_lines(text))
    except P._LexFailure:
        assert bag.errors
        return
    assert not bag.errors and fast == _tokens(ln.tokens for ln in careful)
