"""Build hook: ship ``grammar/missionseq.lark`` (the single source of the syntax) inside the wheel.

The grammar lives at the top of the repository so that it is easy to find and review; this copies
it into ``missionseq/grammar/`` of the built package, where :mod:`missionseq.lang.grammar` loads it.
"""
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildWithGrammar(build_py):
    def run(self):
        super().run()
        src = Path(__file__).parent / "grammar"
        dst = Path(self.build_lib) / "missionseq" / "grammar"
        dst.mkdir(parents=True, exist_ok=True)
        for f in src.glob("*.lark"):
            (dst / f.name).write_bytes(f.read_bytes())


setup(cmdclass={"build_py": BuildWithGrammar})
