"""Passes of a script's first Target body, built from the interpreter's parts as the solver glue
builds them (the mission commands before the block run first; snapshot, Vary values, silent), for
tests that compare the tangent pass with finite differences of whole passes."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from missionseq.interp.build import body_constants, collect, initial_world
from missionseq.interp.derivatives import Tangent, recognise
from missionseq.interp.executor import Executor, RunContext, SolverPass
from missionseq.interp.frames_adapter import FrameService
from missionseq.interp.outputs import OutputManager
from missionseq.interp.run import _default_ephemeris
from missionseq.interp.solver_glue import _collect, _specs
from missionseq.lang import ast as A
from missionseq.lang.checker import check
from missionseq.lang.parser import parse_file, parse_text


class BodyPasses:
    """``passes(x, tangent=False) -> (residual (m,), J (m, n) or None)``; ``last`` is the last
    tangent pass (rows, masks), ``specs`` the Vary settings, ``x0`` their initial values."""

    def __init__(self, script: str | Path, out: Path) -> None:
        checked = check(parse_file(script) if isinstance(script, Path) else parse_text(script, "t.mission"))
        out.mkdir(parents=True, exist_ok=True)
        self.ctx = ctx = RunContext(out_dir=out, quiet=True, progress=False)
        res = collect(checked)
        frames = FrameService(res, body_constants(res), _default_ephemeris)
        self.ex = ex = Executor(res, initial_world(res, frames), frames, ctx, OutputManager(res, out, ctx, frames))
        for s in checked.script.mission:
            if isinstance(s, A.SolverBlock):
                self.block = s
                break
            ex.execute(s)
        self.start = ex.world.snapshot()
        self.plan = recognise(ex, self.block)
        self.specs = _specs(ex, self.block, self.plan.varies, False)
        self.x0 = np.array([sp.x0 for sp in self.specs])
        self.achieves = _collect(self.block.body, (A.Achieve,))
        self.last: Tangent | None = None
        ctx.silent = True

    def __call__(self, x, tangent: bool = False):
        ex, ctx = self.ex, self.ctx
        ex.world.restore(self.start)
        p = SolverPass(self.block.solver, {v: float(xi) for v, xi in zip(self.plan.varies, x)})
        ctx.passes.append(p)
        t = Tangent(ex, self.plan, len(x)) if tangent else None
        try:
            t.run(self.block.body) if t else ex.run(self.block.body)
        finally:
            ctx.passes.pop()
        r = np.array([p.achieved[a] - p.desired[a] for a in self.achieves])
        if t is None:
            return r, None
        self.last = t
        return r, np.array([t.rows[a] for a in self.achieves])
