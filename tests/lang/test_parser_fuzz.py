"""Property test: however a valid script is mangled, the parser returns a Script or raises
ScriptError -- never any other exception (a traceback is a bug)."""
from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from missionseq.lang import ast
from missionseq.lang.diagnostics import ScriptError
from missionseq.lang.parser import parse_text

FIXTURES = sorted((Path(__file__).parent / "fixtures" / "valid").glob("*.mission"))
TEXTS = [p.read_text() for p in FIXTURES]
TOKENS = ["(", ")", "[", "]", "{", "}", "'", ",", ";", "=", "==", "...", "%", "\n", " ", ".", "-", "^",
          "If", "EndIf", "Else", "While", "EndWhile", "For", "EndFor", "Target", "EndTarget", "Optimize",
          "EndOptimize", "BeginScript", "EndScript", "Analyze", "EndAnalyze", "Create", "GMAT",
          "BeginMissionSequence", "Propagate", "BackProp", "Vary", "Achieve", "On", "Off", "1.E5", ".5",
          "#Include 'x.mission'", "'lbl'", "A'", ":", "&", "|", "~=", "\t", "\r", "\x00", "é", '"']


@st.composite
def mutated(draw):
    text = draw(st.sampled_from(TEXTS))
    for _ in range(draw(st.integers(1, 6))):
        kind = draw(st.sampled_from(["del_char", "ins_char", "dup_char", "ins_token", "del_line", "dup_line",
                                     "swap_lines", "truncate", "del_span"]))
        n = len(text)
        if n == 0:
            break
        i = draw(st.integers(0, n - 1))
        if kind == "del_char":
            text = text[:i] + text[i + 1:]
        elif kind == "ins_char":
            text = text[:i] + draw(st.characters(codec="utf-8")) + text[i:]
        elif kind == "dup_char":
            text = text[:i] + text[i] + text[i:]
        elif kind == "ins_token":
            text = text[:i] + draw(st.sampled_from(TOKENS)) + text[i:]
        elif kind == "truncate":
            text = text[:i]
        elif kind == "del_span":
            text = text[:i] + text[i + draw(st.integers(1, 40)):]
        else:
            lines = text.split("\n")
            j = draw(st.integers(0, len(lines) - 1))
            k = draw(st.integers(0, len(lines) - 1))
            if kind == "del_line":
                del lines[j]
            elif kind == "dup_line":
                lines.insert(k, lines[j])
            else:
                lines[j], lines[k] = lines[k], lines[j]
            text = "\n".join(lines)
    return text


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mangled_scripts_give_a_script_or_a_script_error(text):
    try:
        s = parse_text(text, "fuzz.mission")
    except ScriptError as e:
        assert e.diagnostics, "a ScriptError must carry at least one diagnostic"
        for d in e.diagnostics:
            assert d.code.startswith("E") and d.code != "E099", d.render()
            assert d.span.line >= 1 and d.span.col >= 1
    else:
        assert isinstance(s, ast.Script)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.sampled_from(TOKENS + list("abxyzSat0123 =+*/")), max_size=60).map("".join))
def test_token_soup(text):
    try:
        parse_text(text)
    except ScriptError as e:
        assert all(d.code != "E099" for d in e.diagnostics), e.render()
