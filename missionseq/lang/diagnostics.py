"""Diagnostics: positioned errors and warnings, rendered as ``file:line:col: error[CODE]: message``.

Every problem found in a script becomes a :class:`Diagnostic`. The checker collects all of them and
raises :class:`ScriptError` carrying the list; run-time failures raise :class:`RunError` with the
span of the command that was running. These two (and :class:`MissionseqError`, their base) are the
only exceptions the CLI expects; anything else reaching it is a bug.
"""
from __future__ import annotations

import difflib
import gc
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

from missionseq.lang.span import Span


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One problem (or warning) at one place in the source.

    ``code`` is a stable identifier such as ``E101``; the list lives in ``docs/language.md``.
    ``severity`` is ``"error"`` or ``"warning"``.
    """

    code: str
    message: str
    span: Span
    severity: str = "error"
    hint: str | None = None

    def render(self, sources: "SourceCache | None" = None) -> str:
        head = f"{self.span}: {self.severity}[{self.code}]: {self.message}"
        lines = [head]
        text = sources.line(self.span.file, self.span.line) if sources else None
        if text is not None and self.span.line > 0:
            lines.append(f"  {self.span.line:>4} | {text}")
            start = max(self.span.col, 1)
            if self.span.end_line == self.span.line and self.span.end_col > start:
                width = self.span.end_col - start
            else:
                width = max(1, len(text) - start + 1)
            lines.append("       | " + " " * (start - 1) + "^" * max(width, 1))
        if self.hint:
            lines.append(f"       = help: {self.hint}")
        return "\n".join(lines)


class SourceCache:
    """Reads source lines for rendering; files that cannot be read render without a source line."""

    def __init__(self, texts: dict[str, str] | None = None) -> None:
        self._lines: dict[str, list[str]] = {}
        for name, text in (texts or {}).items():
            self._lines[name] = text.splitlines()

    def add(self, name: str, text: str) -> None:
        self._lines[name] = text.splitlines()

    def line(self, file: str, line: int) -> str | None:
        if file not in self._lines:
            try:
                self._lines[file] = Path(file).read_text(encoding="utf-8", errors="replace").splitlines()
            except OSError:
                self._lines[file] = []
        lines = self._lines[file]
        if 1 <= line <= len(lines):
            return lines[line - 1].rstrip("\r\n").expandtabs(1)
        return None


class MissionseqError(Exception):
    """Base class of every error the project raises on purpose."""

    exit_code = 2


class ScriptError(MissionseqError):
    """The script is wrong (syntax, names, types, values): exit code 1.

    ``diagnostics`` holds every problem found (errors first in source order); ``warnings`` any
    warnings collected before the errors stopped the check.
    """

    exit_code = 1

    def __init__(self, diagnostics: Sequence[Diagnostic], warnings: Sequence[Diagnostic] = ()) -> None:
        self.diagnostics = tuple(diagnostics)
        self.warnings = tuple(warnings)
        first = self.diagnostics[0] if self.diagnostics else None
        super().__init__(f"{first.span}: {first.message}" if first else "script error")

    def render(self, sources: SourceCache | None = None) -> str:
        parts = [d.render(sources) for d in (*self.warnings, *self.diagnostics)]
        n = len(self.diagnostics)
        parts.append(f"{n} error{'s' if n != 1 else ''} found")
        return "\n".join(parts)


class RunError(MissionseqError):
    """A failure while running (impact, negative mass, step-size failure, ...): exit code 2.

    ``span`` is the command that was running; ``code`` a stable identifier (``R...``).
    """

    exit_code = 2

    def __init__(self, code: str, message: str, span: Span | None = None, hint: str | None = None) -> None:
        self.code = code
        self.message = message
        self.span = span
        self.hint = hint
        super().__init__(f"{span}: {message}" if span else message)

    def diagnostic(self) -> Diagnostic | None:
        if self.span is None:
            return None
        return Diagnostic(self.code, self.message, self.span, "error", self.hint)

    def render(self, sources: SourceCache | None = None) -> str:
        d = self.diagnostic()
        if d is None:
            return f"error[{self.code}]: {self.message}"
        return d.render(sources)


@dataclass
class DiagnosticBag:
    """Collects diagnostics during a pass; ``raise_if_errors`` ends the pass with all of them."""

    errors: list[Diagnostic] = field(default_factory=list)
    warnings: list[Diagnostic] = field(default_factory=list)

    def error(self, code: str, message: str, span: Span, hint: str | None = None) -> None:
        self.errors.append(Diagnostic(code, message, span, "error", hint))

    def warn(self, code: str, message: str, span: Span, hint: str | None = None) -> None:
        self.warnings.append(Diagnostic(code, message, span, "warning", hint))

    def extend(self, other: "DiagnosticBag") -> None:
        self.errors.extend(other.errors)
        self.warnings.extend(other.warnings)

    def raise_if_errors(self) -> None:
        if self.errors:
            key = lambda d: (d.span.file, d.span.line, d.span.col)  # noqa: E731
            raise ScriptError(sorted(self.errors, key=key), sorted(self.warnings, key=key))


@contextmanager
def no_cyclic_gc():
    """Suspend Python's cyclic garbage collector (parsing and checking build millions of acyclic
    objects; each full collection would walk all of them again: a 5 MB script went superlinear).
    Reference counting still frees everything; the collector is restored on exit."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    """A ``did you mean 'X'?`` hint for a near miss, or None."""
    cands = list(candidates)
    matches = difflib.get_close_matches(name, cands, n=1, cutoff=0.6)
    if not matches:
        lower = {c.lower(): c for c in cands}
        if name.lower() in lower:
            matches = [lower[name.lower()]]
    return f"did you mean '{matches[0]}'?" if matches else None
