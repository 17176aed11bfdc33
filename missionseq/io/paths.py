"""Keep every output file inside the run's output folder.

Scripts are data: a ``Filename`` in a GMAT script may be absolute (``C:\\GMAT\\out\\r.txt``,
``/tmp/r.txt``) or climb out with ``..`` (``'../OutputFiles/report.txt'`` appears in GMAT's own
samples). missionseq never writes outside the output folder; such a request is written in the
output folder under its base name, and the caller gets a warning text to pass on.
"""
from __future__ import annotations

import re
from pathlib import Path

__all__ = ["safe_output_path"]

# A Windows drive ("C:") or UNC/rooted path, a POSIX root, or a home-relative path.
_ABSOLUTE = re.compile(r"^(?:[A-Za-z]:|[\\/]|~)")


def _parts(requested: str) -> list[str]:
    """Split on both separators (GMAT scripts written on Windows use backslashes)."""
    return [p for p in re.split(r"[\\/]+", requested) if p not in ("", ".")]


def safe_output_path(out_dir: Path | str, requested: str) -> tuple[Path, str | None]:
    """Resolve a script's output file name to a path under ``out_dir``.

    Parameters
    ----------
    out_dir : Path or str
        The run's output folder (created if missing).
    requested : str
        The file name as written in the script, e.g. ``'ReportFile1.txt'``,
        ``'reports/leo.txt'``, ``'../OutputFiles/r.txt'`` or ``'C:\\out\\r.txt'``.
        Surrounding quotes and blanks are removed.

    Returns
    -------
    path : Path
        Where to write: ``out_dir / requested`` for a plain relative name (sub-folders are
        kept and created), otherwise ``out_dir / <base name>``.
    warning : str or None
        ``None`` when the request was kept as written; otherwise a sentence naming the
        request and where it is written instead.

    Raises
    ------
    ValueError
        If the request is empty or names a folder (no base name).
    """
    out = Path(out_dir)
    text = requested.strip().strip("'\"").strip()
    parts = _parts(text)
    if not parts or parts[-1] == ".." or text.endswith(("/", "\\")):
        raise ValueError(f"output file name {requested!r} names no file")
    warning = None
    if _ABSOLUTE.match(text) or ".." in parts:
        kind = "is absolute" if _ABSOLUTE.match(text) else "leaves the output folder"
        target = out / parts[-1]
        warning = (f"output path '{text}' {kind}; written to the output folder as "
                   f"{parts[-1]!r} instead")
    else:
        target = out.joinpath(*parts)
        # A symbolic link inside the output folder could still lead out of it.
        try:
            out.mkdir(parents=True, exist_ok=True)
            target.resolve().relative_to(out.resolve())
        except ValueError:
            target = out / parts[-1]
            warning = (f"output path '{text}' resolves outside the output folder; written "
                       f"as {parts[-1]!r} instead")
    target.parent.mkdir(parents=True, exist_ok=True)
    return target, warning
