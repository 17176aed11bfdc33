"""The Python API: ``missionseq.load(path).run(out=...)``.

>>> import missionseq
>>> mission = missionseq.load("missions/examples/hohmann.mission")   # doctest: +SKIP
>>> results = mission.run(out="output/hohmann")                       # doctest: +SKIP
>>> results["spacecraft"]["Sat"]["state"]                              # doctest: +SKIP
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from missionseq.lang.checker import CheckedScript, check
from missionseq.lang.diagnostics import Diagnostic, SourceCache
from missionseq.lang.parser import parse_file


@dataclass
class Mission:
    """A parsed and checked script, ready to run."""

    path: Path
    checked: CheckedScript

    @property
    def warnings(self) -> list[Diagnostic]:
        return list(self.checked.warnings)

    def run(self, out: str | Path | None = None, *, quiet: bool = True, progress: bool = False,
            resume: bool = False, overwrite: bool = False) -> dict:
        """Run the mission; outputs go under ``out`` (default ``output/<script stem>/``).

        Returns the dictionary written to ``run.json``. Raises :class:`~missionseq.lang.diagnostics.RunError`
        on a run-time failure (with ``.results`` holding what was produced). ``resume``/``overwrite``
        keep or discard the ``Analyze`` samples stored in ``out`` (a folder holding them is refused
        with :class:`~missionseq.io.folder.StoredSamples` otherwise).
        """
        from missionseq.interp.analysis_options import AnalysisOptions
        from missionseq.interp.run import run_checked

        out_dir = Path(out) if out is not None else Path("output") / self.path.stem
        cache = SourceCache()
        warnings = [w.render(cache) for w in self.checked.warnings]
        return run_checked(self.checked, out_dir, quiet=quiet, progress=progress, extra_warnings=warnings,
                           analysis=AnalysisOptions(resume=resume, overwrite=overwrite))


def load(path: str | Path, *, include_path=()) -> Mission:
    """Parse and check ``path``; raise :class:`~missionseq.lang.diagnostics.ScriptError` listing every
    problem found. ``#Include`` reads files under the script's folder and under the folders of
    ``include_path`` (error E010 for any other)."""
    path = Path(path)
    return Mission(path, check(parse_file(path, include_path)))
