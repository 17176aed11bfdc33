"""Loading the mission-script grammar and building its (cached) Lark LALR parser.

The grammar text is ``grammar/missionseq.lark`` at the top of the repository, the single source
of the syntax. Wheels carry a copy in ``missionseq/grammar/`` (``setup.py`` puts it there); an
editable install reads the repository's file. The parser is built once per process and cached
in this module (an immutable, process-wide value, like a compiled regular expression); the
built table is also cached on disk per user (see :func:`_cache_file`).
"""
from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path

from lark import Lark

GRAMMAR_NAME = "missionseq.lark"

START_FILE = "start"
"""Start symbol of a whole file (statements and nested blocks)."""

START_LINE = "line"
"""Start symbol of one logical line (used to re-parse line by line and report every bad line)."""


def grammar_path() -> Path:
    """Where the grammar is read from: the installed package first, else the repository.

    Raises
    ------
    FileNotFoundError
        If neither copy exists (a broken installation).
    """
    try:
        packaged = resources.files("missionseq") / "grammar" / GRAMMAR_NAME
        if packaged.is_file():
            return Path(str(packaged))
    except (ModuleNotFoundError, OSError, TypeError):  # pragma: no cover - exotic loaders
        pass
    repo = Path(__file__).resolve().parents[2] / "grammar" / GRAMMAR_NAME
    if repo.is_file():
        return repo
    raise FileNotFoundError(f"grammar file {GRAMMAR_NAME} not found (looked in the package and at {repo})")


@functools.lru_cache(maxsize=None)
def grammar_text() -> str:
    """The grammar source text."""
    return grammar_path().read_text(encoding="utf-8")


@functools.lru_cache(maxsize=None)
def lark_parser() -> Lark:
    """The LALR(1) parser with a basic lexer, built once per process.

    Every terminal of the grammar except ``_NL`` is named, so the trees keep all tokens and the
    AST spans are taken from a node's first and last token. Both start symbols (:data:`START_FILE`, :data:`START_LINE`) share one table.
    """
    options = dict(parser="lalr", lexer="basic", start=[START_FILE, START_LINE], maybe_placeholders=False)
    text = grammar_text()
    cache = _cache_file(text)
    if cache is not None:
        try:
            return Lark(text, cache=str(cache), **options)
        except Exception:  # noqa: BLE001 - a bad cache file must never stop a parse; build afresh
            pass
    return Lark(text, **options)


def _cache_file(text: str) -> Path | None:
    """A per-user cache of the built parse table (building takes ~0.25 s, loading ~0.015 s).

    ``$XDG_CACHE_HOME/missionseq`` (default ``~/.cache/missionseq``), named by a hash of the grammar
    and the Lark version; Lark also checks the hash stored inside. None if it cannot be created.
    """
    import hashlib
    import os

    import lark

    try:
        root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "missionseq"
        root.mkdir(parents=True, exist_ok=True)
    except (OSError, RuntimeError):
        return None
    digest = hashlib.sha256((text + lark.__version__).encode("utf-8")).hexdigest()[:16]
    return root / f"grammar-{digest}.lark-cache"


@functools.lru_cache(maxsize=None)
def basic_lexer():
    """The parser's basic lexer (the grammar's terminals), for lexing with error recovery."""
    parser = lark_parser()
    lexer = getattr(getattr(parser, "parser", None), "lexer", None)
    if lexer is None or not hasattr(lexer, "next_token"):  # pragma: no cover - other lark versions
        lexer = parser._build_lexer()
    return lexer
