"""Source positions carried by every AST node and every diagnostic."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Span:
    """A range of source text: 1-based line and column, end exclusive.

    ``file`` is the path as the user gave it (or as an ``#Include`` resolved it).
    """

    file: str
    line: int
    col: int
    end_line: int
    end_col: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


UNKNOWN = Span("<unknown>", 0, 0, 0, 0)
